"""Cortex-M4F target: golden vectors bit-identical on host and under QEMU, the
boards' resource budgets, and hardware in the loop over CAN: the port's
receive path under QEMU answers recorded rig frames exactly like satmd-ctrl.

Builds what it needs through `make firmware-arm golden-host` (fast when up to
date), runs the host program and the mps2-an386 image under qemu-system-arm
with semihosting, and compares the outputs byte for byte.
"""
import json
import os
import pathlib
import re
import struct
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("SATMD_BUILD", "build"))
if not BUILD.is_absolute():
    BUILD = ROOT / BUILD
ARM = BUILD / "arm"
QEMU = ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
        "-serial", "none", "-semihosting-config", "enable=on,target=native",
        "-icount", "shift=7", "-kernel"]


_built = []  # make's output, once per session: test_target_store.py imports this fixture


@pytest.fixture(scope="module")
def built():
    if not _built:  # (its re-run costs a QEMU run of the golden image and a budget per board)
        r = subprocess.run(["make", "-s", "firmware-arm", "golden-host", f"BUILD={BUILD}"],
                           cwd=ROOT, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, "make firmware-arm golden-host failed:\n" + r.stdout + r.stderr
        _built.append(r.stdout)
    return _built[0]


@pytest.fixture(scope="module")
def outputs(built):
    host = subprocess.run([str(BUILD / "bin" / "satmd-golden-host")], capture_output=True,
                          text=True, timeout=60)
    target = subprocess.run(QEMU + [str(ARM / "satmd-golden-mps2.elf")],
                            stdin=subprocess.DEVNULL, capture_output=True, text=True,
                            timeout=60)
    return host, target


def _first_difference(a, b):
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return f"line {i + 1}:\n  host:   {x}\n  target: {y}"
    return f"lengths differ: host {len(a)} lines, target {len(b)} lines"


def test_golden_vectors_bit_identical(outputs):
    host, target = outputs
    assert host.returncode == 0, "host vectors failed their own checks:\n" + host.stdout[-2000:]
    assert target.returncode == 0, (
        f"target image exit status {target.returncode}\n{target.stderr[-2000:]}")
    host_lines = host.stdout.splitlines()
    target_lines = [ln for ln in target.stdout.splitlines() if not ln.startswith("#")]
    assert len(host_lines) > 100
    assert host_lines == target_lines, _first_difference(host_lines, target_lines)
    assert host_lines[-1] == "end failures=0"


def _vec(lines, name):
    for ln in lines:
        if ln.startswith(f"vec {name} "):
            return dict(kv.split("=", 1) for kv in ln.split()[2:] if "=" in kv)
    raise AssertionError(f"vector {name} missing")


def test_golden_vectors_cover_laws_and_faults(outputs):
    lines = outputs[0].stdout.splitlines()
    # every law switches on the ideal and on the acceleration-integration chain
    for name in ("ideal_dbg", "ideal_vbg", "ideal_davbg", "accel_davbg_lvdt",
                 "accel_dbg_relacc_hp4", "accel_vbg_2khz_hp2",
                 # the emulated rig's recorded motion, 16-bit ADC counts
                 "recorded_rig_davbg", "recorded_rig_vbg", "recorded_rig_dbg_relacc"):
        v = _vec(lines, name)
        assert int(v["switches"]) > 10, (name, v)
    for name in ("ideal_passive", "accel_passive"):
        assert int(_vec(lines, name)["switches"]) == 0
    w = _vec(lines, "online_w_5000_to_115")
    assert (int(w["p_ok"]), int(w["p_rej"])) == (3, 0)
    p = _vec(lines, "param_rejection")
    assert (int(p["p_ok"]), int(p["p_rej"])) == (2, 6)
    s = _vec(lines, "stale_failsafe")
    assert int(s["failsafe"]) > 0 and int(s["missing"]) >= 20
    assert int(s["nan"]) == 4 and int(s["range"]) == 10 and int(s["period"]) >= 1
    rejects = [ln for ln in lines if ln.startswith("config_reject")]
    assert len(rejects) == 5 and all(ln.endswith(" ok") for ln in rejects)
    for ln in rejects:
        m = re.search(r"expect=(\S+) .* field=(\S+)", ln)
        assert m.group(1) == m.group(2), ln
    # the CAN codec's float scaling/rounding and CRC run on both sides too
    can = [ln for ln in lines if ln.startswith("can ")]
    assert len(can) == 1 and can[0].endswith(" ok") and "samples=1000" in can[0]
    # the loop body over the port contract: overrun withholds the watchdog,
    # parameter flood bounded per tick, missing samples reach the fail-safe
    app = [ln for ln in lines if ln.startswith("app ")]
    assert len(app) == 1 and app[0].endswith(" ok"), app
    a = dict(kv.split("=", 1) for kv in app[0].split()[1:-1])
    assert (a["ticks"], a["kicks"], a["overruns"]) == ("1500", "1499", "1")
    assert (a["applied"], a["refused"]) == ("12", "2") and int(a["failsafe"]) > 0
    # filter design from corner frequencies is part of the comparison
    n_vec = sum(1 for ln in lines if ln.startswith("vec "))
    assert n_vec == 21
    # stuck accelerometer channels (rail, zero, a constant; 300 steps each, stuck_limit
    # 100, stale_limit 5): each refused from its 100th repeat, at the fail-safe level from
    # the 104th, and the loop back on the law at the end
    st = _vec(lines, "stuck_failsafe")
    assert (int(st["stuck"]), int(st["failsafe"])) == (3 * 200, 3 * 196), st
    assert (int(st["nan"]), int(st["range"]), int(st["missing"])) == (0, 0, 0), st
    assert int(st["flags_last"]) & 0x08 == 0 and int(st["switches"]) > 10, st
    # the automatic law: estimate valid at the end, fallback and identification exercised
    auto = {ln.split()[1]: dict(kv.split("=", 1) for kv in ln.split()[2:] if "=" in kv)
            for ln in lines if ln.startswith("auto ")}
    assert sorted(auto) == ["accel_auto_fixed_ramp", "accel_auto_offset", "accel_auto_stop",
                            "accel_auto_sweep", "recorded_rig_auto", "recorded_rig_auto_growing"]
    assert all(ln.endswith(" ok") for ln in lines if ln.startswith("auto "))
    assert int(auto["accel_auto_stop"]["inv"]) > 300  # 600 steps without vibration
    assert int(auto["recorded_rig_auto"]["a_upd"]) > 0
    # the identification's checks and the estimator's recovery are in the compared path
    assert int(auto["recorded_rig_auto_growing"]["a_nonstat"]) > 0
    assert int(auto["recorded_rig_auto_growing"]["a_slewed"]) > 0
    assert int(auto["recorded_rig_auto_growing"]["a_off_band"]) > 0
    assert int(auto["accel_auto_offset"]["upd_last_q"]) > 50
    for name in auto:
        assert int(_vec(lines, name)["switches"]) > 10, name
    assert sum(1 for ln in lines if ln.startswith("coef ")) == 3 * n_vec
    assert any(ln.startswith("design hp_integrator") for ln in lines)


BOARDS = ("stm32f407", "s32k144")  # mk/arm.mk, the board list


@pytest.mark.parametrize("board", BOARDS)
def test_budgets_within_limits(built, board):
    fig = json.loads((ARM / f"budget-{board}.json").read_text())
    lim = fig["limits"]
    assert fig["board"] == board
    assert fig["stack_problems"] == []
    for key in ("flash_bytes", "ram_static_bytes", "ram_bytes", "stack_bytes",
                "insn_per_step_davbg", "insn_worst_step"):
        assert fig[key] is not None, key
        assert fig[key] <= lim[key], f"{key} = {fig[key]} over its limit {lim[key]}"
    # the design target (under 400 instructions per DaVBG step), independent of the limits file
    assert fig["insn_per_step_davbg"] < 400
    assert fig["insn_per_step"]["davbg_accel_lvdt"]["steps"] >= 1000
    assert len(fig["insn_per_vector"]) == 21  # every golden vector was metered
    # the automatic law (estimator + schedule + identification): <= 600 instructions per
    # step on average over every vector that runs it
    auto = {k: v for k, v in fig["insn_per_vector"].items() if "auto" in k}
    assert len(auto) == 6
    assert all(v["mean"] <= 600 for v in auto.values()), auto
    # sanity of the figures themselves: a linked image with the core in it
    assert fig["flash_bytes"] > 4000 and fig["stack_bytes"] > 200
    # the CAN node's share of a hardware-in-the-loop step was metered, and the whole
    # step (4 frames in, ctl_step, CTRL_CMD out) stays under 5 % of the 500 Hz period
    can = fig["insn_can"]
    step = can["rx_sample_max"] + can["tx_cmd_max"] + fig["insn_per_step_davbg"]
    assert 0 < can["tx_cmd_max"] < can["rx_sample_max"]
    assert step / (fig["core_mhz"] * 1e6) < 0.05 * 2e-3


def _words(elf, start, n):
    r = subprocess.run(["arm-none-eabi-objdump", "-s", "--start-address",
                        hex(start), "--stop-address", hex(start + 4 * n), str(elf)],
                       capture_output=True, text=True, check=True)
    hexwords = []
    for line in r.stdout.splitlines():
        m = re.match(r"^ ([0-9a-f]{4,8}) ((?:[0-9a-f]{8} ?){1,4})", line)
        if m:
            hexwords += m.group(2).split()
    return [int.from_bytes(bytes.fromhex(w), "little") for w in hexwords[:n]]


@pytest.mark.parametrize("board,flash,sp", [("stm32f407", 0x08000000, 0x20020000),
                                             ("s32k144", 0x00000000, 0x20007000)])
def test_product_image_outputs(built, board, flash, sp):
    for suffix in (".elf", ".map", ".hex", ".bin"):
        assert (ARM / f"satmd-{board}{suffix}").stat().st_size > 0
    assert f"satmd-{board}.elf" in (ARM / "size.txt").read_text()
    # the vector table sits at the start of flash: initial SP at the top of RAM, reset in flash
    w_sp, reset = _words(ARM / f"satmd-{board}.elf", flash, 2)
    assert w_sp == sp
    assert flash < reset < flash + 0x100000 and reset & 1 == 1  # Thumb


def test_s32k144_flash_configuration_field(built):
    """0x400..0x40F: backdoor key and protection all ones, FSEC = 0xFE (unsecured),
    FOPT = 0x7F; anything else can lock the part on the first flash."""
    words = _words(ARM / "satmd-s32k144.elf", 0x400, 4)
    assert words == [0xFFFFFFFF, 0xFFFFFFFF, 0xFFFFFFFF, 0xFFFF7FFE]
    lo, hi = _symbol_range(ARM / "satmd-s32k144.elf", "s32k_vectors")
    assert (lo, hi) == (0, 0x410)
    # reset goes through the board's own code (watchdog off, ECC RAM cleared) first
    reset = _words(ARM / "satmd-s32k144.elf", 4, 1)[0]
    assert reset & ~1 == _symbol_range(ARM / "satmd-s32k144.elf", "s32k_reset")[0]


def _symbol_range(elf, name):
    out = subprocess.run(["arm-none-eabi-nm", "-S", "--defined-only", str(elf)],
                         capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[3] == name:
            start = int(parts[0], 16)
            return start, start + int(parts[1], 16)
    raise AssertionError(f"{name} not in {elf}")


def test_product_image_boots_to_loop_on_stm32f4_model(built, tmp_path):
    """The STM32F407 image on QEMU's STM32F405 machine (netduinoplus2): reset,
    .data/.bss, FPU on, clock set-up (RCC is not modelled: the bounded waits
    give up and fall back), controller init with its filter design in float,
    CAN init giving up without a bus, watchdog and timers, then the loop
    asleep in port_wait_tick. No fault handler on the way. (QEMU models no
    injected ADC conversions, so no tick arrives: the loop itself is covered
    by the golden vectors.)"""
    import socket
    import time
    elf = ARM / "satmd-stm32f407.elf"
    lo, hi = _symbol_range(elf, "port_wait_tick")
    flo, fhi = _symbol_range(elf, "cm4_default_handler")
    sock_path = tmp_path / "mon.sock"
    qemu = subprocess.Popen(
        ["qemu-system-arm", "-M", "netduinoplus2", "-nographic", "-serial", "none",
         "-monitor", f"unix:{sock_path},server=on,wait=off", "-kernel", str(elf)],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    pcs = []
    try:
        deadline = time.monotonic() + 20.0  # generous: the boot takes well under 1 s
        while not sock_path.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        mon = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        mon.connect(str(sock_path))
        mon.settimeout(5.0)
        while time.monotonic() < deadline:
            mon.sendall(b"info registers\n")
            buf = b""
            while b"XPSR" not in buf:
                buf += mon.recv(4096)
            pc = int(re.findall(rb"R15=([0-9a-f]{8})", buf)[-1], 16)
            pcs.append(pc)
            assert not flo <= pc < fhi, "image ended in the fault handler"
            if lo <= pc < hi:
                break
            time.sleep(0.2)
        mon.close()
    finally:
        qemu.kill()
        qemu.wait()
    assert pcs and lo <= pcs[-1] < hi, f"PC never reached port_wait_tick: {[hex(p) for p in pcs]}"


def _cmd_fields(line):
    """CTRL_CMD "080#..." -> (cmd_V, seq, flags) (msgs/satmd.dbc)"""
    d = bytes.fromhex(line.split("#", 1)[1])
    return (int.from_bytes(d[2:4], "little") * 1e-3, int.from_bytes(d[4:7], "little"), d[7])


ANSWERS = ("080#", "301#", "311#", "312#")  # CTRL_CMD, CTRL_PARAM_ACK, CTRL_CONFIG_ACK, CHANGE


def _hil_both(tmp_path, image, ctrl_args):
    """The HIL frames through satmd-ctrl (ctrl_args) and through the image under qemu:
    (host answer lines, board answer lines, satmd-ctrl's report)."""
    frames = subprocess.run([str(BUILD / "bin" / "satmd-hil-frames")], capture_output=True,
                            text=True, check=True, timeout=60).stdout
    (tmp_path / "hil_frames.log").write_text(frames)
    ctrl = subprocess.run(
        [str(BUILD / "bin" / "satmd-ctrl"), "--can",
         f"replay:{tmp_path / 'hil_frames.log'},{tmp_path / 'ctrl.out'}", "--product",
         "--mode", "lockstep", *ctrl_args,
         "--exit-on-last", "--status-hz", "0", "--quiet", "--duration", "60"],
        capture_output=True, text=True, timeout=90)
    assert ctrl.returncode == 0, ctrl.stderr
    report = json.loads(ctrl.stdout.strip().splitlines()[-1])["can"]
    target = subprocess.run(QEMU[:-3] + ["-kernel", str(ARM / image)],
                            cwd=tmp_path, stdin=subprocess.DEVNULL, capture_output=True,
                            text=True, timeout=120)
    assert target.returncode == 0, target.stdout[-2000:] + target.stderr[-2000:]

    def answers(text):
        return [ln for ln in text.splitlines() if ln.startswith(ANSWERS)]
    return answers((tmp_path / "ctrl.out").read_text()), answers(target.stdout), report


def _operator(lines):
    """(frame id, result/part, param/index, sender, token, value) of the operator answers."""
    out = []
    for ln in lines:
        if ln.startswith("080#"):
            continue
        d = bytes.fromhex(ln.split("#", 1)[1])
        out.append((ln[:3], d[1] >> 4, d[2], d[3] & 15, d[3] >> 4,
                    struct.unpack("<f", d[4:8])[0]))
    return out


def test_hil_over_can_replay_matches_satmd_ctrl(built, tmp_path):
    """The emulator's recorded rig motion as CAN frames (tests/target/hil_frames.c:
    parameter and configuration requests, a lost frame, a corrupted one, samples without
    data), once through satmd-ctrl --mode lockstep --allow-writes 1 (its SocketCAN path
    reading the log through cansock's replay) and once through the Cortex-M port's
    hardware-in-the-loop path under qemu mps2-an386 built with SATMD_WRITER_ID=1 (the
    frames read by semihosting): the CTRL_CMD, CTRL_PARAM_ACK, CTRL_CONFIG_ACK and
    CTRL_PARAM_CHANGE frames are the same bytes."""
    host, board, report = _hil_both(tmp_path, "satmd-mps2hil.elf", ["--allow-writes", "1"])
    cmds = [_cmd_fields(ln) for ln in host if ln.startswith("080#")]
    print(f"\nHIL replay: {len(host)} answer frames from satmd-ctrl, {len(board)} from the "
          f"Cortex-M image; {len(set(c[0] for c in cmds))} distinct command levels")
    assert len(host) == len(board) and host == board, _first_difference(host, board)
    # what the comparison covered: every sample answered, in order; parameters
    # acknowledged (3 applied, 2 refused by range / id, 1 from another sender); the
    # configuration requests answered with their requester; the law switching; fail-safe
    assert report["ticks"] == 1500 and len(cmds) == 1500
    assert [c[1] for c in cmds] == list(range(1500))
    assert (report["params_accepted"], report["params_rejected"]) == (3, 3)
    ops = _operator(host)
    acks = [o for o in ops if o[0] == "301"]
    assert [(a[1], a[3]) for a in acks] == [(0, 1), (2, 1), (3, 1), (0, 1), (0, 1), (9, 2)]
    cfg = [o for o in ops if o[0] == "311"]
    assert [c[1] for c in cfg] == [0, 1, 9, 3, 4, 0, 0]   # ok, staged, sender, unknown, range, ok, reinit ok
    assert [c[3] for c in cfg] == [3, 1, 2, 1, 1, 1, 1]   # the requester echoed
    assert len({c[4] for c in cfg}) == len(cfg)           # each with its own token
    assert cfg[0][5] == 60.0 and cfg[5][5] == 90.0        # GET w after w=60; the online SET
    changes = [o for o in ops if o[0] == "312"]
    assert len(changes) % 2 == 0 and len(changes) >= 2 * 5  # 3 params, w=90, hp_corner on reinit
    assert report["writes_wrong_sender"] == 2 and report["config_refused"] == 3
    assert report["rx_crc"] == 1 and report["samples_incomplete"] >= 9
    assert len(set(c[0] for c in cmds)) >= 3
    assert sum(1 for c in cmds if c[2] & 0x01) > 100        # ON steps
    assert any(c[2] & 0x08 for c in cmds)                   # fail-safe


def test_hil_writes_refused_without_a_writer(built, tmp_path):
    """The same frames to an image built without SATMD_WRITER_ID and to satmd-ctrl without
    --allow-writes: every write refused as disabled (OP_PARAM and every OP_CONFIG but the
    GET), nothing changed, the GET answered; both sides byte-identical."""
    host, board, report = _hil_both(tmp_path, "satmd-mps2hilro.elf", [])
    assert len(host) == len(board) and host == board, _first_difference(host, board)
    ops = _operator(host)
    assert not [o for o in ops if o[0] == "312"]            # no change in force
    assert [a[1] for a in ops if a[0] == "301"] == [8] * 6  # DENIED
    assert [c[1] for c in ops if c[0] == "311"] == [0, 8, 8, 8, 8, 8, 8]
    assert report["params_accepted"] == 0 and report["writes_disabled"] == 6 + 6


def test_hil_board_steps_on_its_own_ticks_when_the_rig_is_silent(built, tmp_path):
    """The board's own rule (satmd-ctrl waits for ever): 80 timer ticks without a
    frame after sample 600. The first 49 only feed the watchdog; from the 50th
    (100 ms) on, each tick is a step without a sample: held, then the fail-safe
    level 5 ticks later, latched (the product's failsafe_rearm is manual): the
    samples that follow are answered, at the fail-safe level with the latched
    flag, until an operator re-arms (its time stamp jumps back: the period
    flag)."""
    frames = subprocess.run([str(BUILD / "bin" / "satmd-hil-frames"), "--silence"],
                            capture_output=True, text=True, check=True, timeout=60).stdout
    (tmp_path / "hil_frames.log").write_text(frames)
    target = subprocess.run(QEMU[:-3] + ["-kernel", str(ARM / "satmd-mps2hil.elf")],
                            cwd=tmp_path, stdin=subprocess.DEVNULL, capture_output=True,
                            text=True, timeout=120)
    assert target.returncode == 0, target.stdout[-2000:] + target.stderr[-2000:]
    cmds = [_cmd_fields(ln) for ln in target.stdout.splitlines() if ln.startswith("080#")]
    assert len(cmds) == 1500 + 31
    quiet = cmds[601:632]
    assert all(seq == 600 and flags & 0x04 for _, seq, flags in quiet)   # missing
    assert [bool(flags & 0x08) for _, _, flags in quiet] == [False] * 4 + [True] * 27
    assert all(abs(v - 5.0) < 1e-9 for v, _, flags in quiet if flags & 0x08)
    assert all(flags & 0x40 for _, _, flags in quiet[4:])                # latched
    seq, flags = cmds[632][1], cmds[632][2]
    assert seq == 601 and flags & 0x20 and flags & 0x48 == 0x48
    assert [c[1] for c in cmds[632:]] == list(range(601, 1500))
    assert all(c[2] & 0x48 == 0x48 and abs(c[0] - 5.0) < 1e-9 for c in cmds[632:])


# ---- no circular calls between files ----------------------------------------------------------

def _call_cycles():
    """tests/target/call_cycles.py: the one reader of gcc's -fcallgraph-info dumps (and of
    the contracts an upper layer implements for a lower one to call: satmd/port.h, the CAN
    node's canode_port_send / canode_port_config, the board's port_cm_* upcalls; calls to
    them are the designed way up)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("call_cycles", ROOT / "tests" / "target" / "call_cycles.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _file_calls(dirs):
    """file -> files it calls, from gcc's -fcallgraph-info of the image's objects."""
    return _call_cycles().file_calls([ci for d in dirs for ci in pathlib.Path(d).rglob("*.ci")])


@pytest.mark.parametrize("board", ["s32k144", "stm32f407", "mps2hil"])
def test_no_circular_calls_between_files(built, board):
    """Every image's files call each other as a tree of layers, apart from the declared
    upcalls (call_cycles.contract_names): port_cortexm.c and port_cortexm_hil.c, board_mps2_hil.c and
    board_mps2_store.c called each other before."""
    calls = _file_calls([ARM / board / "obj", ARM / "obj" / "firmware"])
    port = "firmware/port/cortexm/port_cortexm.c"
    assert "firmware/port/cortexm/port_cortexm_hil.c" in calls[port]  # the graph is read
    circles = sorted((a, b) for a in calls for b in calls[a] if a < b and a in calls.get(b, ()))
    assert circles == []
    # and no longer circle either: walk down from every file
    for start in calls:
        seen, todo = set(), list(calls[start])
        while todo:
            f = todo.pop()
            assert f != start, f"{start} reaches itself through {sorted(seen)}"
            if f not in seen:
                seen.add(f)
                todo += calls.get(f, ())
