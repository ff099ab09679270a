"""The rig follows the controller session, not its first address (issue 17, row 2).

satmd-ctrl announces a random session id (a boot nonce) in every ctrl_status; rig-emu
follows the session whose commands answer it and hands over explicitly (one warning line,
counted) when a restarted controller (a NEW process: another port) takes over or when the
session it followed never commanded (a stray status). Real LCM (udpm) in a private network
namespace, real satmd-ctrl processes.

Before the fix (base d5370f9) the rig kept the first ctrl_status sender for the whole
run: lockstep aborted "no command answered N frames in a row" after a restart and after a
stray status; real time with --on-controller-loss failsafe=5 refused every command of the
new controller (0 recoveries)."""

import json
import os
import sys

import pytest

from conftest import ROOT
from satmd_tools.bus import lcm_netns, lcm_run
from satmd_tools.run import runner

HERE = os.path.dirname(os.path.abspath(__file__))
STRAY = f"'{sys.executable}' '{os.path.join(HERE, 'stray_status.py')}'"


def _run(tmp_path, script, timeout=120):
    p = lcm_netns.run(["sh", "-c", script], capture_output=True, text=True, timeout=timeout,
                      env={**os.environ, "PYTHONPATH": os.path.join(ROOT, "tools")})
    rc = int([ln for ln in p.stdout.splitlines() if ln.startswith("rc=")][-1][3:])
    # the rig writes an empty r.json first (its outputs are writable) and the result at
    # the end: an empty one is a run that failed (rc != 0 says why, from its stderr)
    text = (tmp_path / "r.json").read_text() if (tmp_path / "r.json").exists() else ""
    return rc, p.stderr, json.loads(text) if text.strip() else {}


def _rig(tmp_path, sim_s, extra=""):
    return (f"'{runner.rig_emu_path()}' run --model fw-davbg --set excitation.duration_s={sim_s} "
            f"--out '{tmp_path}/r' --quiet --no-progress --transport lcm {extra}")


def _ctrl(args):
    return f"'{lcm_run.satmd_ctrl_path()}' --quiet --rt off {args}"


def test_lockstep_follows_a_controller_restarted_as_a_new_process(built, tmp_path):
    # controller 1 stops after 1 s of wall time; controller 2, a new process (another
    # port), starts 0.2 s later and serves the rest of the run
    script = (f"( {_ctrl('--mode lockstep --duration 1')}; sleep 0.2; "
              f"{_ctrl('--mode lockstep --duration 60')} ) & C=$!; "
              + _rig(tmp_path, 120, "--lcm-timeout 0.05 --lcm-max-timeouts 40")
              + "; echo rc=$?; kill $C 2>/dev/null; pkill -P $C 2>/dev/null; wait")
    rc, err, doc = _run(tmp_path, script)
    assert rc == 0, err[-1500:]
    c = doc["counters"]["controller"]
    assert c["controller_handovers"] == 1 and c["controller_sessions"] == 2, c
    assert "takes over from" in err and "stopped commanding (a restarted controller)" in err
    # the frames of the gap only: no abort, the new controller answered the rest
    assert 1 <= c["timeouts"] < 40, c
    assert c["ctrl_steps"] > 0.5 * c["frames_published"] - c["timeouts"], c


def test_lockstep_stray_status_first_never_locks_out_the_controller(built, tmp_path):
    # one stray ctrl_status (another process, another session) before the real controller
    script = (f"( sleep 0.3; {STRAY} 1 0; sleep 0.3; {_ctrl('--mode lockstep --duration 60')} ) "
              f"& C=$!; "
              + _rig(tmp_path, 10, "--lcm-timeout 0.05 --lcm-max-timeouts 40")
              + "; echo rc=$?; kill $C 2>/dev/null; pkill -P $C 2>/dev/null; wait")
    rc, err, doc = _run(tmp_path, script)
    assert rc == 0, err[-1500:]
    c = doc["counters"]["controller"]
    # the stray was heard first and replaced at the controller's first command: no
    # controller handed over (it never commanded), one session followed
    assert c["controller_handovers"] == 0 and c["controller_sessions"] == 1, c
    assert c["timeouts"] < 40, c
    assert "never sent a command (a stray status)" in err
    # the controller's newest status counts its steps up to a status period before the end
    assert c["ctrl_steps"] >= 0.98 * (c["frames_published"] - c["timeouts"]), c


