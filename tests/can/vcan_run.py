#!/usr/bin/env python3
"""Run the SocketCAN tests' VM once and leave its results in a directory.

    vcan_run.py [--build build] [--out build/vcan] [--duration 15] [--pair-duration 8] [--rt-rate 250]

Host side of `make test-vcan`: writes the guest's inputs (controller keys from
`rig-emu ctl-config`, fault frames made with cantools from msgs/satmd.dbc),
builds the initramfs with our two binaries, python3 with the venv's packages
that the CLI and cantools import, tools/ and ./satmd (vm_python; scripts/vm/vm.sh
image: cached, rebuilt when an input changes), boots it (scripts/vm/vm.sh run) and returns
the guest script's exit status. tests/can/test_vcan.py reads the results.

Why shorter sweeps than the 200 s reference: under TCG the whole guest runs
~10-30x slower than this machine. A lockstep round trip costs ~1-2 ms there, so a
200 s sweep at 500 Hz (100 000 samples) would take minutes; the real-time run
takes its sweep length in wall time by definition, and each lockstep or real-time run
costs the guest's emulated CPU about 1 s per second of sweep.
The real-time runs use a 15 s sweep (--duration: 11 -> 35 Hz, 1.6 Hz/s), held to 5 % of
the in-process run of the same configuration: the in-process fw-davbg indices of the 15 s
sweep are those of the 30 s one within 0.5 % (I1 4.2752 / I2 2.5702 against 4.2757 /
2.5615), where 12 s is 3.4 % off and 10 s 74 % (I1 4.4211, 7.4313: too few Welch segments),
so the bound keeps its meaning. That in-process run stands for the lockstep run over vcan0
of that configuration because the lockstep pairs show that lockstep over vcan0 *is* the
in-process run, bit for bit (every command, every trace column, I1 and I2): that equality
is per sample and holds on any sweep, so the pairs run the same 11 -> 35 Hz sweep in 8 s
(--pair-duration: 4000 samples, ~330 OFF->ON switches of the damper each; the
15 s sweep took the guest ~25 s of qemu's CPU for both pairs, the 8 s one about half).
The real-time runs use the product's
500 Hz loop; --rt-rate 250 (its reference the in-process run at that rate) is the fallback
measured to keep up when the host's two cores are shared with other work.
"""

import argparse
import json
import os
import shlex
import shutil
import subprocess
import sys
import threading
import time

import vm_python

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HERE = os.path.dirname(os.path.abspath(__file__))
DBC = os.path.join(ROOT, "msgs", "satmd.dbc")
VM = os.path.join(ROOT, "scripts", "vm", "vm.sh")
GUEST = os.path.join(ROOT, "tests", "can", "vcan_guest.sh")
MODEL = "fw-davbg"
# the product model: also run in lockstep over vcan0 against its in-process reference
PRODUCT = "fw-auto"


