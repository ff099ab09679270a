"""tests/lcm: the closed loop over real LCM (udpm inside private network namespaces)."""

import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from satmd_tools import binaries  # noqa: E402
from satmd_tools.bus import lcm_netns, lcm_run  # noqa: E402
from satmd_tools.run import runner  # noqa: E402


@pytest.fixture(scope="session")
def built():
    """rig-emu, satmd-ctrl, the stall probe, the generated types and the jar; fail loudly
    if missing."""
    need = [runner.rig_emu_path(), lcm_run.satmd_ctrl_path(), binaries.stall_probe_path(),
            os.path.join(runner.build_dir(), "satmd-lcmtypes.jar"),
            os.path.join(runner.build_dir(), "msgs", "python", "satmd", "rig_truth.py")]
    missing = [p for p in need if not os.path.exists(p)]
    if missing:
        pytest.fail(f"not built: {', '.join(missing)} (make build, or set SATMD_BUILD)")
    ok, why = lcm_netns.available()
    if not ok:
        pytest.fail(f"LCM tests need a private network namespace: {why}")
    return need


# make test-lcm runs these files serially (mk/lcm.mk); with LCM_PYTEST_JOBS=2 on two
# pytest-xdist workers (--dist loadgroup: a test is a unit of its own unless it is in a
# group). Each test has its own network namespace (a fresh `unshare -n`, or a named one
# with the worker's pid in its name), its own tmp_path and free ports.
#
# The tests marked `realtime` run a loop on the wall clock (rig-emu --realtime, a fixed-rate
# satmd-ctrl, ./satmd live): they are one group, so one worker runs them one after the
# other, never two real-time loops side by side (that added failures: the loops share one
# CPU, launcher.pin), while the other worker runs the rest (lockstep loops, probes, refused
# input: nothing there depends on the wall clock). On a saturated machine that gained no
# wall time and cost CPU (mk/lcm.mk), hence serial by default.
REALTIME = "realtime"
# A module whose fixture runs a loop for all its tests (the lockstep run, the guard's
# controller) is one group: on one worker, run once (the soak's and the tuning run's
# fixtures are in the realtime group).
GROUPED = ("test_lcm_loop.py", "test_auth.py")
# ... but for the tests marked `alone`, which compare the loop's timing with and without a
# load of their own (the request flood: a second real-time loop on the same CPU beside
# it cost 11 fail-safe steps at load 15, 0..1 alone at load 16): they run after all the
# others (serial: last in the one pass; with workers: make test-lcm's pass -m alone)


def pytest_configure(config):
    config.addinivalue_line("markers", "alone: run by itself, with no other real-time "
                                       "loop beside it (make test-lcm runs it after the rest)")
    config.addinivalue_line("markers", "realtime: runs a loop on the wall clock; make "
                                       "test-lcm runs these one at a time, on one worker")


# tryfirst: before xdist's own hook, which reads the group marks to name the units (run
# after it, as before, the marks named nothing: the soak's and the guard's fixtures ran
# on both workers, twice)
@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    items.sort(key=lambda it: it.get_closest_marker("alone") is not None)  # stable: last
    for item in items:
        name = os.path.basename(str(item.fspath))
        if item.get_closest_marker(REALTIME):
            item.add_marker(pytest.mark.xdist_group(name=REALTIME))
        elif name in GROUPED:
            item.add_marker(pytest.mark.xdist_group(name=name))
