"""The closed loop over SocketCAN in a real Linux kernel (make test-vcan).

One VM run (tests/can/vcan_run.py: Debian's kernel with can/can-raw/vcan under
qemu TCG) leaves its results in a directory; these tests read them:

* lockstep over vcan0 gives the same command sequence and the same I1/I2 as
  the in-process run of the same configuration (through the same codec, on the
  same CPU), sample by sample (on an 8 s sweep: the equality is per sample);
* real time over vcan0 (rig on the wall clock, controller stepping on each
  RIG_SYNC) completes the 15 s sweep with I1/I2 within 5 % of its lockstep
  reference, the in-process run of that configuration (which lockstep over
  vcan0 equals bit for bit, as above), and counts frame drops (zero expected);
  the same with the controller on its own timer (phase-locked to the samples)
  is reported;
* the candump -L recording decodes with cantools against msgs/satmd.dbc into
  the values the emulator logged, every frame passing the E2E Profile 2 check;
* a corrupted CRC, a stale counter, a short frame, an unknown identifier, an
  INVALID sensor value and bad parameters sent with cansend are rejected and
  counted by the controller, in its exit report and in its CTRL_COUNTERS frames;
  so are a sample whose RIG_SYNC says seq 2^31 (ignored, the real samples after it
  answered) and error frames sent from a raw socket (cansend of a CAN_ERR_FLAG identifier;
  bus-off: the damper at the fail-safe level until the restarted frame);
* python3 and ./satmd run in the guest (a stdlib AF_CAN socket on vcan0).
* the dashboard over CAN: `./satmd live --can vcan0` and its bridge (`./satmd dashboard
  --serve-bridge`) in the guest, `./satmd dashboard --remote` and headless chromium on this
  machine through one forwarded loopback port (restrict=on).

SATMD_VCAN_RESULTS=DIR reuses the results of an earlier run instead of booting.
"""

import csv
import json
import os
import re
import struct
import sys

import numpy as np
import pytest

cantools = pytest.importorskip("cantools")
from cantools.autosar import end_to_end as e2e  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, HERE)
DBC = os.path.join(ROOT, "msgs", "satmd.dbc")
BUILD = os.environ.get("SATMD_BUILD", os.path.join(ROOT, "build"))

from satmd_tools.analysis import frm  # noqa: E402


@pytest.fixture(scope="session")
def res():
    d = os.environ.get("SATMD_VCAN_RESULTS")
    if not d:
        import vcan_run
        d = os.path.join(BUILD, "vcan")
        rc = vcan_run.main(["--build", BUILD, "--out", d])
        assert rc == 0, f"the VM run failed (status {rc}); see {d}/vm.log and {d}/console.log"
    return d


@pytest.fixture(scope="session")
def db():
    return cantools.database.load_file(DBC)


def load_run(res, name):
    with open(os.path.join(res, name + ".json")) as f:
        meta = json.load(f)
    return np.load(os.path.join(res, name + ".npy")), meta


def indices(trace, meta):
    a = frm.analyse(trace[:, 1], trace[:, 2], meta["analysis_rate_hz"], meta["k_Npm"], meta["f_primary_hz"])
    return a.indices.I1, a.indices.I2


# The real-time runs' reference: the in-process run of their configuration (lockstep over
# vcan0 equals it bit for bit: test_lockstep_over_vcan_equals_in_process)
RT_REF = "rtref"


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def ctrl_report(res, name):
    with open(os.path.join(res, name + "_ctrl.json")) as f:
        lines = [ln for ln in f.read().splitlines() if ln.startswith("{")]
    assert lines, f"{name}: no JSON report from satmd-ctrl (see {name}_ctrl.err)"
    return json.loads(lines[-1])["can"]


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


CANDUMP = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]{3})#([0-9A-Fa-f]*)$")


