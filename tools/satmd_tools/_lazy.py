"""numpy imported where it is first used, not when a module that uses it is imported.

    from satmd_tools._lazy import numpy as np

`np`'s first attribute access imports numpy (0.13-0.25 s) and then holds numpy's names
itself. A command that never touches an array (`./satmd set`, `sweep` on the worker's own
analysis, `--help`) does not pay for it (tests/python/test_cli_startup.py).
"""

from __future__ import annotations

import importlib


class LazyModule:
    """A module imported at the first attribute access (see the module doc)."""

    def __init__(self, name: str):
        self.__dict__["_lazy_name"] = name

    def __getattr__(self, attr):
        # only names not yet copied arrive here: the first access, and names the module
        # itself makes lazily (numpy.testing)
        mod = importlib.import_module(self.__dict__["_lazy_name"])
        if "__name__" not in self.__dict__:
            self.__dict__.update(mod.__dict__)
        return getattr(mod, attr)

    def __setattr__(self, attr, value):
        raise AttributeError(f"{self._lazy_name}: set attributes on the module itself")

    def __repr__(self):
        loaded = "__name__" in self.__dict__
        return f"<lazy module '{self.__dict__['_lazy_name']}' ({'loaded' if loaded else 'not loaded'})>"


numpy = LazyModule("numpy")
