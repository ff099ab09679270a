"""Operator requests that must never stall satmd-ctrl (issue 17, rows 1, 4, 5, 9).

Run inside a private network namespace:
    python request_probe.py SCENARIO SATMD_CTRL WORKDIR
Prints one JSON object. Scenarios (satmd-ctrl in lockstep, frames sent by this probe):

  pipe    satmd-ctrl's stderr is a pipe nobody reads (as lcm_run gave it): 3000 refused
          configuration writes and 300 reads, then 30 frames; with --quiet and without
  fifo    --config-file a FIFO: start-up with --duration 2; then a controller started
          without the file, the FIFO made at its path, an anonymous LOAD, the writer's
          LOAD; frames between
  order   --allow-writes 1: ctrl_params w=200, then a configuration SET w=900, both
          before the next frame
  minor   a SET of w = 1e-50 over LCM; an anonymous SET of sender -1; SAVE, the magic's
          first byte flipped, LOAD, and a start from that file

With REQ_PROBE_OLD=1 (the previous build: SATMD_LCMTYPES_PY pointing at its types) the
status fields this fix added read as absent.
"""

import json
import os
import signal
import subprocess
import sys
import time

import lcm

from satmd_tools import binaries
from satmd_tools.analysis import lcmlog

lcmlog.load_types()
from satmd.ctrl_config_ack import ctrl_config_ack  # noqa: E402
from satmd.ctrl_config_req import ctrl_config_req  # noqa: E402
from satmd.ctrl_param_change import ctrl_param_change  # noqa: E402
from satmd.ctrl_params import ctrl_params  # noqa: E402
from satmd.ctrl_status import ctrl_status  # noqa: E402
from satmd.damper_cmd import damper_cmd  # noqa: E402
from satmd.sensor_frame import sensor_frame  # noqa: E402

SCENARIO, CTRL, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
OPS = {"get": 0, "set": 1, "save": 2, "load": 3}
lc = lcm.LCM(os.environ["LCM_DEFAULT_URL"])
bus = {"status": [], "cmd": [], "ack": [], "change": []}
lc.subscribe("SATMD_STATUS", lambda c, d: bus["status"].append(ctrl_status.decode(d)))
lc.subscribe("SATMD_CMD", lambda c, d: bus["cmd"].append(damper_cmd.decode(d)))
lc.subscribe("SATMD_CONFIG_ACK",
             lambda c, d: bus["ack"].append(ctrl_config_ack.decode(d))).set_queue_capacity(10000)
lc.subscribe("SATMD_PARAM_CHANGE", lambda c, d: bus["change"].append(ctrl_param_change.decode(d)))
seq = [0]
rid = [1000]


def pump(s):
    end = time.monotonic() + s
    while time.monotonic() < end:
        lc.handle_timeout(5)


def start(*args, stderr=None):
    for v in bus.values():
        v.clear()
    seq[0] = 0
    err = stderr if stderr is not None else binaries.spool()
    p = subprocess.Popen([CTRL, "--mode", "lockstep", "--status-hz", "500", *args], stderr=err)
    p.err = err
    pump(0.1)  # the previous controller's last status is not this one's hello
    for v in bus.values():
        v.clear()
    t0 = time.monotonic()
    while not bus["status"] and time.monotonic() - t0 < 5:
        lc.handle_timeout(50)
    return p


def stop(p, timeout=5):
    p.send_signal(signal.SIGTERM)
    try:
        p.wait(timeout=timeout)
        rc = p.returncode
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
        rc = "hung"
    err = binaries.spooled(p.err) if hasattr(p.err, "seek") else ""
    return rc, err


def frames(n, gap=0.004):
    """n frames, one at a time; how many were answered (a damper_cmd with their seq)."""
    first = seq[0]
    for _ in range(n):
        f = sensor_frame()
        f.utime, f.seq, f.t_s = int(time.time() * 1e6), seq[0], seq[0] / 500.0
        f.accel_primary_mps2, f.lvdt_rel_m = 0.2, 1e-4
        lc.publish("SATMD_SENSOR", f.encode())
        seq[0] += 1
        pump(gap)
    pump(0.2)
    return len({c.seq for c in bus["cmd"] if first <= c.seq < seq[0]})


def config(op, key="", value=0.0, sender=1):
    q = ctrl_config_req()
    rid[0] += 1
    q.utime, q.request_id, q.sender_id, q.op, q.key, q.value = (
        int(time.time() * 1e6), rid[0], sender, OPS[op], key, float(value))
    lc.publish("SATMD_CONFIG", q.encode())
    return rid[0]


def params(sender=1, **kw):
    p = ctrl_params()
    rid[0] += 1
    p.utime, p.request_id, p.sender_id, p.mask = int(time.time() * 1e6), rid[0], sender, 0
    bit = {"w_per_s": 2}
    for k, v in kw.items():
        p.mask |= bit[k]
        setattr(p, k, v)
    lc.publish("SATMD_PARAMS", p.encode())
    return rid[0]


