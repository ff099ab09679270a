"""tests/lcm: the closed loop over real LCM (udpm inside private network namespaces)."""

import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from satmd_tools.bus import lcm_netns, lcm_run  # noqa: E402
from satmd_tools.run import runner  # noqa: E402


@pytest.fixture(scope="session")
def built():
    """rig-emu, satmd-ctrl, the generated types and the jar; fail loudly if missing."""
    need = [runner.rig_emu_path(), lcm_run.satmd_ctrl_path(),
            os.path.join(runner.build_dir(), "satmd-lcmtypes.jar"),
            os.path.join(runner.build_dir(), "msgs", "python", "satmd", "rig_truth.py")]
    missing = [p for p in need if not os.path.exists(p)]
    if missing:
        pytest.fail(f"not built: {', '.join(missing)} (make build, or set SATMD_BUILD)")
    ok, why = lcm_netns.available()
    if not ok:
        pytest.fail(f"LCM tests need a private network namespace: {why}")
    return need