def read_candump(path):
    out = []
    with open(path) as f:
        for ln in f:
            m = CANDUMP.match(ln.strip())
            if m:
                out.append((float(m.group(1)), int(m.group(3), 16), bytes.fromhex(m.group(4))))
    return out


def test_every_vm_step_succeeded(res):
    with open(os.path.join(res, "steps.txt")) as f:
        steps = dict(ln.split() for ln in f if ln.strip())
    want = ["python_can_socket", "python_cantools", "satmd_cli", "inproc", "lockstep_emu", "lockstep_ctrl", "product_inproc", "product_lockstep_emu",
            "product_lockstep_ctrl", "realtime_emu", "realtime_ctrl", "rtfixed_emu",
            "rtfixed_ctrl", "inject_ctrl", RT_REF]
    assert [k for k in want if steps.get(k) != "0"] == [], steps
    with open(os.path.join(res, "timing.json")) as f:
        t = json.load(f)
    with open(os.path.join(res, "boot_s.txt")) as f:
        boot = float(f.read())
    print(f"\nvcan: VM total {t['total_s']:.0f} s (image {t.get('image_bytes', 0) / 1e6:.1f} MB, built in "
          f"{t['image_s']:.1f} s; guest script started {boot:.1f} s after boot)")
    prof = os.path.join(res, "vm_profile.txt")
    if os.path.exists(prof):  # each step's wall and qemu's CPU on this machine (vcan_run.profile)
        rows, w0, c0 = [], t["image_s"], 0.0
        with open(prof) as f:
            for ln in f:
                w, c, what = ln.split(" ", 2)
                rows.append(f"{what.strip()} {float(w) - w0:.1f}/{float(c) - c0:.1f}")
                w0, c0 = float(w), float(c)
        print("vcan: wall/qemu CPU [s] up to each step's end: " + ", ".join(rows))


def test_python_and_the_cli_run_in_the_guest(res):
    """python3 of the image binds a raw CAN socket on vcan0 (the kernel's SocketCAN, not a
    fake), loads the DBC with cantools, and ./satmd parses its command line."""
    with open(os.path.join(res, "python_smoke.out")) as f:
        out = f.read()
    assert "bound vcan0" in out, out
    n = int(re.search(r"(\d+) messages", out).group(1))
    assert n >= 10, out
    with open(os.path.join(res, "satmd_help.out")) as f:
        assert "usage: satmd" in f.read()


@pytest.mark.parametrize("prefix", ["", "product_"])
def test_lockstep_over_vcan_equals_in_process(res, prefix):
    """fw-davbg (prefix "") and the product model fw-auto ("product_")."""
    ref, ref_meta = load_run(res, prefix + "inproc")
    ls, ls_meta = load_run(res, prefix + "lockstep")
    assert ref_meta["transport"] == "can-inproc" and ls_meta["transport"] == "can-lockstep"
    assert ls.shape == ref.shape
    # the command sequence, sample by sample, bit for bit
    ref_rows = read_csv(os.path.join(res, prefix + "inproc.csv"))
    ls_rows = read_csv(os.path.join(res, prefix + "lockstep.csv"))
    assert len(ls_rows) == len(ref_rows) > 1000
    diff = [r["seq"] for r, q in zip(ref_rows, ls_rows) if r["cmd_V"] != q["cmd_V"] or r["seq"] != q["seq"]]
    assert diff == [], f"{len(diff)} samples with another command, first seq {diff[:5]}"
    # hence the same trajectory and the same indices
    assert np.array_equal(ls[:, 7], ref[:, 7])
    assert np.array_equal(ls, ref)
    i_ref, i_ls = indices(ref, ref_meta), indices(ls, ls_meta)
    assert i_ls == i_ref
    c = ls_meta["counters"]["controller"]
    assert c["timeouts"] == 0 and c["stale_answers"] == 0 and c["invalid_answers"] == 0
    if prefix == "product_":  # an error frame went over the bus during this run: both ends counted it
        k = ctrl_report(res, "product_lockstep")
        assert (c["rig_rx_error_frames"], k["rx_error_frames"], k["last_err_class"]) == (1, 1, "controller"), \
            (c["rig_rx_error_frames"], k["rx_error_frames"], k["last_err_class"])
    n_on = int((np.diff((ref[:, 7] > 5).astype(int)) == 1).sum())
    print(f"\nvcan lockstep {ls_meta['model']}: {len(ls_rows)} samples, {n_on} OFF->ON switches identical to in process; "
          f"I1 {i_ls[0]:.4f} I2 {i_ls[1]:.4f} (in process {i_ref[0]:.4f} / {i_ref[1]:.4f}); "
          f"round trip median {c['rtt_median_us']:.0f} us, p99 {c['rtt_p99_us']:.0f} us (TCG); "
          f"{ls_meta['sim_s']:.0f} s simulated in {ls_meta['wall_s']:.1f} s")


