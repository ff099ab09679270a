"""The closed loop's launcher (satmd_tools.bus.launcher.run_three, used by lcm_run and
live_can): start order, failures named by process, and no child left when it returns or
raises, whatever the children do on the way out."""

import json
import os
import time

import pytest

from satmd_tools.bus import launcher
from satmd_tools.bus.launcher import LoopError, run_three

# sh, not python: a child ready in milliseconds on a loaded machine (the launcher gives
# logger and controller 0.3 s before it looks)
WAIT = "while :; do sleep 0.05; done"
LOGGER = ["sh", "-c", f"trap 'exit 0' INT; {WAIT}"]   # stays until SIGINT


def _ctrl(ignore_term=False):
    return ["sh", "-c", ("trap '' TERM; " if ignore_term else "") +
            """echo '{"can": {"rx": 3}}'; echo 'satmd-ctrl: stopped after 7 steps' >&2; """ + WAIT]


def _rig(code=0, doc=None):
    return ["sh", "-c", f"echo '{json.dumps(doc or {'sim_s': 1.0})}'; "
            f"echo 'rig-emu: error: no valid command' >&2; exit {code}"]


def _gone(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    with open(f"/proc/{pid}/stat") as f:  # a zombie is gone too (waited for elsewhere)
        return f.read().split()[2] == "Z"


@pytest.fixture
def children(monkeypatch):
    """The pids run_three starts."""
    pids = []
    real = launcher.start

    def start(argv, **kw):
        p = real(argv, **kw)
        pids.append(p.pid)
        return p
    monkeypatch.setattr(launcher, "start", start)
    return pids


def test_a_loop_runs_and_every_process_is_gone(children, tmp_path):
    err = tmp_path / "ctrl.err"
    ran = run_three(LOGGER, _ctrl(), _rig(doc={"sim_s": 2.5}), ctrl_err_path=str(err),
                    ctrl_stdout=True)
    assert ran.doc == {"sim_s": 2.5}
    assert launcher.controller_summary(ran.ctrl_err) == "satmd-ctrl: stopped after 7 steps"
    assert json.loads(ran.ctrl_out)["can"] == {"rx": 3} and ran.ctrl_status == -15
    assert "stopped after 7 steps" in err.read_text()
    assert len(children) == 3 and all(_gone(p) for p in children)


def test_a_controller_that_ignores_sigterm_is_killed(children):
    t0 = time.monotonic()
    ran = run_three(LOGGER, _ctrl(ignore_term=True), _rig())
    assert ran.ctrl_status == -9 and 5.0 <= time.monotonic() - t0 < 20
    assert all(_gone(p) for p in children)


def test_failures_name_the_process_and_leave_nothing(children):
    with pytest.raises(LoopError, match=r"^rig-emu: error: no valid command \(see x\)$"):
        run_three(LOGGER, _ctrl(), _rig(code=3), where=" (see x)")
    assert len(children) == 3 and all(_gone(p) for p in children)
    children.clear()
    with pytest.raises(LoopError, match=r"^satmd-ctrl exited: bad --set$"):
        run_three(LOGGER, ["sh", "-c", "echo 'bad --set' >&2; exit 2"], _rig())
    assert len(children) == 2 and all(_gone(p) for p in children)   # the rig never started
    children.clear()
    with pytest.raises(LoopError, match=r"^satmd-logger exited 4$"):  # the log is incomplete
        run_three(["sh", "-c", f"trap 'exit 4' INT; {WAIT}"], _ctrl(), _rig())
    assert all(_gone(p) for p in children)
