"""Where a study's points run: an embedded Dask cluster, an existing one, a process pool,
or this process.

    with make_executor("dask", workers=2) as ex:          # LocalCluster on 127.0.0.1
        for i, result in ex.submit_all(fn, items):        # completion order
            ...

kinds
  dask    distributed.LocalCluster(host="127.0.0.1", dashboard_address=None,
          n_workers=workers or os.cpu_count(), threads_per_worker=1, processes=True);
          with scheduler="tcp://HOST:PORT" a Client of that existing cluster instead
          (its workers need this package and the built rig-emu: see ship_package and
          tools/README.md, Studies)
  local   concurrent.futures.ProcessPoolExecutor(max_workers=workers or os.cpu_count())
  serial  one after the other in this process (debugging, profiling)

The default (kind None) is "local" on one machine and "dask" with a scheduler: measured
on the 40-point grid (docs/studies.md, executors), the embedded Dask cluster is slower
than the process pool on one machine, so it is not the default there.

Any script works on every executor: one piped to `python -`, a notebook cell, a script
without `if __name__ == "__main__":`. The local pool forks (nothing is imported again);
the embedded cluster's worker processes are started with the caller's __main__ hidden
(_main_hidden), so they never run the calling script again (functions defined in it
still reach them: Dask pickles them by value). fn must be a top-level function of one
argument (picklable). An exception raised by fn is raised from submit_all's iterator; the
points not yet started are cancelled.

Ctrl-C: the worker processes ignore SIGINT (they are started with it ignored), so only
the calling process sees KeyboardInterrupt; run_study turns it into one line saying what
is stored (satmd_tools.study.runner.StudyInterrupted).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import sys
import tempfile
import zipfile
from concurrent.futures import ProcessPoolExecutor, as_completed

KINDS = ("dask", "local", "serial")
PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class ExecutorError(ValueError):
    """A bad executor request: the message names the option, the value and what is allowed."""


class Executor:
    """Base: submit_all(fn, items) -> iterator of (index, result); close(); `with`."""

    kind = "?"
    workers = 1

    def submit_all(self, fn, items):
        raise NotImplementedError

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def describe(self) -> str:
        return f"{self.kind}, {self.workers} worker{'s' if self.workers != 1 else ''}"


class SerialExecutor(Executor):
    kind = "serial"

    def submit_all(self, fn, items):
        for i, item in enumerate(list(items)):
            yield i, fn(item)


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while worker processes start: they inherit it (an ignored signal
    stays ignored across exec, and Python then installs no KeyboardInterrupt handler)."""
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: leave the signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


@contextlib.contextmanager
def _main_hidden():
    """While worker processes are spawned: multiprocessing's spawn re-runs the caller's
    __main__ in each child (from __spec__.name or __file__). A script piped on stdin has
    __file__ '<stdin>' (the child fails to open it), a script without an `if __name__`
    guard would start a cluster in each child. Hiding both makes the children skip it."""
    main = sys.modules.get("__main__")
    if main is None:
        yield
        return
    saved = {k: getattr(main, k) for k in ("__file__", "__spec__") if hasattr(main, k)}
    try:
        if "__file__" in saved:
            del main.__file__
        main.__spec__ = None
        yield
    finally:
        for k in ("__file__", "__spec__"):
            if k in saved:
                setattr(main, k, saved[k])
            elif hasattr(main, k) and k == "__spec__":
                delattr(main, k)


class LocalExecutor(Executor):
    kind = "local"

    def __init__(self, workers: int):
        self.workers = workers
        # fork: a child starts from this process as it is, importing nothing again, so a
        # stdin script, a notebook or a guard-less script works; SIGINT ignored in the child
        ctx = multiprocessing.get_context("fork")
        self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                         initializer=_ignore_sigint)

    def submit_all(self, fn, items):
        futs = {self._pool.submit(fn, item): i for i, item in enumerate(list(items))}
        try:
            for f in as_completed(futs):
                yield futs[f], f.result()
        finally:
            for f in futs:
                f.cancel()

    def close(self):
        self._pool.shutdown(wait=True, cancel_futures=True)


def _worker_env() -> dict:
    """Environment for embedded Dask workers: the package's folder on PYTHONPATH (so a
    script that put it on sys.path by hand still works) and the build overrides."""
    tools = os.path.dirname(PACKAGE_DIR)
    path = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    env = {"PYTHONPATH": os.pathsep.join([tools] + [p for p in path if p != tools])}
    for k in ("SATMD_BUILD", "SATMD_RIG_EMU", "SATMD_CTRL"):
        if k in os.environ:
            env[k] = os.environ[k]
    return env


# Dask settings for the embedded cluster (set while it and its Client are made; the
# nannies hand them to the worker processes). Measured on 2 cores, 200 s fw-davbg sweeps:
# - the nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536 (pre-spawn-environ), which
#   glibc takes as "no dynamic mmap threshold": every multi-MB array of a point (the
#   fast path reads ~19 MB of series per sweep) is mmapped and unmapped, ~20000 page
#   faults a point (x46), and the worker's rig-emu serve inherits it too; dropped here
#   (OMP/MKL/OPENBLAS_NUM_THREADS=1 stay: one point per core);
# - the idle background of scheduler, nannies and workers (statistical profiler every
#   10 ms, event-loop tick every 20 ms, memory monitor every 100 ms, work stealing every
#   100 ms, system monitor every 500 ms) took ~9 % of the two cores from the sweeps;
#   with these ~1.5 %. Points are similar and all submitted at once: no stealing needed.
EMBEDDED_DASK_CONFIG = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.scheduler.work-stealing": False,
    "distributed.deploy.cluster-repr-interval": "10s",
}


