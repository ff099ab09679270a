"""Executors for studies: satmd_tools.executors.make_executor when present, else a small
serial / process-pool stand-in with the same interface:

    with make_executor("local", workers=2) as ex:
        for index, result in ex.submit_all(fn, items):   # completion order
            ...

fn must be a top-level (picklable) function. "dask" needs satmd_tools.executors.
"""

from __future__ import annotations

import importlib
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

KINDS = ("dask", "local", "serial")


def optional_module(name: str):
    """satmd_tools.<name> if this checkout has it, else None (an error inside the module
    still raises). Optional pieces (executors, api, report) are looked up this way, at run
    time, so the package imports without them."""
    full = f"satmd_tools.{name}"
    try:
        return importlib.import_module(full)
    except ModuleNotFoundError as e:
        if e.name == full:
            return None
        raise


def _shared():
    mod = optional_module("executors")
    return getattr(mod, "make_executor", None) if mod else None


def default_kind() -> str:
    """dask when the shared executors module is there, else the local process pool."""
    return "dask" if _shared() is not None else "local"


class SerialExecutor:
    kind = "serial"
    workers = 1

    def submit_all(self, fn, items):
        for i, item in enumerate(items):
            yield i, fn(item)

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class PoolExecutor(SerialExecutor):
    kind = "local"

    def __init__(self, workers=None):
        self.workers = max(1, int(workers or os.cpu_count() or 1))
        self._pool = ProcessPoolExecutor(max_workers=self.workers)

    def submit_all(self, fn, items):
        futs = {self._pool.submit(fn, item): i for i, item in enumerate(items)}
        try:
            pending = set(futs)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in done:
                    yield futs[f], f.result()
        finally:
            for f in futs:
                f.cancel()

    def close(self):
        self._pool.shutdown(wait=True, cancel_futures=True)


def make_executor(kind=None, workers=None, scheduler=None):
    kind = kind or default_kind()
    if kind not in KINDS:
        raise ValueError(f"executor '{kind}': allowed: {', '.join(KINDS)}")
    shared = _shared()
    if shared is not None:
        return shared(kind, workers=workers, scheduler=scheduler)
    if scheduler is not None or kind == "dask":
        raise ValueError("executor 'dask' (and --scheduler) needs satmd_tools.executors, "
                         "which this checkout does not have; allowed here: local, serial")
    return SerialExecutor() if kind == "serial" else PoolExecutor(workers)