def inject_lines(db):
    """cansend lines of the fault-injection step and what the controller must count."""
    from cantools.autosar import end_to_end as e2e

    def frame(name, counter, strict=True, **sig):
        m = db.get_message_by_name(name)
        vals = {s.name: 0 for s in m.signals if s.multiplexer_ids is None}
        if "sender" in vals:  # the requester byte: sender WRITER, token 0
            vals["sender"] = WRITER
        vals.update(sig, CRC=0, Counter=counter)
        base = m.dbc.attributes["E2EDataIDBase"].value
        data = e2e.apply_profile2_crc(m.encode(vals, strict=strict), (base + counter) & 0xFF)
        return m.frame_id, bytes(data)

    def send(fid, data):
        return f"cansend vcan0 {fid:03X}#{data.hex().upper()}"

    def sample(seq, counter=None, **over):
        c = (seq if counter is None else counter) & 15
        acc = dict(accel_primary_mps2=0.01 * (seq % 1000), accel_aux_mps2=-0.02 * (seq % 1000))
        acc.update({k: v for k, v in over.items() if k in acc})
        return [send(*frame("RIG_ACCEL", c, **acc)),
                send(*frame("RIG_LVDT", c, lvdt_primary_m=1e-5 * (seq % 1000), lvdt_rel_m=-2e-5 * (seq % 1000))),
                send(*frame("RIG_EXC", c, accel_shaker_mps2=1.0, force_N=2.943)),
                send(*frame("RIG_SYNC", c, seq=seq, sync_flags=1))]

    lines = ["# valid samples 0, 1, 2"]
    for k in range(3):
        lines += sample(k)
    fid, sync2 = frame("RIG_SYNC", 2, seq=2, sync_flags=1)
    lines += ["# stale counter: RIG_SYNC of sample 2 once more (valid CRC, counter 2 again)", send(fid, sync2)]
    fid, sync3 = frame("RIG_SYNC", 3, seq=3, sync_flags=1)
    bad = bytes([sync3[0] ^ 0x5A]) + sync3[1:]
    lines += ["# corrupted CRC: RIG_SYNC of sample 3 with byte 0 flipped", send(fid, bad)]
    fid, acc3 = frame("RIG_ACCEL", 3, accel_primary_mps2=0.03, accel_aux_mps2=-0.06)
    lines += ["# short frame: RIG_ACCEL with DLC 4", send(fid, acc3[:4])]
    lines += ["# unknown identifier inside the rig block", "cansend vcan0 1AB#0011223344556677"]
    lines += ["# valid sample 3"] + sample(3)
    lines += ["# parameters: w = 5000 (accepted at the next step; a second request for w before it",
              "# would supersede it), w = -5 (out of range), param 42 (unknown: the online ids are 0 .. 10)",
              send(*frame("OP_PARAM", 0, param=1, value=5000.0))]
    lines += ["# sample 4 with the primary accelerometer INVALID (NaN for the core)"]
    lines += sample(4, accel_primary_mps2="INVALID")
    lines += [send(*frame("OP_PARAM", 1, param=1, value=-5.0)),
              send(*frame("OP_PARAM", 2, strict=False, param=42, value=1.0))]  # outside the DBC range
    lines += ["# valid sample 5, then one whose RIG_SYNC says seq 2^31 (CRC and alive counter 6 valid):",
              "# ignored by the sequence window; the real samples 7 and 8 still drive the loop"]
    lines += sample(5) + sample(2 ** 31, counter=6) + sample(7) + sample(8)
    lines += ["# error frames from a raw socket (cansend, CAN_ERR_FLAG): a controller problem (class 0x04),",
              "# then bus-off (0x40): samples 9, 10 answered at the fail-safe level; restarted (0x100): 11, 12 normal",
              errframe(0x04), errframe(0x40)] + sample(9) + sample(10) + [errframe(0x100)] + sample(11) + sample(12)
    expect = {"steps": 12, "rx_crc": 1, "rx_repeated": 1, "rx_dlc": 1, "rx_unknown_id": 1,
              "rx_invalid": 1, "core_rejected": 1, "params_accepted": 1, "params_rejected": 2,
              "rx_ok": 13 * 4 + 3, "rx_sequence": 0, "samples_incomplete": 0, "rx_lost": 0,
              "seq_jumps_refused": 1, "seq_out_of_order": 0, "seq_resyncs": 0, "seq_restarts": 0,
              "rx_error_frames": 3, "bus_off": 1}
    return lines, expect


def errframe(classes):
    """cansend line of one error frame of the classes given (linux/can/error.h): an 8-digit
    identifier with CAN_ERR_FLAG (0x20000000) set is sent as an error frame, not an extended one
    (can-utils' parse_canframe), DLC 8, zero data; a raw socket's frame, without the python
    start per frame (2-4 s of the guest's emulated CPU) of the sender it replaces"""
    return f"cansend vcan0 {0x20000000 | classes:08X}#{'00' * 8}"


# the sender id of every parameter write in the VM (satmd-ctrl --allow-writes WRITER)
WRITER = 1

# ./satmd live --can vcan0 step: w before, and the w sent half-way (OP_PARAM over vcan0)
LIVE_W = (115.0, 15.0)


def live_set_frame(db, w):
    """cansend argument of an OP_PARAM w_per_s = w (E2E counter 0: a fresh controller takes any)."""
    from cantools.autosar import end_to_end as e2e
    m = db.get_message_by_name("OP_PARAM")
    vals = {s.name: 0 for s in m.signals if s.multiplexer_ids is None}
    if "sender" in vals:
        vals["sender"] = WRITER
    vals.update(CRC=0, Counter=0, param=1, value=w)
    base = m.dbc.attributes["E2EDataIDBase"].value
    data = e2e.apply_profile2_crc(m.encode(vals), base & 0xFF)
    return f"{m.frame_id:03X}#{bytes(data).hex().upper()}"


def allow_writes(ctrl):
    """satmd-ctrl's option that lets WRITER's parameter writes in (writes are off by default)."""
    h = subprocess.run([ctrl, "--help"], capture_output=True, text=True)
    return ["--allow-writes", str(WRITER)] if "--allow-writes" in h.stdout + h.stderr else []