def test_stray_statuses_during_the_run_change_nothing(built, tmp_path):
    # a stray sender announcing its session 20 times a second through a lockstep run:
    # counted, never followed, the controller answers every frame
    script = (f"{_ctrl('--mode lockstep --duration 60')} & C=$!; "
              f"{STRAY} 400 0.05 & S=$!; sleep 0.3; "
              + _rig(tmp_path, 30, "--lcm-timeout 0.5 --lcm-max-timeouts 3")
              + "; echo rc=$?; kill $C $S 2>/dev/null; wait")
    rc, err, doc = _run(tmp_path, script)
    assert rc == 0, err[-1500:]
    c = doc["counters"]["controller"]
    assert c["controller_handovers"] == 0 and c["controller_sessions"] == 1, c
    assert c["timeouts"] == 0 and c["status_wrong_sender"] > 0, c


@pytest.mark.realtime
def test_realtime_recovers_a_controller_restarted_as_a_new_process(built, tmp_path):
    # fixed-rate controller 1 stops after 1 s, controller 2 (new process) starts 0.3 s
    # later; the rig at failsafe=5 meanwhile, then follows controller 2. Placed and
    # prioritised as ./satmd's real-time loop is (launcher: one CPU, rig-emu FIFO 50,
    # satmd-ctrl FIFO 55 where permitted): at nice 0 beside a loaded make test, one run
    # lost the controller a second time, 100 ms without a command outside the restart
    from satmd_tools.bus import lcm_flood
    from satmd_tools.bus.launcher import pin, rt_prefix
    loop = " ".join(pin("loop"))
    ctrl_rt = "--rt on --prio 55" if rt_prefix(55) else "--rt off"
    rig_rt = " ".join(rt_prefix(50))
    ctrl = f"{loop} '{lcm_run.satmd_ctrl_path()}' --quiet {ctrl_rt}"
    script = (f"( {ctrl} --duration 1; sleep 0.3; {ctrl} --duration 30 ) & C=$!; {loop} {rig_rt} "
              + _rig(tmp_path, 4, "--realtime --on-controller-loss failsafe=5")
              + "; echo rc=$?; kill $C 2>/dev/null; pkill -P $C 2>/dev/null; wait")
    # the stall probe beside it: a stall of the machine itself (the CPU away from every
    # priority) of half the loss window or more may cost a loss of its own
    probe_out = str(tmp_path / "stall_probe.txt")
    probe = lcm_flood.probe_start(probe_out)
    try:
        rc, err, doc = _run(tmp_path, script, timeout=60)
    finally:
        lcm_flood.probe_stop(probe)
    machine = lcm_flood.probe_gaps(probe_out) if probe is not None else []
    window_us = 50 * 2000  # --controller-loss-periods (50) at 500 Hz
    long_stalls = sum(1 for a, b in machine if b - a >= window_us / 2)
    assert rc == 0, err[-1500:]
    c = doc["counters"]["controller"]
    assert c["controller_handovers"] == 1 and c["controller_sessions"] == 2, c
    assert 1 <= c["controller_losses"] <= 1 + long_stalls, (c, machine)
    assert c["controller_recoveries"] == c["controller_losses"], c
    # the restart's gap (~0.3 s, < 0.8 s at the 10 kHz integration), not the rest of the
    # run (before the fix: 29 004 steps, 0 recoveries, 1 242 commands refused)
    assert c["steps_without_controller"] < 0.8 * 10000 + sum(b - a for a, b in machine) / 100, c
    # only controller 2's commands before its first status (one status period at most)
    assert c["commands_wrong_sender"] < 100, c
    assert c["commands_applied"] > 0.5 * c["frames_published"], c
