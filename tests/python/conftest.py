"""Shared pytest set-up for tests/python: import path, the ./satmd runner, the emulator."""

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from satmd_tools import reference, runner  # noqa: E402

SATMD = os.path.join(ROOT, "satmd")


def rig_emu_path():
    return runner.rig_emu_path()


def run_satmd(*args, timeout=600):
    """Run ./satmd; returns CompletedProcess (text)."""
    return subprocess.run([SATMD, *args], capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT)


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