class DaskExecutor(Executor):
    kind = "dask"

    def __init__(self, workers: int | None, scheduler: str | None):
        try:
            from distributed import Client, LocalCluster
        except ImportError as e:  # pinned in tools/requirements.txt
            raise ExecutorError(f"executor 'dask' needs dask.distributed ({e}); "
                                f"use --executor local or run scripts/bootstrap.sh") from None
        self._cluster = None
        self.scheduler = scheduler
        if scheduler:
            self._client = Client(scheduler, timeout=30)
            self.workers = len(self._client.scheduler_info().get("workers", {}))
        else:
            import dask
            self.workers = workers or os.cpu_count() or 1
            old = os.environ.get("PYTHONPATH")
            os.environ["PYTHONPATH"] = _worker_env()["PYTHONPATH"]  # spawned workers read it
            try:
                with dask.config.set(EMBEDDED_DASK_CONFIG), _main_hidden(), _sigint_ignored():
                    self._cluster = LocalCluster(
                        host="127.0.0.1", dashboard_address=None, n_workers=self.workers,
                        threads_per_worker=1, processes=True, silence_logs=50,
                        env=_worker_env(),
                        # no dashboard; the scheduler's plain HTTP endpoint (health) on a
                        # free loopback port rather than 8787, so two clusters do not collide
                        scheduler_kwargs={"dashboard": False,
                                          "dashboard_address": "127.0.0.1:0"})
                    self._client = Client(self._cluster)
            finally:
                if old is None:
                    os.environ.pop("PYTHONPATH", None)
                else:
                    os.environ["PYTHONPATH"] = old

    @property
    def client(self):
        return self._client

    def submit_all(self, fn, items):
        from distributed import as_completed as dask_completed
        items = list(items)
        futs = self._client.map(fn, items, pure=False)
        index = {f.key: i for i, f in enumerate(futs)}
        try:
            for f in dask_completed(futs):
                yield index[f.key], f.result()
        finally:
            for f in futs:
                f.cancel()

    def describe(self) -> str:
        where = self.scheduler or "embedded LocalCluster on 127.0.0.1"
        return f"dask ({where}), {self.workers} worker{'s' if self.workers != 1 else ''}"

    def close(self):
        # quiet: a cluster closed while tasks run (Ctrl-C) logs a page of cancelled tasks
        quiet = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
        levels = [lg.level for lg in quiet]
        for lg in quiet:
            lg.setLevel(logging.CRITICAL)
        try:
            self._client.close()
            if self._cluster is not None:
                self._cluster.close()
        finally:
            for lg, lv in zip(quiet, levels):
                lg.setLevel(lv)


def _check_workers(workers):
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ExecutorError(f"workers={workers!r}: expected a whole number >= 1")
    return workers


def default_kind(scheduler: str | None = None) -> str:
    """The executor used when none is named: dask with a scheduler, else local."""
    return "dask" if scheduler else "local"


def make_executor(kind: str | None = None, workers: int | None = None,
                  scheduler: str | None = None) -> Executor:
    """An Executor of `kind` (dask | local | serial; None: default_kind); see the module
    docstring."""
    workers = _check_workers(workers)
    kind = kind or default_kind(scheduler)
    if scheduler is not None:
        if kind != "dask":
            raise ExecutorError(f"scheduler={scheduler!r} needs executor 'dask', not '{kind}'")
        if not (isinstance(scheduler, str) and scheduler.startswith(("tcp://", "tls://"))
                and ":" in scheduler.split("://", 1)[1]):
            raise ExecutorError(f"scheduler={scheduler!r}: expected tcp://HOST:PORT")
    if kind == "dask":
        return DaskExecutor(workers, scheduler)
    if kind == "local":
        return LocalExecutor(workers or os.cpu_count() or 1)
    if kind == "serial":
        return SerialExecutor()
    raise ExecutorError(f"executor '{kind}': allowed {', '.join(KINDS)}")


def package_zip(path: str | None = None) -> str:
    """A zip of the satmd_tools package (for Client.upload_file); returns its path."""
    path = path or os.path.join(tempfile.mkdtemp(prefix="satmd-pkg-"), "satmd_tools.zip")
    root = os.path.dirname(PACKAGE_DIR)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for dirpath, dirnames, files in os.walk(PACKAGE_DIR):
            dirnames[:] = [d for d in dirnames if d != "__pycache__"]
            for f in files:
                if f.endswith(".py"):
                    full = os.path.join(dirpath, f)
                    z.write(full, os.path.relpath(full, root))
    return path


def ship_package(client, rig_emu: str | None = None) -> None:
    """Make an existing cluster's workers able to run points: upload this package (a zip
    on each worker's sys.path) and, if given, point them at a rig-emu binary that exists
    at that absolute path on every worker (SATMD_RIG_EMU)."""
    client.upload_file(package_zip())
    if rig_emu:
        def _set(exe=rig_emu):
            os.environ["SATMD_RIG_EMU"] = exe
            return os.access(exe, os.X_OK)
        ok = client.run(_set)
        bad = [w for w, v in ok.items() if not v]
        if bad:
            raise ExecutorError(f"rig-emu '{rig_emu}' is not executable on worker(s) "
                                f"{', '.join(bad)}")


__all__ = ["Executor", "ExecutorError", "KINDS", "default_kind", "make_executor", "package_zip",
           "ship_package"]