def ctl_sets(emu, emu_sets, model=MODEL):
    out = subprocess.run([emu, "ctl-config", "--model", model, *emu_sets], check=True,
                         capture_output=True, text=True).stdout
    sets = []
    for ln in out.splitlines():
        ln = ln.strip()
        if ln and not ln.startswith("#"):
            sets += ["--set", ln]
    return sets


# the dashboard step: its loop's longest run, and what it adds to the VM's hard limit (it
# ends as soon as the browser has seen what it needs: ~60-90 s on a quiet machine, 100-150 s
# in the guest where other loads on this host slowed its rig to 0.2-0.5 s per s)
DASH_S = 240
DASH_BUDGET_S = 240
# its loop at 250 Hz (the real-time fallback rate, --rt-rate): what this step checks is the
# page over CAN, and half the frames leave the guest's one emulated CPU room for the bridge
# (at 500 Hz on a host at load 9-10 the rig lost the controller at rig time 13 s, running at
# 0.12 s per s); the 500 Hz loop's timing is steps 3 and 5's
DASH_SETS = ["--set", "controller.rate_hz=250"]


def _descendants(pid):
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            with open(f"/proc/{p}/task/{p}/children") as f:
                kids = [int(x) for x in f.read().split()]
        except OSError:
            kids = []
        out += kids
        todo += kids
    return out


