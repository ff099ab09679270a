"""The loop over LCM, as a user sees it.

* lockstep: satmd-ctrl against rig-emu over udpm gives the in-process runner's command
  sequence bit for bit, and the log analyses to the same I1/I2 as `./satmd eval`;
* real time: the thesis's online-tuning experiment (DaVBG, fixed sine 24.8 Hz, w = 5000
  changed live with `./satmd set`) halves the table's RMS velocity, read from the log;
* the jar decodes a logged message of each type by fingerprint (Java, as lcm-spy does);
* bad input to the controller is counted by reason, bad parameters rejected with the
  reason, a silent controller is reported by the rig instead of hanging it.
"""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT
from satmd_tools.analysis import frm, lcmlog
from satmd_tools.bus import lcm_netns, lcm_run
from satmd_tools.run import runner

SATMD = os.path.join(ROOT, "satmd")
SWEEP = ["excitation.duration_s=60"]      # a shorter sweep: identity does not need 200 s
# 12 s: the change is asked for after 5 s by a `./satmd set` started then (a Python start:
# measured 2 s late on a loaded machine), and 3 s of settling plus at least 1 s after it
TUNE_S = 12.0
TUNE = ["excitation.kind=sine", "excitation.freq_hz=24.8", f"excitation.duration_s={TUNE_S:g}",
        "controller.w=5000"]
# best w at 24.8 Hz for fw-davbg, from an in-process scan of w (5000 ... 0): the smallest
# RMS velocity is at w = 0 (the VBG end of DaVBG) for this tuning and loop rate
W_BEST = 0.0
T_SET_S = 5.0