def answer(r, wait=1.0):
    end = time.monotonic() + wait
    while time.monotonic() < end:
        for a in bus["ack"]:
            if a.request_id == r:
                return {"result": int(a.result), "reason": a.reason, "value": a.value,
                        "store_last": int(a.store_last), "store_boot": int(a.store_boot)}
        lc.handle_timeout(10)
    return None


def counters():
    s = bus["status"][-1]
    return {k: getattr(s, k, None) for k in (
        "step", "w_per_s", "requests_deferred", "requests_dropped", "requests_limited",
        "log_dropped", "writes_denied", "param_changes")}


def run_pipe():
    out = {}
    for name, extra in (("quiet", ["--quiet"]), ("loud", [])):
        # stderr: a pipe this probe never reads (the 64 KiB fill after ~500 lines)
        c = start("--allow-writes", "1", *extra, stderr=subprocess.PIPE)
        before = frames(5)
        sent = 0
        t0 = time.monotonic()
        for i in range(30):  # 3000 refused writes and 300 reads in ~0.3 s
            for _ in range(100):
                config("set", "w_per_s", 1.0 + i, sender=0)
            for _ in range(10):
                config("get", "w_per_s", sender=0)
            sent += 110
            pump(0.01)
        flood_s = time.monotonic() - t0
        pump(0.5)
        answered_frames = frames(30)
        cnt = counters()
        acks = len({a.request_id for a in bus["ack"]})
        rc, _ = stop(c)
        c.stderr.close()
        out[name] = {"frames_before": before, "frames_after": answered_frames, "sent": sent,
                     "answered": acks, "flood_s": flood_s, "counters": cnt, "exit": rc}
    return out


def run_fifo():
    out = {}
    fifo = os.path.join(WORK, "cfg.fifo")
    os.mkfifo(fifo)
    t0 = time.monotonic()
    p = subprocess.Popen([CTRL, "--mode", "fixed", "--rt", "off", "--config-file", fifo,
                          "--duration", "2"], stderr=subprocess.PIPE,
                         text=True)
    try:
        _, err = p.communicate(timeout=6)
        rc = p.returncode
    except subprocess.TimeoutExpired:
        p.kill()
        _, err = p.communicate()
        rc = "hung"
    out["startup"] = {"rc": rc, "s": time.monotonic() - t0, "err": err.strip()[-400:]}
    os.unlink(fifo)
    path = os.path.join(WORK, "late.blk")
    c = start("--allow-writes", "1", "--config-file", path)
    out["frames_before"] = frames(5)
    os.mkfifo(path)
    t1 = time.monotonic()
    out["anonymous_load"] = answer(config("load", sender=0))
    out["anonymous_load_s"] = time.monotonic() - t1
    out["frames_after_anonymous"] = frames(10)
    out["writer_load"] = answer(config("load", sender=1))
    out["frames_after_writer"] = frames(10)
    # an old build blocked in open(): a writer on the FIFO lets it go, so that it can stop
    try:
        fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)
    except OSError:
        pass
    rc, err = stop(c)
    out["exit"], out["stderr"] = rc, err[-600:]
    return out


def run_order():
    c = start("--allow-writes", "1")
    frames(5)
    r1 = params(sender=1, w_per_s=200.0)
    r2 = config("set", "w_per_s", 900.0, sender=1)
    pump(0.05)
    frames(3)
    out = {"params": answer(r1), "set": answer(r2), "final": counters(),
           "changes": [(c.old_value, c.new_value, c.request_id) for c in bus["change"]],
           "ids": [r1, r2]}
    stop(c)
    return out


def run_minor():
    out = {}
    path = os.path.join(WORK, "minor.blk")
    c = start("--allow-writes", "1", "--config-file", path)
    frames(3)
    out["tiny"] = answer(config("set", "w_per_s", 1e-50, sender=1))
    out["tiny_negative"] = answer(config("set", "w_per_s", -1e-45, sender=1))
    out["minus_one"] = answer(config("set", "w_per_s", 30.0, sender=-1))
    out["save"] = answer(config("save", sender=1))
    with open(path, "r+b") as f:
        b = f.read(1)
        f.seek(0)
        f.write(bytes([b[0] ^ 0x01]))
    out["load"] = answer(config("load", sender=1))
    out["final"] = counters()
    stop(c)
    c = start("--config-file", path)
    out["boot_rc"], err = stop(c)
    out["boot_line"] = [ln for ln in err.splitlines() if path in ln][-1:] or [err[-300:]]
    return out


print(json.dumps({"pipe": run_pipe, "fifo": run_fifo, "order": run_order,
                  "minor": run_minor}[SCENARIO]()))