@pytest.mark.parametrize("prefix,which", [("", "model"), ("product_", "product")])
def test_the_guests_baseline_code_gives_this_machines_bytes(res, prefix, which):
    """The guest's CPU (qemu's default model) has no AVX2, so its rig-emu runs the baseline
    clones where this machine runs the AVX2 ones (the sensors' normal draws, GaussStream;
    fw-auto's noisy sensors draw 8 normals a sample): its in-process run over the CAN codec
    (fw-davbg, and the product model) is, byte for byte, the run of the same binary and
    arguments here (.npy and the CAN log)."""
    with open(os.path.join(res, "cpu_flags.txt")) as f:
        flags = f.read().split()
    if "avx2" in flags:
        pytest.skip("the guest's CPU has AVX2: both runs take the same code paths")
    import subprocess
    import tempfile
    with open(os.path.join(res, "run.json")) as f:  # what vcan_run gave the guest
        run = json.load(f)
    model = run[which]
    with tempfile.TemporaryDirectory() as d:
        p = subprocess.run([os.path.join(BUILD, "bin", "rig-emu"), "run", "--model", model, *run["pair_sets"],
                            "--transport", "can-inproc", "--can-log", os.path.join(d, "r.csv"),
                            "--out", os.path.join(d, "r"), "--quiet"], capture_output=True, text=True,
                           timeout=120)
        assert p.returncode == 0, p.stderr
        for ext in (".npy", ".csv"):
            with open(os.path.join(d, "r" + ext), "rb") as a, open(os.path.join(res, prefix + "inproc" + ext), "rb") as b:
                assert a.read() == b.read(), f"{prefix}inproc{ext}: the guest's bytes differ from this machine's"
    print(f"\nvcan {model}: the guest (no AVX2) and this machine (AVX2) wrote the same bytes")