def _satmd(*args, timeout=600):
    p = subprocess.run([SATMD, *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    return p


def _json(stdout):
    return json.loads([ln for ln in stdout.splitlines() if ln.strip()][-1])


def _messages(log, kind):
    """All decoded messages of one type from a log, in order."""
    import lcm
    types = {c.__name__: c for c in lcmlog.load_types().values()}
    cls = types[kind]
    fp = cls._get_packed_fingerprint()
    out = []
    for ev in lcm.EventLog(log, "r"):
        if ev.data[:8] == fp:
            out.append(cls.decode(ev.data))
    return out


@pytest.fixture(scope="module")
def lockstep(built, tmp_path_factory):
    d = str(tmp_path_factory.mktemp("lockstep"))
    doc = lcm_run.run_loop("fw-davbg", SWEEP, None, os.path.join(d, "lcm"))
    inproc = os.path.join(d, "inproc", "fw-davbg")
    os.makedirs(os.path.dirname(inproc))
    args = ["run", "--model", "fw-davbg", "--set", SWEEP[0], "--out", inproc, "--quiet"]
    runner.rig_emu(args)
    return doc, inproc


def test_lockstep_commands_bit_identical_to_inproc(lockstep):
    doc, inproc = lockstep
    assert doc["transport"] == "lcm-lockstep"
    c = doc["counters"]
    assert c["commands_invalid"] == 0 and c["seq_mismatch"] == 0
    assert c["controller"]["timeouts"] == 0
    # every command the controller published, by the frame it answers
    cmds = _messages(doc["log"], "damper_cmd")
    n_frames = int(round(60.0 * 500))
    assert [m.seq for m in cmds] == list(range(n_frames))
    want = np.load(inproc + ".npy")
    # in process: the command of frame k acts from sample k+1 (one-sample delay); the
    # trace has 4 rows per sample, row 4(k+1) carries it
    in_cmd = want[4::4, 7].astype(np.float32)
    got = np.array([m.cmd_V for m in cmds], dtype=np.float32)[: in_cmd.size]
    assert np.array_equal(got.view(np.uint32), in_cmd.view(np.uint32)), \
        f"first difference at frame {int(np.argmax(got != in_cmd))}"
    assert np.count_nonzero(np.diff(got)) > 1000  # the damper really switches
    # and the whole rig trace is the same to the last bit
    assert np.array_equal(np.load(doc["log"][:-4] + ".npy"), want)


def test_lockstep_log_analyses_to_eval_indices(lockstep):
    doc, _ = lockstep
    a = _satmd("analyze", doc["log"], "--json", "--brief", "--plot", "none")
    assert a.returncode == 0, a.stderr
    e = _satmd("eval", "--model", "fw-davbg", "--set", SWEEP[0], "--json")
    assert e.returncode == 0, e.stderr
    ja, je = _json(a.stdout), _json(e.stdout)
    assert ja["model"] == je["model"] == "fw-davbg"
    assert ja["I1"] == je["I1"] and ja["I2"] == je["I2"], (ja, je)
    log = lcmlog.load(doc["log"])
    assert log.meta["log"]["samples_interpolated"] == 0


def test_product_model_lockstep_equals_in_process(built, tmp_path):
    """fw-auto (estimator, schedule, adaptation, realistic sensors): satmd-ctrl over LCM in
    lockstep gives the in-process run's trace bit for bit, and its log the same I1/I2."""
    doc = lcm_run.run_loop("fw-auto", SWEEP, None, str(tmp_path / "lcm"))
    c = doc["counters"]
    assert c["commands_invalid"] == 0 and c["seq_mismatch"] == 0
    inproc = str(tmp_path / "inproc")
    runner.rig_emu(["run", "--model", "fw-auto", "--set", SWEEP[0], "--out", inproc, "--quiet"])
    assert np.array_equal(np.load(doc["log"][:-4] + ".npy"), np.load(inproc + ".npy"))
    a = _satmd("analyze", doc["log"], "--json", "--brief", "--plot", "none")
    e = _satmd("eval", "--model", "fw-auto", "--set", SWEEP[0], "--json")
    assert a.returncode == 0 and e.returncode == 0, a.stderr + e.stderr
    ja, je = _json(a.stdout), _json(e.stdout)
    assert ja["I1"] == je["I1"] and ja["I2"] == je["I2"], (ja, je)
    print(f"\nLCM lockstep fw-auto: I1 {ja['I1']:.4f} I2 {ja['I2']:.4f}, identical to in process")


@pytest.fixture(scope="module")
def tuning(built, tmp_path_factory):
    """Real time: rig free-running on the wall clock, satmd-ctrl on its 500 Hz timerfd
    (ticks phase-locked 150 us after the rig's samples, as a lab loop samples and answers
    in one cycle), w changed live from 5000 to the best value by `./satmd set` after 5 s."""
    d = str(tmp_path_factory.mktemp("tuning"))
    doc = lcm_run.run_loop("fw-davbg", TUNE, None, d, realtime=True,
                           at_set=[(T_SET_S, f"w={W_BEST:g}")])
    return doc


@pytest.mark.realtime
def test_online_tuning_halves_rms_velocity(tuning):
    doc = tuning
    (act,) = doc["actions"]
    assert act["status"] == 0 and "accepted" in act["answer"], act
    run = lcmlog.load(doc["log"])
    t, v = run["t_s"], run["xd_mps"]
    # when did the new w reach the controller? the first ctrl_status reporting it
    st = _messages(doc["log"], "ctrl_status")
    t_change = next(s.step for s in st if s.w_per_s == W_BEST) / 500.0
    # asked for at 5 s (on the runner's clock: the controller's step count, started on its
    # own, may read up to half a second off it; 4.95 s seen); at least 1 s left after 3 s
    # of settling (act["wall_s"]: when asked)
    assert T_SET_S - 0.5 <= t_change < TUNE_S - 4.0, (t_change, act)
    before = (t > t_change - 2.0) & (t < t_change)
    after = (t > t_change + 3.0) & (t < TUNE_S)
    rms_before = float(np.sqrt(np.mean(v[before] ** 2)))
    rms_after = float(np.sqrt(np.mean(v[after] ** 2)))
    print(f"online tuning: RMS primary velocity {1e3 * rms_before:.2f} mm/s at w=5000 -> "
          f"{1e3 * rms_after:.2f} mm/s at w={W_BEST:g} (change at t={t_change:.2f} s)")
    assert rms_after <= 0.5 * rms_before, (rms_before, rms_after)
    assert 3e-3 < rms_before < 20e-3  # the thesis's order of magnitude: ~8 mm/s


@pytest.mark.realtime
def test_tuning_log_analysed_per_parameter_span(tuning):
    """The change `./satmd set` made is in the log (ctrl_param_change): analyze splits the
    run there and reports the controller's w in force on each side, with its RMS."""
    a = _satmd("analyze", tuning["log"], "--json", "--brief", "--plot", "none")
    assert a.returncode == 0, a.stderr
    sp = _json(a.stdout)["param_spans"]
    assert len(sp) == 2 and sp[0]["in_force"]["w_per_s"] == 5000.0
    assert [(c["key"], c["old"], c["new"], c["sender"]) for c in sp[1]["changed"]] == [
        ("w_per_s", 5000.0, W_BEST, 1)]
    # the split is where the change reached the controller (its step; the first status
    # reporting it follows within a status period), not where it was asked for
    st = _messages(tuning["log"], "ctrl_status")
    t_change = next(s.step for s in st if s.w_per_s == W_BEST) / 500.0
    assert sp[1]["in_force"]["w_per_s"] == W_BEST and sp[1]["t_from_s"] >= T_SET_S - 0.5
    assert abs(sp[1]["t_from_s"] - t_change) < 0.25, (sp[1]["t_from_s"], t_change)
    assert sp[1]["xd_rms_mps"] < sp[0]["xd_rms_mps"]
    assert sp[0]["I1"] is None and "not a sweep" in sp[0]["why"]  # a fixed sine: no FRM


@pytest.mark.realtime
def test_java_decodes_each_type_by_fingerprint(tuning):
    log = tuning["log"]
    b = runner.build_dir()
    lcm_jar = os.path.join(os.path.dirname(lcm_run.lcm_bin("x")), "..", "share", "java",
                           "lcm.jar")
    cp = os.pathsep.join([os.path.join(b, "satmd-lcmtypes.jar"), lcm_jar])
    src = os.path.join(os.path.dirname(__file__), "DecodeLog.java")
    # one JVM that compiles the source in memory and runs it (java's source-file mode), with
    # the quick JIT tier and one GC thread: the same decode as javac then java, at half the
    # CPU (measured 1.4-1.6 s against 2.8-4.0 s at load 12-14)
    p = subprocess.run(["java", "-XX:TieredStopAtLevel=1", "-XX:+UseSerialGC", "-cp", cp, src,
                        log], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    got = {}
    for ln in p.stdout.splitlines():
        kind, *kv = ln.split(" ")
        got[kind] = dict(x.split("=", 1) for x in kv)
    for kind in ("sensor_frame", "damper_cmd", "ctrl_status", "ctrl_params", "rig_truth",
                 "run_info"):
        assert kind in got, f"no {kind} decoded by Java: {p.stdout}"
        py = _messages(log, kind)[-1]  # the same (last) message, decoded by Python
        j = got[kind]
        assert int(j["count"]) == len(_messages(log, kind))
        assert int(j["utime"]) == py.utime
    assert got["sensor_frame"]["seq"] == str(round(TUNE_S * 500) - 1)
    assert got["sensor_frame"]["channel"] == "SATMD_SENSOR"
    # the last command: the law's 0 or 10 V, or the fail-safe level when the controller
    # stepped on without frames after the rig's end (its teardown late on a loaded machine)
    cmd = _messages(log, "damper_cmd")[-1]
    assert np.float32(float(got["damper_cmd"]["cmd_V"])) == np.float32(cmd.cmd_V)
    assert 0.0 <= cmd.cmd_V <= 10.0
    assert float(got["ctrl_params"]["w_per_s"]) == W_BEST and got["ctrl_params"]["mask"] == "2"
    assert got["run_info"]["model"] == "fw-davbg" and got["run_info"]["is_final"] == "true"
    assert float(got["ctrl_status"]["w_per_s"]) == W_BEST
    assert float(got["ctrl_status"]["rate_hz"]) == 500.0 and got["ctrl_status"]["mode"] == "0"
    assert got["rig_truth"]["n"] == "4" and float(got["rig_truth"]["f_exc_hz"]) == 24.8
    # the online change, announced and logged, decoded by the same jar lcm-spy loads
    ch = got["ctrl_param_change"]
    assert ch["key"] == "w_per_s" and float(ch["new_value"]) == W_BEST and ch["count"] == "1"
    assert float(ch["old_value"]) == 5000.0 and ch["sender_id"] == "1"
    assert ch["channel"] == "SATMD_PARAM_CHANGE"


def test_controller_counts_bad_input_and_rejects_bad_params(built):
    probe = os.path.join(os.path.dirname(__file__), "ctrl_probe.py")
    p = lcm_netns.run([sys.executable, probe, lcm_run.satmd_ctrl_path()], capture_output=True,
                      text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    s = _json(p.stdout)
    assert s["frames_rejected_decode"] == 1   # garbage bytes on SATMD_SENSOR
    assert s["frames_rejected_nan"] == 1      # accel NaN
    assert s["frames_rejected_range"] == 1    # accel 1e4 m/s^2
    assert s["frames_rejected_stuck"] == 0    # the same reading in 3 frames is no stuck channel
    # then 120 more frames reading the same values: from the 100th repeat refused as a stuck
    # channel, and stale_limit (5) refusals later the fail-safe level
    st = s["stuck"]
    assert st["frames_received"] == s["frames_received"] + 120, st
    assert 10 <= st["frames_rejected_stuck"] <= 120, st
    assert st["steps_failsafe"] > 0, st
    assert s["frames_lost"] == 2              # seq 3, 4 never arrived (4 came late)
    assert s["frames_out_of_order"] == 1      # seq 4 after 5: ignored
    assert s["cmd_seqs"] == [0, 1, 2, 5, 6]   # every accepted frame answered, bad ones too
    assert all(0.0 <= v <= 10.0 for v in s["cmd_V"])
    # w_per_s=-5 (request 11) was still queued when request 13 set w_per_s=200: replaced
    # (superseded, answered as such), so only law=7 is refused
    assert s["params_rejected"] == 1 and s["params_accepted"] == 2
    assert s["params_superseded"] == 1 and s["writer_id"] == 1 and s["writes_denied"] == 0
    assert "outside 0 .. 4" in s["last_reject"] and s["last_reject"].startswith("law=7")
    assert s["w_per_s"] == 200.0 and s["cmd_on_V"] == 8.0 and s["last_request_id"] == 13
    assert s["exit"] == 0 and "stopped (SIGTERM)" in s["last_line"]


def test_rig_reports_a_silent_controller(built, tmp_path):
    # no controller at all: a clear error after --lcm-wait, not a hang
    script = (f"{runner.rig_emu_path()} run --model fw-davbg --out {tmp_path}/a --quiet "
              f"--transport lcm --lcm-wait 0.5")
    p = lcm_netns.run(["sh", "-c", script], capture_output=True, text=True, timeout=30)
    assert p.returncode == 1
    assert "no ctrl_status from a controller" in p.stderr and "satmd-ctrl" in p.stderr
    # a controller that dies mid-run: timeouts reported, the run aborted with the count
    script = (f"{lcm_run.satmd_ctrl_path()} --mode lockstep --quiet --duration 0.5 & "
              f"{runner.rig_emu_path()} run --model fw-davbg --out {tmp_path}/b --quiet "
              f"--transport lcm --lcm-timeout 0.05 --lcm-max-timeouts 3")
    p = lcm_netns.run(["sh", "-c", script], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1, p.stderr
    assert "no command answered 3 frames in a row" in p.stderr, p.stderr
    # the two frames before the third (the abort) each warned, consecutive; on a loaded
    # machine a frame the live controller answered later than 0.05 s warns too (held,
    # then the loop went on: seen once in a CI run, frame 2324 of a run aborted later)
    missed = [int(n) for n in re.findall(r"warning: lcm lockstep: no command for frame (\d+)",
                                         p.stderr)]
    assert len(missed) >= 2 and missed[-1] == missed[-2] + 1, p.stderr


@pytest.mark.realtime
def test_fixed_rate_controller_keeps_its_500_hz(built, tmp_path):
    """satmd-ctrl on its own timerfd against the free-running rig: it steps at its rate
    whatever the frames do, uses the newest frame, and reports its timing."""
    doc = lcm_run.run_loop("fw-davbg", ["excitation.duration_s=4"], None, str(tmp_path),
                           realtime=True)
    assert doc["transport"] == "lcm-realtime"
    st = _messages(doc["log"], "ctrl_status")
    first = next(s for s in st if s.step > 0)
    last = st[-1]
    wall_s = (last.utime - first.utime) * 1e-6
    # the ticks of its own clock, not the frames': its steps and the ticks it missed, which
    # it counts (a clean-clone run on a noisy machine: 440 steps a second, the rest missed
    # while the machine held the CPU)
    ticks = (last.step + last.overruns) - (first.step + first.overruns)
    rate = ticks / wall_s
    assert 0.97 * 500 < rate < 1.03 * 500, (rate, last.overruns)
    assert last.mode == 0 and last.rate_hz == 500.0
    assert last.rt_note  # SCHED_FIFO/mlockall outcome, either way
    assert 0 < last.jitter_p99_us < 2000.0               # measured, below one period
    used = last.frames_received - last.frames_skipped - last.frames_out_of_order
    assert used > 0.9 * doc["counters"]["frames"]
    c = doc["counters"]["controller"]
    assert c["commands_applied"] > 0.9 * last.step
