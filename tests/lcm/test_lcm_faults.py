"""Hostile traffic on the LCM bus: what the controller and the rig refuse, and count.

Each test injects exactly one fault; the comment says which."""

import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT
from satmd_tools.bus import lcm_netns, lcm_run

HERE = os.path.dirname(os.path.abspath(__file__))


def _probe(scenario, ctrl=None):
    p = lcm_netns.run([sys.executable, os.path.join(HERE, "fault_probe.py"),
                       ctrl or lcm_run.satmd_ctrl_path(), scenario],
                      capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_seq_2e62_frames_neither_poison_the_sequence_nor_overflow_frames_lost(built):
    # one sensor_frame with seq 2^62 amid a run, then 2^62 and 0 alternating
    s = _probe("seq_poison")
    real = [*range(20), 0, *range(1, 11)]
    answered = [q for q in s["cmd_seqs"] if q != 1 << 62]
    assert answered[:20] == list(range(20)), s["cmd_seqs"]   # nothing after the jump lost
    assert answered[-10:] == list(range(1, 11)), s["cmd_seqs"]
    assert set(real) <= set(answered)
    assert 0 <= s["frames_lost"] < 1000, s["frames_lost"]     # no signed overflow
    assert s["frames_out_of_order"] >= 10                    # the 2^62 frames, ignored
    assert s["frames_seq_refused"] >= 10                     # ... as jumps beyond the window
    assert s["seq_restarts"] >= 1 and s["seq_resyncs"] == 0  # the rig's restart, no takeover
    assert "seq jumps refused" in s["last_line"] and s["exit"] == 0


def test_non_lcm_datagrams_counted_in_telemetry(built):
    # five datagrams on the group that are not LCM: counted in ctrl_status, not only at exit
    s = _probe("garbage")
    assert s["frames_rejected_decode"] == 5, s["frames_rejected_decode"]
    assert s["datagrams_not_lcm"] == 5
    assert s["cmd_seqs"] == list(range(10))


def test_lockstep_period_and_jitter_not_taken_from_the_wire_t_s(built):
    # t_s of 1e300, NaN, -5 and seq x 1000 s: the period the core sees is seq x 2 ms
    s = _probe("wild_t_s")
    assert s["cmd_seqs"] == list(range(20))
    assert s["jitter_max_us"] == 0.0 and s["period_us"] == 2000.0, s
    flag_period = 32  # damper_cmd.FLAG_PERIOD
    assert not any(f & flag_period for f in s["cmd_flags"]), s["cmd_flags"]


def _rig_against_fake(tmp_path, scenario, rig_args, fake_s=20):
    from satmd_tools.run import runner
    fake = os.path.join(HERE, "fake_ctrl.py")
    prefix = tmp_path / "r"
    script = (f"'{sys.executable}' '{fake}' {scenario} {fake_s} & F=$!; "
              f"'{runner.rig_emu_path()}' run --model fw-davbg --set excitation.duration_s=3 "
              f"--out '{prefix}' --quiet --transport lcm {' '.join(rig_args)}; "
              f"echo rc=$?; kill $F 2>/dev/null; wait $F 2>/dev/null")
    p = lcm_netns.run(["sh", "-c", script], capture_output=True, text=True, timeout=120,
                      env={**os.environ, "PYTHONPATH": os.path.join(ROOT, "tools")})
    rc = int(p.stdout.strip().splitlines()[-1].split("=")[1])
    return rc, p.stderr, prefix


def test_lockstep_rig_refuses_nan_out_of_range_and_foreign_commands(built, tmp_path):
    # damper_cmd NaN, 1e6 V, -5 V from the controller; 9.9 V from another sender first
    import numpy as np
    rc, err, prefix = _rig_against_fake(tmp_path, "bad_values", ["--lcm-timeout", "0.5"])
    assert rc == 0, err
    cmd_V = np.load(f"{prefix}.npy")[:, 7]
    assert np.all(np.isfinite(cmd_V)) and cmd_V.min() >= 0.0 and cmd_V.max() <= 10.0
    assert not np.any(cmd_V == np.float32(9.9)), "the other sender's command was applied"
    c = json.load(open(f"{prefix}.json"))["counters"]
    frames = c["frames"]
    assert c["commands_not_finite"] == frames // 50, c
    assert c["commands_out_of_range"] == 2 * (frames // 50), c
    assert c["commands_invalid"] == 3 * (frames // 50), c
    assert c["controller"]["commands_wrong_sender"] >= frames, c["controller"]


def _rt_with_ctrl_dying(tmp_path, rig_args):
    """satmd-ctrl (fixed rate) stops after 1 s of a 3 s real-time run. The rig first, the
    controller once the rig's socket is open (it waits for the controller's first status,
    sent as the controller's 1 s begin): the rig's clock starts with the controller's
    whatever the time either takes to start (started together, a rig that took 0.26 s to
    start on a loaded machine saw the controller end at 0.74 s of its run)."""
    from satmd_tools.run import runner
    from satmd_tools.bus.launcher import pin, rt_prefix
    prefix = tmp_path / "rt"
    # placed and prioritised as lcm_run places a real-time loop: a controller at normal
    # priority (--rt off) answered only 65 % of the frames at load 15 and was lost at 0.85 s
    rig_rt = " ".join([*pin("loop"), *rt_prefix(50)])
    ctrl_rt = " ".join(pin("loop"))
    script = (f"{rig_rt} '{runner.rig_emu_path()}' run --model fw-davbg --set excitation.duration_s=3 "
              f"--out '{prefix}' --quiet --transport lcm --realtime --no-progress "
              f"--lcm-wait 60 --lcm-log '{prefix}.lcm' {' '.join(rig_args)} & R=$!; "
              f"while ! ss -Hulpn | grep -q '\"rig-emu\"'; do sleep 0.01; done; "
              f"{ctrl_rt} '{lcm_run.satmd_ctrl_path()}' --quiet --rt on --prio 55 --duration 1 & "
              f"wait $R; echo rc=$?; wait")
    p = lcm_netns.run(["sh", "-c", script], capture_output=True, text=True, timeout=60)
    rc = int([ln for ln in p.stdout.splitlines() if ln.startswith("rc=")][-1][3:])
    return rc, p.stderr, prefix


@pytest.mark.realtime
def test_realtime_rig_stops_when_the_controller_dies(built, tmp_path):
    # the controller killed 1 s into a real-time run: before, the rig held the last command
    # for the rest of the run and exited 0
    import numpy as np
    rc, err, prefix = _rt_with_ctrl_dying(tmp_path, [])
    assert rc == 1, err
    assert "the controller is lost" in err and "the run stopped there" in err, err
    doc = json.load(open(f"{prefix}.json"))
    c = doc["counters"]["controller"]
    assert c["controller_losses"] == 1 and 1.0 < c["controller_lost_first_s"] < 1.5, c
    assert 1.0 < doc["sim_s"] < 1.5 and "lost" in doc["failure"]
    t = np.load(f"{prefix}.npy")[:, 0]
    assert t[-1] < 1.5
    # the log says so too: analyze refuses it as incomplete
    p = subprocess.run([os.path.join(ROOT, "satmd"), "analyze", f"{prefix}.lcm", "--plot",
                        "none"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "incomplete" in p.stderr and "of the 3 s sweep" in p.stderr


@pytest.mark.realtime
def test_realtime_rig_goes_to_failsafe_when_told(built, tmp_path):
    # the same loss with --on-controller-loss failsafe=7: the run goes on at 7 V, exit 0
    import numpy as np
    rc, err, prefix = _rt_with_ctrl_dying(tmp_path, ["--on-controller-loss", "failsafe=7"])
    assert rc == 0, err
    assert "warning" in err and "fail-safe level" in err, err
    arr = np.load(f"{prefix}.npy")
    assert arr[-1, 0] > 2.9 and np.all(arr[arr[:, 0] > 1.6, 7] == 7.0)
    c = json.load(open(f"{prefix}.json"))["counters"]["controller"]
    assert c["controller_losses"] == 1 and c["steps_without_controller"] > 0


def test_bad_loss_policy_is_a_usage_error(built, tmp_path):
    from satmd_tools.run import runner
    p = subprocess.run([runner.rig_emu_path(), "run", "--model", "fw-davbg", "--out",
                        str(tmp_path / "x"), "--on-controller-loss", "failsafe=12"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2
    assert "--on-controller-loss failsafe=12: allowed: abort, hold, continue, failsafe=V " \
           "with V in 0 .. 10" in p.stderr, p.stderr


@pytest.mark.realtime
def test_realtime_rig_refuses_nan_out_of_range_and_foreign_commands(built, tmp_path):
    # the same hostile controller against the free-running rig; the fake is a Python
    # process at normal priority, which a loaded machine can hold off for 100 ms (a clean-
    # clone make test: "the controller is lost" at t = 1.412 s), so a loss is held, not the
    # end: what this asserts is what the rig does with the values, not the fake's timing
    import numpy as np
    rc, err, prefix = _rig_against_fake(tmp_path, "bad_values",
                                        ["--realtime", "--no-progress", "--on-controller-loss",
                                         "hold"])
    assert rc == 0, err
    cmd_V = np.load(f"{prefix}.npy")[:, 7]
    assert np.all(np.isfinite(cmd_V)) and cmd_V.min() >= 0.0 and cmd_V.max() <= 10.0
    assert not np.any(cmd_V == np.float32(9.9)) and np.any(cmd_V == 2.0)
    c = json.load(open(f"{prefix}.json"))["counters"]["controller"]
    assert c["commands_invalid"] > 0 and c["commands_out_of_range"] > 0, c
    assert c["commands_wrong_sender"] > 0, c