def test_realtime_within_5_percent_of_lockstep_and_drops_counted(res):
    ref, ref_meta = load_run(res, RT_REF)
    rt, rt_meta = load_run(res, "realtime")
    assert rt_meta["transport"] == "can-realtime"
    assert ref_meta["transport"] in ("can-inproc", "can-lockstep")
    assert rt_meta["sim_s"] == pytest.approx(ref_meta["sim_s"])  # the sweep completed
    i_ref, i_rt = indices(ref, ref_meta), indices(rt, rt_meta)
    dev = [abs(a / b - 1) for a, b in zip(i_rt, i_ref)]
    c = rt_meta["counters"]["controller"]
    k = ctrl_report(res, "realtime")
    drops = {"ctrl_kernel_drops": k["rx_kernel_drops"], "ctrl_lost": k["rx_lost"],
             "ctrl_rejected": k["rx_crc"] + k["rx_repeated"] + k["rx_sequence"] + k["rx_dlc"] + k["rx_unknown_id"],
             "ctrl_incomplete": k["samples_incomplete"], "rig_kernel_drops": c["rig_rx_kernel_drops"],
             "rig_lost": c["rig_rx_lost"], "rig_tx_dropped": c["rig_tx_dropped"], "ctrl_tx_dropped": k["tx_dropped"]}
    print(f"\nvcan real time at {rt_meta['controller_rate_hz']:.0f} Hz: "
          f"I1 {i_rt[0]:.4f} I2 {i_rt[1]:.4f} vs lockstep (= in process) {i_ref[0]:.4f} / {i_ref[1]:.4f} "
          f"(deviation {100 * dev[0]:.2f} % / {100 * dev[1]:.2f} %); drops {drops}; "
          f"controller steps {k['steps']}, without a new sample {k['steps_missing']}, timer missed "
          f"{k['timer_missed']}, rt '{k['rt']}'; rig late syncs {c['late_syncs']:.0f} of {c['wall_syncs']:.0f}, "
          f"max lag {c['max_lag_us'] / 1e3:.1f} ms; commands late {c['commands_late']:.0f} of "
          f"{c['commands_applied']:.0f}; round trip median {c['rtt_median_us']:.0f} us "
          f"p99 {c['rtt_p99_us']:.0f} us; wall {rt_meta['wall_s']:.1f} s for {rt_meta['sim_s']:.0f} s")
    assert dev[0] < 0.05 and dev[1] < 0.05, (i_rt, i_ref)
    assert c["commands_applied"] > 0.5 * c["frames_sent"]
    # every counter is there, and on vcan nothing may be dropped or rejected
    assert all(v == 0 for v in drops.values()), drops


def test_realtime_with_the_controller_on_its_own_timer(res):
    """The fixed-rate controller (timerfd, newest sample) against the wall-clock rig: the
    sweep completes and nothing is dropped. Its indices are reported, not bounded: which
    sample a timer tick sees depends on the timer's phase against the rig's clock, i.e.
    on start-up timing, and this model's I1 moves by half between zero and one period of
    loop delay (see the README's vcan section)."""
    ref, ref_meta = load_run(res, RT_REF)
    rt, rt_meta = load_run(res, "rtfixed")
    assert rt_meta["sim_s"] == pytest.approx(ref_meta["sim_s"])
    i_ref, i_rt = indices(ref, ref_meta), indices(rt, rt_meta)
    c = rt_meta["counters"]["controller"]
    k = ctrl_report(res, "rtfixed")
    drops = {"ctrl_kernel_drops": k["rx_kernel_drops"], "ctrl_lost": k["rx_lost"],
             "ctrl_rejected": k["rx_crc"] + k["rx_repeated"] + k["rx_sequence"] + k["rx_dlc"] + k["rx_unknown_id"],
             "rig_kernel_drops": c["rig_rx_kernel_drops"], "rig_lost": c["rig_rx_lost"]}
    print(f"\nvcan real time, fixed-rate controller: I1 {i_rt[0]:.4f} I2 {i_rt[1]:.4f} vs lockstep "
          f"{i_ref[0]:.4f} / {i_ref[1]:.4f} ({100 * (i_rt[0] / i_ref[0] - 1):+.1f} % / "
          f"{100 * (i_rt[1] / i_ref[1] - 1):+.1f} %); drops {drops}; steps {k['steps']}, without a new "
          f"sample {k['steps_missing']}, samples superseded {k['samples_skipped']}, timer missed "
          f"{k['timer_missed']}; controller losses {c.get('controller_losses', 0):.0f} (held), "
          f"commands late {c['commands_late']:.0f}, instants without a new command "
          f"{c['instants_without_new_command']:.0f}; round trip median {c['rtt_median_us']:.0f} us")
    assert k["steps"] > 0.5 * rt_meta["sim_s"] * rt_meta["controller_rate_hz"]
    assert all(v == 0 for v in drops.values()), drops


