"""Shared pytest set-up for tests/python: import path, the ./satmd runner, the emulator."""

import json
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from satmd_tools.analysis import reference  # noqa: E402
from satmd_tools.run import runner  # noqa: E402

SATMD = os.path.join(ROOT, "satmd")


def rig_emu_path():
    return runner.rig_emu_path()


def run_satmd(*args, timeout=600):
    """./satmd ARGS; returns CompletedProcess (text). The command runs in a child forked
    from this process (cli_runner: the same command, without a new interpreter's start)."""
    import cli_runner
    return cli_runner.run(*args, timeout=timeout)


def last_json(stdout):
    lines = [ln for ln in stdout.splitlines() if ln.strip()]
    assert lines, "no output"
    return json.loads(lines[-1])


@pytest.fixture(scope="session")
def rig_emu():
    """The emulator binary; the suites that need it fail loudly (not skip) without it."""
    exe = rig_emu_path()
    if not os.access(exe, os.X_OK):
        pytest.fail(f"rig-emu not built at {exe} (make build, or set SATMD_RIG_EMU)")
    return exe


REFERENCE_SWEEPS = reference.ALL_MODELS + ("bare",)


@pytest.fixture(scope="session")
def reference_results(rig_emu):
    """`./satmd eval --model M --json` for every reference model, full 200 s sweeps,
    two at a time (the machine has 2 cores), once per session: {model: result dict}."""
    from concurrent.futures import ThreadPoolExecutor

    def one(model):
        p = run_satmd("eval", "--model", model, "--json")
        assert p.returncode == 0, f"eval --model {model}: {p.stderr}"
        return model, last_json(p.stdout)

    with ThreadPoolExecutor(max_workers=2) as ex:
        return dict(ex.map(one, REFERENCE_SWEEPS))


# pytest-xdist (make test-unit: -n PYTEST_JOBS --dist loadgroup) hands tests to its workers
# one by one, and a module- or session-scoped fixture is computed once per *worker*: a module
# split over two workers ran its fixture twice (reference_results: twelve 200 s sweeps, on
# both workers). The tests that share such a fixture form one xdist group, so one worker runs
# them and the fixture once; every other test is still handed out alone. Only the fixtures
# of tests/ count (not pytest's own, such as tmp_path_factory), and not the cheap ones (the
# binary's path).
CHEAP_SHARED = {"rig_emu"}
TESTS_DIR = os.path.join(ROOT, "tests") + os.sep


def _ours(fixturedef):
    import inspect
    try:
        return inspect.getfile(fixturedef.func).startswith(TESTS_DIR)
    except TypeError:
        return False


@pytest.hookimpl(tryfirst=True)   # before xdist's own hook reads the marks (--dist loadgroup)
def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker("xdist_group"):
            continue
        info = getattr(item, "_fixtureinfo", None)
        for name in (info.names_closure if info else ()):
            defs = info.name2fixturedefs.get(name)
            if not defs or name in CHEAP_SHARED or not _ours(defs[-1]):
                continue
            scope = defs[-1].scope
            if scope in ("module", "package"):
                item.add_marker(pytest.mark.xdist_group(item.module.__name__))
                break
            if scope == "session":
                item.add_marker(pytest.mark.xdist_group(name))
                break
