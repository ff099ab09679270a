"""satmd analysis tools: FRM estimation, performance indices, plots, sweeps and the CLI.

Packages by concern, bottom layer first: binaries and errors, params/, analysis/, bus/,
run/, live/, soak/, study/, then api, suite (suite_score), cli/ and bench/. A package
imports only from the layers below it, and neither packages nor the modules inside one
import each other in a circle (tests/python/test_imports.py); what each holds and the
graph: docs/design.md, "The tools' packages".

The modules' names before the packages (satmd_tools.frm, satmd_tools.dash_bridge, ...)
still import, as the very same module objects (MOVED below; `python -m` of them runs too).
"""

import importlib
import importlib.machinery
import sys

# a module's name before the packages -> its name now (both below satmd_tools)
MOVED = {
    **{m: f"params.{m}" for m in ("paramtable", "opreq", "sender", "ctrl_store")},
    "study.emu": "params.emu",
    **{m: f"analysis.{m}" for m in (
        "frm", "curves", "reference", "excited", "indices", "rundata", "logcheck",
        "truthseries", "eventlog", "lcmlog", "paramspans", "compact", "plot", "figures")},
    **{m: f"bus.{m}" for m in ("can_wire", "gen_wire", "lcm_url", "lcm_netns", "launcher",
                               "lcm_run", "lcm_transport", "lcm_flood")},
    **{m: f"run.{m}" for m in ("runner", "fastpath", "multirun")},
    **{m: f"live.{m}" for m in ("live_can", "lcm_spy", "lcm_set", "lcm_config", "can_config",
                                "lcm_follow", "dashboard", "dash_bridge", "dash_probe")},
    **{m: f"soak.{m}" for m in ("soak_books", "soak_plan", "soak_relay")},
    **{m: f"study.{m}" for m in ("executors", "report")},
    **{m: f"cli.{m}" for m in ("cli_args", "cli_runs", "cli_analyze", "cli_study", "cli_suite",
                               "results", "doctest_shell")},
    **{m: f"bench.{m}" for m in ("bench_dashboard", "bench_executors", "bench_lcm",
                                 "bench_multirun", "bench_study")},
}


class _OldSpec(importlib.machinery.ModuleSpec):
    """An old name's spec: its package is the new module's (`python -m OLD` runs the new
    file with the relative imports it was written with)."""

    @property
    def parent(self):
        return self.loader.new.rpartition(".")[0]


class _OldName:
    """Finds satmd_tools.OLD for every OLD in MOVED: importing it imports the new module
    and binds the same object under the old name (monkeypatching either patches both);
    `python -m satmd_tools.OLD` runs the new module's file as __main__. (A meta-path finder
    and loader without importlib.abc, which costs an import of typing and tempfile.)"""

    def __init__(self, new: str = ""):
        self.new = new

    def find_spec(self, name, path=None, target=None):
        new = MOVED.get(name.removeprefix(__name__ + ".")) if name.startswith(__name__ + ".") \
            else None
        if new is None:
            return None
        import importlib.util
        new = f"{__name__}.{new}"
        real = importlib.util.find_spec(new)
        return _OldSpec(name, _OldName(new), origin=real.origin if real else None)

    def create_module(self, spec):
        module = importlib.import_module(self.new)
        self.spec = module.__spec__
        return module

    def exec_module(self, module):
        module.__spec__ = self.spec  # the import system set it to the old name's spec

    def get_code(self, name):  # runpy: `python -m satmd_tools.OLD`
        import importlib.util
        return importlib.util.find_spec(self.new).loader.get_code(self.new)


sys.meta_path.append(_OldName())