def test_candump_decodes_with_cantools_into_the_logged_values(res, db):
    frames = read_candump(os.path.join(res, "lockstep.candump"))
    rows = read_csv(os.path.join(res, "lockstep.csv"))
    assert len(frames) > 4 * len(rows)
    by_id = {m.frame_id: m for m in db.messages}
    samples = {}
    part = {}
    cmds = {}
    n_checked = 0
    for _, fid, data in frames:
        m = by_id.get(fid)
        assert m is not None, f"frame {fid:03X} not in the DBC"
        assert len(data) == 8
        counter = data[1] & 0xF
        base = m.dbc.attributes["E2EDataIDBase"].value
        assert e2e.check_profile2_crc(data, (base + counter) & 0xFF), f"{m.name} {data.hex()}"
        n_checked += 1
        d = m.decode(data, decode_choices=False)
        if m.name in ("RIG_ACCEL", "RIG_LVDT", "RIG_EXC"):
            part[m.name] = (counter, d)
        elif m.name == "RIG_SYNC":
            assert all(part[n][0] == counter for n in ("RIG_ACCEL", "RIG_LVDT", "RIG_EXC"))
            assert counter == d["seq"] & 0xF
            merged = {}
            for n in ("RIG_ACCEL", "RIG_LVDT", "RIG_EXC"):
                merged.update(part[n][1])
            samples[d["seq"]] = merged
        elif m.name == "CTRL_CMD":
            cmds[d["seq"]] = d["cmd_V"]
    assert len(samples) == len(rows)
    sig = ["accel_primary_mps2", "accel_aux_mps2", "lvdt_primary_m", "lvdt_rel_m", "accel_shaker_mps2", "force_N"]
    bad = []
    for r in rows:
        s = samples[int(r["seq"])]
        for k in sig:
            if f32(s[k]) != f32(float(r[k])):
                bad.append((r["seq"], k, s[k], r[k]))
        if f32(cmds[int(r["seq"]) & 0xFFFFFF]) != f32(float(r["cmd_V"])):
            bad.append((r["seq"], "cmd_V", cmds[int(r["seq"])], r["cmd_V"]))
    assert bad == [], bad[:5]
    print(f"\nvcan candump: {n_checked} frames decoded by cantools, E2E P2 CRC checked on each; "
          f"{len(rows)} samples x 6 channels and {len(cmds)} commands equal to the emulator's log")


def test_injected_faults_are_rejected_and_counted(res, db):
    with open(os.path.join(res, "inject_expect.json")) as f:
        expect = json.load(f)
    k = ctrl_report(res, "inject")
    got = {name: k[name] for name in expect}
    assert got == expect
    # ... and in the controller's telemetry on the wire: the newest CTRL_COUNTERS of each index
    frames = read_candump(os.path.join(res, "inject.candump"))
    cnt_msg = db.get_message_by_name("CTRL_COUNTERS")
    cmd_msg = db.get_message_by_name("CTRL_CMD")
    ack_msg = db.get_message_by_name("CTRL_PARAM_ACK")
    wire, answered, acks, cmds = {}, [], [], {}
    for _, fid, data in frames:
        if fid == cnt_msg.frame_id:
            d = cnt_msg.decode(data, decode_choices=False)
            wire.update({n: v for n, v in d.items() if n not in ("CRC", "Counter", "index")})
        elif fid == cmd_msg.frame_id:
            d = cmd_msg.decode(data, decode_choices=False)
            answered.append(d["seq"])
            cmds[d["seq"]] = (d["cmd_V"], int(d["flags"]))
        elif fid == ack_msg.frame_id:
            d = ack_msg.decode(data, decode_choices=False)
            acks.append((d["param"], d["result"]))
    assert {n: wire[n] for n in expect} == expect
    # the sample with seq 2^31 was not answered; 7 and 8 after it were
    assert answered == [0, 1, 2, 3, 4, 5, 7, 8, 9, 10, 11, 12]
    assert acks == [(1, 0), (1, 2), (42, 3)]  # param 42: no online id (unknown)
    # bus-off: samples 9 and 10 answered at the fail-safe level, flagged; after the restart not
    with open(os.path.join(res, "inject_more.json")) as f:
        failsafe_V = json.load(f)["failsafe_V"]
    FAILSAFE = 0x08
    assert [s for s in (7, 8, 9, 10, 11, 12) if cmds[s][1] & FAILSAFE] == [9, 10], cmds
    assert all(f32(cmds[s][0]) == f32(failsafe_V) for s in (9, 10)), (cmds, failsafe_V)
    assert k["bus_off_steps"] == 2 and k["bus_off_now"] is False
    print(f"\nvcan injection: controller counted {got}; the same in its CTRL_COUNTERS frames; "
          f"answers to seq {answered}; parameter acks {acks}; bus-off: seq 9, 10 answered "
          f"{[cmds[s][0] for s in (9, 10)]} V (fail-safe {failsafe_V} V), then {[cmds[s][0] for s in (11, 12)]} V")


