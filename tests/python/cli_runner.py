"""`./satmd ARGS` for the tests, in a child forked from the test process.

A fresh `./satmd` costs ~0.3 s of CPU before the command does anything: bash, the
interpreter's start, numpy and the command line's modules imported again. That is most of
what ~180 commands in make test-unit cost (an analyze of a 20 s run: 0.30 s exec'd, 0.04 s
forked). So run() forks this process, which has those modules imported already, and the
child runs the command line as `./satmd` runs it: the repository as cwd, tools/ on
PYTHONPATH (for the processes it starts), stdin /dev/null, stdout and stderr fresh files
read back, the signals and the warning filters at a new interpreter's defaults, no logging
handlers but its own, no exit handlers but its own and the emulator worker's, and the
exit status of `python -m satmd_tools.cli` (an escaping exception: its traceback, 1). What
a test sees (status, stdout, stderr, files) is the command's. The process itself (the
wrapper script, the start-up's imports, signals to a process group) is tested by the tests
that run ./satmd (test_cli_startup, test_imports, test_executors_behave, test_fuzz_logs).
SATMD_TEST_EXEC=1 runs every command through ./satmd instead.
"""

import atexit
import functools
import io
import logging
import os
import signal
import subprocess
import sys
import tempfile
import time
import traceback
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SATMD = os.path.join(ROOT, "satmd")
TOOLS = os.path.join(ROOT, "tools")
_CLI_MAIN = os.path.join(TOOLS, "satmd_tools", "cli", "__main__.py")
# a new interpreter's filters (no -W, no PYTHONWARNINGS): pytest's are not the command's
_DEFAULT_FILTERS = [("default", None, DeprecationWarning, "__main__", 0),
                    ("ignore", None, DeprecationWarning, None, 0),
                    ("ignore", None, PendingDeprecationWarning, None, 0),
                    ("ignore", None, ImportWarning, None, 0),
                    ("ignore", None, ResourceWarning, None, 0)]


@functools.lru_cache(maxsize=None)
def _preload():
    """What nearly every command imports, once in this process (its children inherit it)."""
    import numpy  # noqa: F401
    from satmd_tools import cli
    cli.make_parser()
    from satmd_tools.analysis import frm, indices, rundata  # noqa: F401
    from satmd_tools.run import runner  # noqa: F401


def _child(args, out_fd, err_fd):
    """In the forked child: the command, as `python -m satmd_tools.cli ARGS`; never returns."""
    code = 1
    try:
        for s in signal.valid_signals():
            try:
                if callable(signal.getsignal(s)) and s != signal.SIGINT:
                    signal.signal(s, signal.SIG_DFL)
            except (OSError, ValueError, TypeError):
                pass
        signal.signal(signal.SIGINT, signal.default_int_handler)
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        os.dup2(out_fd, 1)
        os.dup2(err_fd, 2)
        sys.stdin = io.TextIOWrapper(io.FileIO(0, "r", closefd=False))
        sys.stdout = io.TextIOWrapper(io.FileIO(1, "w", closefd=False), encoding="utf-8")
        sys.stderr = io.TextIOWrapper(io.FileIO(2, "w", closefd=False), encoding="utf-8",
                                      errors="backslashreplace", line_buffering=True)
        sys.__stdin__, sys.__stdout__, sys.__stderr__ = sys.stdin, sys.stdout, sys.stderr
        os.chdir(ROOT)
        pp = os.environ.get("PYTHONPATH")
        os.environ["PYTHONPATH"] = TOOLS + (os.pathsep + pp if pp else "")
        sys.argv = [_CLI_MAIN, *args]
        warnings.filters[:] = list(_DEFAULT_FILTERS)
        warnings._filters_mutated()
        warnings.showwarning = warnings._showwarning_orig
        logging.root.handlers.clear()
        logging.root.setLevel(logging.WARNING)
        mp = sys.modules.get("multiprocessing.process")
        if mp is not None:
            mp._children = set()  # the test process's children are not this one's
        dt = sys.modules.get("dask.threaded")
        if dt is not None:
            dt.default_pool = None  # its threads stayed in the test process
        atexit._clear()
        fp = sys.modules.get("satmd_tools.run.fastpath")
        if fp is not None:
            atexit.register(fp._close)  # this child's own emulator worker, if it starts one
        atexit.register(logging.shutdown)
        from satmd_tools import cli
        try:
            code = cli.main(list(args))
        except SystemExit as e:
            code = e.code
        if code is None:
            code = 0
        elif not isinstance(code, int):
            print(code, file=sys.stderr)
            code = 1
    except BaseException:
        traceback.print_exc()
        code = 1
    # as an interpreter ends: its other threads joined (not the daemons), its exit handlers
    # run, its output flushed; each step on its own (one failing skips none of the others)
    for step in (_join_threads, atexit._run_exitfuncs, sys.stdout.flush, sys.stderr.flush):
        try:
            step()
        except BaseException:
            pass
    os._exit(code & 0xFF)


def _join_threads():
    """the child's threads that are not daemons (a fork from a thread other than the
    test's main one leaves threading's own shutdown unusable)"""
    import threading
    me = threading.current_thread()
    for t in threading.enumerate():
        if t is not me and not t.daemon and t.is_alive():
            t.join()


def run(*args, timeout=600) -> subprocess.CompletedProcess:
    """./satmd ARGS; CompletedProcess with text stdout and stderr (subprocess.run's)."""
    args = [str(a) for a in args]
    if os.environ.get("SATMD_TEST_EXEC") == "1":
        return subprocess.run([SATMD, *args], capture_output=True, text=True, timeout=timeout,
                              cwd=ROOT)
    _preload()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            _child(args, out.fileno(), err.fileno())
        status = None
        try:
            import select
            deadline = time.monotonic() + timeout
            with os.fdopen(os.pidfd_open(pid), "rb", buffering=0) as fd:
                poller = select.poll()
                poller.register(fd, select.POLLIN)
                while not poller.poll(max(0.0, deadline - time.monotonic()) * 1e3):
                    if time.monotonic() >= deadline:
                        raise subprocess.TimeoutExpired([SATMD, *args], timeout)
            _, status = os.waitpid(pid, 0)
        finally:
            if status is None:  # a timeout, or this process interrupted: no child left behind
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
        out.seek(0)
        err.seek(0)
        return subprocess.CompletedProcess([SATMD, *args], os.waitstatus_to_exitcode(status),
                                           _text(out.read()), _text(err.read()))


def _text(b: bytes) -> str:
    """as subprocess.run(text=True) reads it (universal newlines)"""
    return b.decode("utf-8", "replace").replace("\r\n", "\n").replace("\r", "\n")