def _cpu_s(pid):
    """user + system CPU of one process [s] (None once it is gone)"""
    try:
        with open(f"/proc/{pid}/stat") as f:
            st = f.read().rsplit(")", 1)[1].split()
        return (int(st[11]) + int(st[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def profile(vm, log_path, out_path, t0, stop):
    """While the VM runs: each guest step's end (its line in the console) with this machine's
    wall clock and qemu's CPU (user + system) at that moment, into out_path as lines
    "<wall_s> <qemu_cpu_s> <what>": where the VM's time and CPU go, step by step."""
    qemu, cpu, pos, rows = None, 0.0, 0, []
    while True:
        if qemu is None:
            qemu = next((p for p in _descendants(vm.pid) if _comm(p).startswith("qemu-system")), None)
        c = _cpu_s(qemu) if qemu else None
        cpu = c if c is not None else cpu
        try:
            with open(log_path, "rb") as f:
                f.seek(pos)
                chunk = f.read()
        except OSError:
            chunk = b""
        done = chunk.rfind(b"\n") + 1
        pos += done
        for ln in chunk[:done].decode("utf-8", "replace").splitlines():
            if "vcan_guest: " in ln or "init: kernel" in ln:
                what = ln.split("vcan_guest: ", 1)[1].split(" (")[0] if "vcan_guest: " in ln else "boot"
                rows.append(f"{time.monotonic() - t0:.1f} {cpu:.1f} {what}")
        if stop.is_set():
            rows.append(f"{time.monotonic() - t0:.1f} {cpu:.1f} qemu ended")
            break
        time.sleep(0.25)
    with open(out_path, "w") as f:
        f.write("\n".join(rows) + "\n")


def _comm(pid):
    try:
        with open(f"/proc/{pid}/comm") as f:
            return f.read().strip()
    except OSError:
        return ""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.environ.get("SATMD_BUILD", os.path.join(ROOT, "build")))
    ap.add_argument("--out", default=None, help="results directory (default BUILD/vcan)")
    ap.add_argument("--duration", type=float, default=15.0,
                    help="sweep length of the real-time runs and their in-process reference [s]")
    ap.add_argument("--pair-duration", type=float, default=8.0,
                    help="sweep length of the lockstep pairs (in process, then lockstep over vcan0) [s]")
    ap.add_argument("--rt-rate", type=float, default=500.0,
                    help="controller rate of the real-time runs (and of their in-process reference) [Hz]")
    ap.add_argument("--status-hz", type=float, default=5.0, help="controller telemetry rate in the VM [Hz]")
    ap.add_argument("--rt-align-us", type=float, default=300.0,
                    help="fixed-rate real-time run: controller ticks this long after the samples [us]")
    ap.add_argument("--rt-sync-us", type=float, default=1000.0,
                    help="real time: rig meets the wall clock every this much rig time [us]")
    ap.add_argument("--timeout", type=float, default=float(os.environ.get("SATMD_VCAN_TIMEOUT") or 420.0),
                    help=f"hard limit for the VM [s] (plus {DASH_BUDGET_S} with the dashboard step; default "
                         f"$SATMD_VCAN_TIMEOUT or 420: on a host shared with other loads every guest step "
                         f"takes 2-3x its idle time)")
    ap.add_argument("--dash-s", type=int, default=None,
                    help="dashboard step (live --can vcan0 and its bridge in the guest, ./satmd dashboard --remote "
                         "and the browser on this machine): longest loop [s]; it ends when the browser is done; "
                         f"0 skips it (default: {DASH_S} with SATMD_VCAN_DASH=1, else skipped)")
    # 16 s, not the 20 (30, 40) of before: the follower's five spans covered rig time 2.9-13.0 s and
    # the change landed at 5.85 s, the same in rig time on an idle host (40 s run) and at load
    # 11-13 (30 s run; on the guest's one CPU the follower's start at nice -10 sets the pace, not
    # the host's load); with its cheaper start (renice, compiled bytecode) 1.3-11.6 s and the
    # change at ~4-4.4 s (1.54-11.64 s, change at 4.35 s at host load 8); the RMS after it
    # settles within one 2 s span (40.3-40.6, 30.7-33.5, 22.9-23.0, 22.9, 22.9 um); 16 s leaves
    # 3-4.5 s after the follower's last span (3 s after the slowest start on record) and 10-12 s
    # of steady state after the change for the test's RMS (its window starts 2 s after it). The
    # loop is the step's cost: 1.3-2.5 s of qemu's CPU per rig second
    ap.add_argument("--live-s", type=float, default=16.0,
                    help="./satmd live --can vcan0 step: run length [s] (w changed once analyze --follow has printed its first span)")
    a = ap.parse_args(argv)
    import cantools

    build = os.path.abspath(a.build)
    out = os.path.abspath(a.out or os.path.join(build, "vcan"))
    ctrl = os.path.join(build, "bin", "satmd-ctrl")
    emu = os.path.join(build, "bin", "rig-emu")
    for b in (ctrl, emu):
        if not os.access(b, os.X_OK):
            print(f"vcan_run: error: {b} not built (make build)", file=sys.stderr)
            return 2
    if os.path.isdir(out):
        shutil.rmtree(out)
    os.makedirs(out)

    emu_sets = ["--set", f"excitation.duration_s={a.duration:g}"]
    pair_sets = ["--set", f"excitation.duration_s={a.pair_duration:g}"]
    rt_sets = [] if a.rt_rate == 500.0 else ["--set", f"controller.rate_hz={a.rt_rate:g}"]
    status = ["--status-hz", f"{a.status_hz:g}"]
    db = cantools.database.load_file(DBC)
    lines, expect = inject_lines(db)
    ctrl_sets = ctl_sets(emu, pair_sets)
    writes = allow_writes(ctrl)
    failsafe = [x.split("=", 1)[1] for x in ctrl_sets if x.startswith("cmd_failsafe_V=")]
    expect_more = {"failsafe_V": float(failsafe[0]) if failsafe else None}
    with open(os.path.join(out, "inject.sh"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(out, "inject_expect.json"), "w") as f:
        json.dump(expect, f)
    with open(os.path.join(out, "inject_more.json"), "w") as f:
        json.dump(expect_more, f)
    env = {"CTRL": ctrl, "EMU": emu, "MODEL": MODEL, "ROOT": ROOT, "DBC": DBC,
           "EMU_SETS": " ".join(shlex.quote(x) for x in emu_sets),
           "PAIR_SETS": " ".join(shlex.quote(x) for x in pair_sets),
           "CTRL_SETS": " ".join(shlex.quote(x) for x in ctrl_sets + status + writes),
           "RT_SETS": " ".join(shlex.quote(x) for x in rt_sets),
           "CTRL_SETS_RT": " ".join(shlex.quote(x) for x in ctl_sets(emu, emu_sets + rt_sets) + status),
           "PRODUCT": PRODUCT,
           "CTRL_SETS_PRODUCT": " ".join(shlex.quote(x) for x in ctl_sets(emu, pair_sets, PRODUCT) + status),
           "RT_SYNC_US": f"{a.rt_sync_us:g}", "RT_ALIGN_US": f"{a.rt_align_us:g}",
           "LIVE_S": f"{a.live_s:g}", "LIVE_W0": f"{LIVE_W[0]:g}",
           "LIVE_SET_FRAME": live_set_frame(db, LIVE_W[1])}
    # the dashboard step: the loop's bridge served on the guest's eth0 port DASH_PORT, which
    # qemu forwards from this machine's 127.0.0.1:host_port; the page's server and the browser
    # here (vcan_dashboard). Opt-in (SATMD_VCAN_DASH=1 or --dash-s N) and only with chromium:
    # on this shared host at load 6-10 (other engineers' loops, qemu at nice 10) the guest's
    # rig ran at 0.12-0.21 s per s with the guest's CPU saturated by rig, controller and
    # logger, and the browser saw too few spans in 60-75 s (the bridge and page alive, no
    # error); at load 1 it passed (rig 1.1 s per s)
    import vcan_dashboard
    from satmd_tools.live import dash_probe
    dash_s = a.dash_s if a.dash_s is not None else (DASH_S if os.environ.get("SATMD_VCAN_DASH") == "1" else 0)
    dash = dash_s > 0 and dash_probe.available() is None
    host_port = vcan_dashboard._free_port() if dash else None
    if dash:
        a.timeout += DASH_BUDGET_S
        env.update(DASH_PORT="8023", DASH_S=str(dash_s), DASH_SETS=" ".join(shlex.quote(x) for x in DASH_SETS))
    # the configuration step's slow store (tests/lcm/slow_fsync.py), built here: the guest
    # has no compiler; it reads the shim from the shared directory
    sys.path.insert(0, os.path.join(ROOT, "tests", "lcm"))
    import slow_fsync
    slow_fsync.build(out)
    env["SLOW_FSYNC"] = "/share/slow_fsync.so"
    with open(os.path.join(out, "env.sh"), "w") as f:
        for k, v in env.items():
            f.write(f"{k}={shlex.quote(v)}\n")
    with open(os.path.join(out, "run.json"), "w") as f:
        json.dump({"duration_s": a.duration, "pair_duration_s": a.pair_duration, "model": MODEL,
                   "product": PRODUCT, "rt_sync_us": a.rt_sync_us, "rt_rate_hz": a.rt_rate,
                   "rt_align_us": a.rt_align_us, "status_hz": a.status_hz,
                   "emu_sets": emu_sets, "pair_sets": pair_sets,
                   "rt_sets": rt_sets, "live_s": a.live_s, "live_w": LIVE_W}, f)
    shutil.copy(GUEST, os.path.join(out, "vcan_guest.sh"))

    t0 = time.monotonic()
    # one cached image per build directory (the binaries sit at their absolute paths in it)
    image = os.path.join(ROOT, ".cache", "vm", f"initramfs-{os.path.basename(build)}.cpio")
    os.makedirs(os.path.dirname(image), exist_ok=True)
    for old in (image + ".gz", image + ".gz.stamp"):  # the gzip -1 image of before (vm.sh image)
        if os.path.exists(old):
            os.unlink(old)
    modules = vm_python.GUEST_MODULES + (vm_python.DASH_MODULES if dash else [])
    py, trees, _ = vm_python.guest_trees(ROOT, modules, build=build)
    img_args = ["--python", py] + [x for t in trees for x in ("--tree", t)]
    logger = os.path.join(build, "bin", "satmd-logger")  # ./satmd live's recorder
    extra = [logger] if os.access(logger, os.X_OK) else []
    img = subprocess.run([VM, "image", "-o", image, *img_args, ctrl, emu, *extra], capture_output=True, text=True)
    if img.returncode != 0:
        print(img.stderr, file=sys.stderr)
        return img.returncode
    t_img = time.monotonic() - t0
    fwd = ["--hostfwd", f"{host_port}:{env['DASH_PORT']}"] if dash else []
    with open(os.path.join(out, "vm.log"), "w") as log:
        vm = subprocess.Popen([VM, "run", "--image", image, "--smp", "1", "--share", out, "--timeout",
                               f"{a.timeout:g}", *fwd, os.path.join(out, "vcan_guest.sh")],
                              stdout=log, stderr=subprocess.STDOUT)
        stop = threading.Event()
        prof = threading.Thread(target=profile, args=(vm, os.path.join(out, "vm.log"),
                                                      os.path.join(out, "vm_profile.txt"), t0, stop), daemon=True)
        prof.start()
        if dash:  # the page's server and the browser on this machine, while the guest runs its steps
            vcan_dashboard.drive(host_port, out, os.path.join(ROOT, "out", "test-artifacts", "dashboard-can.png"),
                                 reach_s=a.timeout, vm_alive=lambda: vm.poll() is None)
        rc = vm.wait()
        stop.set()
        prof.join(timeout=5)
    wall = time.monotonic() - t0
    size = os.path.getsize(image)
    with open(os.path.join(out, "timing.json"), "w") as f:
        json.dump({"image_s": t_img, "total_s": wall, "vm_rc": rc, "image_bytes": size}, f)
    print(f"vcan_run: VM finished with status {rc} after {wall:.0f} s (image {size / 1e6:.1f} MB, "
          f"{t_img:.1f} s); results in {out}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