def test_live_loop_over_can_changed_over_the_bus(res, db):
    """./satmd live --can vcan0 in the guest: rig-emu in real time against satmd-ctrl over vcan0
    in the live namespace (vcan0 moved in, and back at the end), and once analyze --follow has
    printed its first span an OP_PARAM
    w = 15 sent with cansend: the controller's CTRL_STATUS says w 115 before and 15 after, the
    RMS of the primary displacement drops (as in the LCM live loop at 24 Hz), and the rig's
    LCM telemetry recorded beside it (satmd-logger) is a complete run for ./satmd analyze.
    ./satmd analyze --follow joins the live namespace beside the loop and prints the RMS per
    2 s span: the drop after the change shows there too (the rig's telemetry; the controller's
    parameters travel on CAN, so its spans carry no w)."""
    with open(os.path.join(res, "steps.txt")) as f:
        steps = dict(ln.split() for ln in f if ln.strip())
    assert [steps.get(k) for k in ("live_set", "live", "live_vcan0_back")] == ["0", "0", "0"], steps
    with open(os.path.join(res, "run.json")) as f:
        run = json.load(f)
    w0, w1 = run["live_w"]
    trace, meta = load_run(res, "live/" + meta_model(res))
    assert meta["transport"] == "can-realtime"
    assert meta["sim_s"] == pytest.approx(run["live_s"], abs=0.01)
    # when the change took effect, in rig time: the newest RIG_SYNC seq before the first
    # CTRL_STATUS with the new w
    status, sync = db.get_message_by_name("CTRL_STATUS"), db.get_message_by_name("RIG_SYNC")
    seq, t_change, ws = None, None, []
    for _, fid, data in read_candump(os.path.join(res, "live.candump")):
        if fid == sync.frame_id:
            seq = sync.decode(data)["seq"]
        elif fid == status.frame_id:
            w = status.decode(data)["w_per_s"]
            ws.append(w)
            if t_change is None and w == pytest.approx(w1) and seq is not None:
                t_change = seq / meta["controller_rate_hz"]
    assert t_change is not None, f"no CTRL_STATUS with w {w1}: {sorted(set(ws))}"
    assert ws[0] == pytest.approx(w0) and ws[-1] == pytest.approx(w1)
    t, x = trace[:, 0], trace[:, 2]

    def rms(t0, t1):
        sel = (t >= t0) & (t < t1)
        xs = x[sel] - x[sel].mean()
        return float(np.sqrt(np.mean(xs * xs))) * 1e6

    before, after = rms(max(2.0, t_change - 6.0), t_change), rms(t_change + 2.0, meta["sim_s"])
    # the rig's LCM telemetry beside the CAN loop, as satmd-logger recorded it in the guest, is a
    # complete run for ./satmd analyze (start and end run_info, every sample; its figures, not its
    # plot: --plot none spares matplotlib's import and the drawing, 1.1 of its 1.3 s of CPU)
    import subprocess
    p = subprocess.run([os.path.join(ROOT, "satmd"), "analyze", os.path.join(res, "live", meta_model(res) + ".lcm"),
                        "--json", "--plot", "none"], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    logged = json.loads(p.stdout.splitlines()[-1])
    follow = [json.loads(ln) for ln in open(os.path.join(res, "live_follow.json")) if ln.startswith("{")]
    spans = ", ".join("%.1f" % s["x_rms_um"] for s in follow)
    print(f"\nvcan live --can vcan0: w {w0:g} -> {w1:g} at rig time {t_change:.2f} s; x rms {before:.1f} um "
          f"-> {after:.1f} um; its LCM log: {logged['sim_s']:.1f} s, x rms {1e6 * logged['x_rms_m']:.1f} um; "
          f"analyze --follow in the guest printed {len(follow)} spans ({spans} um)")
    assert after < 0.9 * before, (before, after)
    assert logged["sim_s"] == pytest.approx(run["live_s"], abs=0.01)
    # analyze --follow beside the loop: spans printed, the last after the change below them
    with open(os.path.join(res, "live_follow.err")) as f:
        ferr = f.read().strip()[-300:]
    assert len(follow) >= 3, f"analyze --follow exit {steps.get('live_follow')}: {ferr}"
    # the change is sent once the first span is out: that span ran w0, the last runs w1
    assert follow[-1]["x_rms_um"] < 0.9 * follow[0]["x_rms_um"], spans
    with open(os.path.join(res, "live_vcan0_after.txt")) as f:
        assert "vcan0" in f.read()  # back in the initial namespace


def meta_model(res):
    with open(os.path.join(res, "run.json")) as f:
        return json.load(f)["model"]


def test_configuration_over_vcan(res):
    """The configuration over CAN against the real kernel (tests/can/vcan_config.py in the guest,
    its assertions in vcan_config.check): every entry of the table written and read back over
    vcan0, out-of-range and unknown ones refused with the reason, save -> satmd-ctrl restart ->
    the same configuration, a corrupted block -> the defaults with store_boot 5 and one
    fallback, writes off / from another sender refused, the right sender answered with its
    token, and the real ./satmd config --can / ./satmd set --can command lines."""
    path = os.path.join(res, "config.json")
    if not os.path.exists(os.path.join(HERE, "vcan_config.py")):
        pytest.skip("no configuration over CAN on this branch")
    with open(os.path.join(res, "steps.txt")) as f:
        steps = dict(ln.split() for ln in f if ln.strip())
    assert steps.get("config") == "0", open(os.path.join(res, "config.out")).read()[-3000:]
    import vcan_config
    with open(path) as f:
        got = json.load(f)
    vcan_config.check(got)
    print(f"\nvcan configuration: {len(got['set_all'])} entries set and read back over vcan0; refusals "
          f"{[d['result'] for d in got['bad']]}; restart store_boot {got['report2']['store_boot']}, corrupt "
          f"store_boot {got['report3']['store_boot']}; CLI exits {[c['rc'] for c in got['cli']]}; "
          f"save with its fsync {got.get('slow_fsync_us', 0) / 1e3:.0f} ms late: answered in "
          f"{got.get('save_s', float('nan')):.2f} s, {got['report1'].get('timer_missed')} ticks missed")


def test_dashboard_over_can_in_a_browser_on_the_host(res):
    """The dashboard over CAN, split as for a loop on a bench PC: in the guest `./satmd live
    --can vcan0` and `./satmd dashboard --serve-bridge` (the bridge in the live namespace on
    vcan0, nothing else: on the guest's one emulated CPU the real-time loop leaves no room for
    the web server too); on this machine `./satmd dashboard --remote` to it through qemu's
    forwarded loopback port (restrict=on: the guest reaches nothing else) and headless
    chromium on its page (tests/can/vcan_dashboard.py): the plots update, w_per_s set from
    the page goes over CAN (OP_CONFIG) and its acknowledgement is shown, the RMS per span
    drops after it (spans tagged with the w of CTRL_STATUS), the change log names 115 -> 15,
    and the screenshot is kept (out/test-artifacts/dashboard-can.png)."""
    path = os.path.join(res, "dashboard.json")
    if not os.path.exists(path):
        pytest.skip("no dashboard step in this VM run: SATMD_VCAN_DASH=1 make test-vcan runs it "
                    "(opt-in: on a loaded host the guest's real-time loop runs far behind the wall "
                    "clock), with chromium, chromium-driver and selenium")
    with open(path) as f:
        got = json.load(f)
    with open(os.path.join(res, "steps.txt")) as f:
        steps = dict(ln.split() for ln in f if ln.strip())
    err = open(os.path.join(res, "dash_live.err")).read()[-1500:] if os.path.exists(
        os.path.join(res, "dash_live.err")) else ""
    assert got["ok"], f"{got.get('error')}\n{got.get('traceback', '')}\nguest live stderr: {err}"
    assert [steps.get(k) for k in ("dash_stop", "dash_live", "dash_vcan0_back")] == ["0", "0", "0"], steps
    r = got["rates"]
    guest_s = ""
    if os.path.exists(os.path.join(res, "dash_ended")):
        with open(os.path.join(res, "dash_started")) as f0, open(os.path.join(res, "dash_ended")) as f1:
            guest_s = f"; the step's loop ran {float(f1.read()) - float(f0.read()):.0f} s in the guest"
    print(f"\nvcan dashboard over CAN (loop and bridge in the guest, page server and chromium on the "
          f"host): load to first plot update {got['load_s']:.2f} s (the page requested "
          f"{got['page_after_s']:.1f} s after the guest started the loop){guest_s}; "
          f"plot updates {r['updates_per_s']:.1f}/s, server frames {r['frames_per_s']:.1f}/s, "
          f"rig {r['rig_s_per_s']:.2f} s/s (host load {r['load']:.1f}); set w_per_s=15 -> "
          f"'{got['ack']['text']}' shown after {got['ack']['ms']:.0f} ms (page's clock); x rms "
          f"{got['x_rms_before_um']:.1f} -> {got['x_rms_after_um']:.1f} um; screenshot {got['screenshot']}")
    b = got.get("bridge") or {}
    print(f"vcan dashboard: the guest's bridge {b.get('flushes_per_s')} batches/s, {b.get('flush_ms')} ms "
          f"per batch (max {b.get('flush_ms_max')}), CPU {b.get('cpu_pct')} %, rig_truth "
          f"{b.get('truth_per_s')}/s; {got.get('config_note')}")
    # the bridge's heartbeat came, and nothing on its path failed
    assert b.get("flushes_per_s", 0) > 0 and b.get("errors") == 0, b
    # the plots move on. Not the >= 10 updates/s of tests/lcm/test_dashboard.py: here the
    # page shows what the guest's bridge sends, and on a loaded host the one emulated CPU
    # runs the real-time rig behind the wall clock (measured at host load 11.5: rig 0.14 s
    # per s, the bridge's batches 1.6/s, plot updates 0.65/s, everything else passing)
    assert r["rig_s_per_s"] > 0.05 and r["updates_per_s"] > 0.3, r
    assert got["ack"]["text"].startswith("accepted") and "15" in got["ack"]["text"], got["ack"]
    assert got["ack"]["ms"] < 5000.0, got["ack"]
    assert got["change_marked"] and "w_per_s 115 → 15" in got["log"], got["log"]
    assert got["x_rms_after_um"] < 0.9 * got["x_rms_before_um"], got["spans"]
    assert os.path.getsize(got["screenshot"]) > 10000
