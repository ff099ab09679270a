"""tests/fuzz: the sanitized lockstep loop (make test-sanitize) imports satmd_tools."""

import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from satmd_tools.bus import lcm_netns, lcm_run  # noqa: E402
from satmd_tools.run import runner  # noqa: E402


@pytest.fixture(scope="session")
def built():
    """The instrumented build's binaries (SATMD_BUILD=build-fuzz) and a network namespace."""
    need = [runner.rig_emu_path(), lcm_run.satmd_ctrl_path(), lcm_run.logger_path()]
    missing = [p for p in need if not os.path.exists(p)]
    if missing:
        pytest.fail(f"not built: {', '.join(missing)} (make fuzz-build)")
    ok, why = lcm_netns.available()
    if not ok:
        pytest.fail(f"the loop over LCM needs a private network namespace: {why}")
    return need
