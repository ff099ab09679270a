"""Who may change a running satmd-ctrl, and whether `./satmd set` knows its own answer.

Run inside a private network namespace:
    python auth_probe.py SCENARIO SATMD_CTRL SATMD
Prints one JSON object with what the bus and the tools showed. Scenarios:

  anonymous   satmd-ctrl in lockstep (writes off, then --allow-writes 1), 10 frames in:
              an anonymous ctrl_params sets law = passive and every voltage 0; then
              `./satmd set w=30` as sender 1 and as sender 3, `./satmd config set` / `get`
  idle        --allow-writes 1, lockstep with no frame coming: `./satmd set w=30`
  forged      no controller; a forger answers every ctrl_params with a ctrl_status that
              echoes its request id and counts it accepted, and with a ctrl_config_ack of
              another request id: `./satmd set w=30`
  flood       --allow-writes 1, lockstep: 100 ctrl_params for w_per_s (1 .. 100, one
              request id each) between two frames
  reinit      --allow-writes 1: `./satmd config set` of two staged entries, `reinit`, then
              `defaults` + `reinit`

Works with message types that have no sender_id (an older build): the field is then
not set, so that the same scenarios can be run against it.
"""

import json
import os
import subprocess
import sys
import threading
import time

import lcm

from satmd_tools import binaries
from satmd_tools.analysis import lcmlog

lcmlog.load_types()
from satmd.ctrl_config_ack import ctrl_config_ack  # noqa: E402
from satmd.ctrl_params import ctrl_params  # noqa: E402
from satmd.ctrl_status import ctrl_status  # noqa: E402
from satmd.damper_cmd import damper_cmd  # noqa: E402
from satmd.sensor_frame import sensor_frame  # noqa: E402

try:
    from satmd.ctrl_param_change import ctrl_param_change  # noqa: E402
except ImportError:  # an older build
    ctrl_param_change = None

SCENARIO, CTRL, SATMD = sys.argv[1], sys.argv[2], sys.argv[3]
# an older satmd-ctrl has no --allow-writes (it takes every write): AUTH_PROBE_OLD=1
WRITER = [] if os.environ.get("AUTH_PROBE_OLD") else ["--allow-writes", "1"]
TABLE = json.loads(subprocess.run([CTRL, "--print-config", "--json"], capture_output=True,
                                  text=True, check=True).stdout)["params"]
BIT = {p["key"]: 1 << p["online_id"] for p in TABLE if p["online"]}
lc = lcm.LCM(os.environ["LCM_DEFAULT_URL"])
bus = {"status": [], "cmd": [], "ack": [], "change": []}
lc.subscribe("SATMD_STATUS", lambda c, d: bus["status"].append(ctrl_status.decode(d)))
lc.subscribe("SATMD_CMD", lambda c, d: bus["cmd"].append(damper_cmd.decode(d)))
# liblcm keeps 30 messages per subscription by default: the flood answers 100 at once
lc.subscribe("SATMD_CONFIG_ACK",
             lambda c, d: bus["ack"].append(ctrl_config_ack.decode(d))).set_queue_capacity(1000)
if ctrl_param_change is not None:
    lc.subscribe("SATMD_PARAM_CHANGE",
                 lambda c, d: bus["change"].append(ctrl_param_change.decode(d)))
seq = [0]


def pump(s):
    end = time.monotonic() + s
    while time.monotonic() < end:
        lc.handle_timeout(10)


def start(*args):
    for v in bus.values():
        v.clear()
    err = binaries.spool()  # a file: a pipe read only at the end can fill and block it
    p = subprocess.Popen([CTRL, "--mode", "lockstep", "--status-hz", "500", *args], stderr=err)
    p.stderr_file = err
    t0 = time.monotonic()
    n = len(bus["status"])
    while len(bus["status"]) == n and time.monotonic() - t0 < 5:
        lc.handle_timeout(50)
    return p


def stop(p):
    p.terminate()
    p.wait(timeout=10)
    return binaries.spooled(p.stderr_file)


def frames(n):
    for _ in range(n):
        f = sensor_frame()
        f.utime, f.seq, f.t_s = int(time.time() * 1e6), seq[0], seq[0] / 500.0
        f.accel_primary_mps2, f.lvdt_rel_m = 0.2, 1e-4
        lc.publish("SATMD_SENSOR", f.encode())
        seq[0] += 1
        pump(0.01)


def params(rid, sender=None, **kw):
    p = ctrl_params()
    p.utime, p.request_id, p.mask = int(time.time() * 1e6), rid, 0
    if sender is not None and hasattr(p, "sender_id"):
        p.sender_id = sender
    for key, v in kw.items():
        p.mask |= BIT[key]
        setattr(p, key, v)
    return p.encode()


def satmd(*args):
    p = subprocess.run([SATMD, *args], capture_output=True, text=True, timeout=30)
    return {"rc": p.returncode, "out": p.stdout.strip(), "err": p.stderr.strip()}


def satmd_bg(*args):
    """Run ./satmd in a thread while this process keeps pumping the bus."""
    res = {}
    t = threading.Thread(target=lambda: res.update(satmd(*args)))
    t.start()
    return t, res


def status():
    s = bus["status"][-1]
    return {k: getattr(s, k) for k in ("law", "w_per_s", "cmd_on_V", "cmd_off_V",
                                       "cmd_passive_V", "cmd_failsafe_V", "params_accepted",
                                       "params_rejected", "step") +
            tuple(k for k in ("params_superseded", "writes_denied", "writer_id", "param_changes")
                  if hasattr(s, k))}


def acks(rid):
    return [{"key": a.key, "result": a.result, "reason": a.reason, "value": a.value,
             "sender": getattr(a, "sender_id", None), "op": a.op}
            for a in bus["ack"] if a.request_id == rid]


def changes():
    return [{"key": c.key, "old": c.old_value, "new": c.new_value, "rid": c.request_id,
             "sender": c.sender_id, "source": c.source, "step": c.step, "n": c.changes}
            for c in bus["change"]]


PASSIVE_ALL_ZERO = dict(law=0, cmd_on_V=0.0, cmd_off_V=0.0, cmd_passive_V=0.0,
                        cmd_failsafe_V=0.0)


def run_anonymous():
    out = {}
    for name, args in (("off", []), ("writer1", WRITER)):
        c = start(*args)
        frames(10)
        before = status()
        lc.publish("SATMD_PARAMS", params(4242, sender=0, **PASSIVE_ALL_ZERO))
        pump(0.05)
        frames(10)
        pump(0.1)
        r = {"before": before, "after": status(), "acks": acks(4242),
             "cmd_after": [m.cmd_V for m in bus["cmd"][-5:]]}
        for who, extra in (("set1", []), ("set3", ["--sender", "3"])):
            t, res = satmd_bg("set", "w=30", *extra)
            while t.is_alive():
                frames(1)
            r[who] = res
        t, res = satmd_bg("config", "set", "cmd_on_V=9", "--json")
        while t.is_alive():
            frames(1)
        r["config_set"] = res
        r["config_get"] = satmd("config", "get", "w_per_s", "--json")
        frames(3)
        pump(0.1)
        r["final"] = status()
        r["changes"] = changes()
        r["stderr"] = stop(c)[-2000:]
        out[name] = r
    return out


def run_idle():
    c = start(*WRITER)
    frames(5)
    pump(0.3)
    res = satmd("set", "w=30")  # no frame while it waits
    pump(0.2)
    frames(2)
    pump(0.1)
    out = {"set": res, "final": status(), "changes": changes()}
    stop(c)
    return out


def run_forged():
    rogue = lcm.LCM(os.environ["LCM_DEFAULT_URL"])
    st = {"step": 0, "accepted": 0}

    def on_params(_ch, data):
        m = ctrl_params.decode(data)
        for _ in range(3):
            s = ctrl_status()
            st["step"] += 1
            st["accepted"] += 1
            s.step, s.last_request_id = st["step"], m.request_id
            s.params_accepted, s.w_per_s = st["accepted"], m.w_per_s
            s.rt_note = s.last_reject = ""
            rogue.publish("SATMD_STATUS", s.encode())
            a = ctrl_config_ack()
            a.request_id, a.result, a.key = m.request_id + 1, 0, "w_per_s"
            if hasattr(a, "op"):
                a.op = getattr(ctrl_config_ack, "OP_PARAMS", 7)
            a.unit = a.reason = ""
            rogue.publish("SATMD_CONFIG_ACK", a.encode())

    rogue.subscribe("SATMD_PARAMS", on_params)
    stop_flag = []

    def serve():
        while not stop_flag:
            rogue.handle_timeout(20)
            s = ctrl_status()
            st["step"] += 1
            s.step, s.rt_note, s.last_reject = st["step"], "", ""
            rogue.publish("SATMD_STATUS", s.encode())

    t = threading.Thread(target=serve)
    t.start()
    res = satmd("set", "w=30", "--timeout", "1")
    stop_flag.append(1)
    t.join()
    return {"set": res}


def run_flood():
    c = start(*WRITER)
    frames(5)
    pump(0.3)
    n0 = len(bus["change"])
    first = 10_000
    for i in range(100):
        lc.publish("SATMD_PARAMS", params(first + i, sender=1, w_per_s=float(i + 1)))
    frames(1)
    pump(0.3)
    frames(1)
    pump(0.2)
    answers = [a for a in bus["ack"] if first <= a.request_id < first + 100]
    out = {"final": status(), "answered": len({a.request_id for a in answers}),
           "answers": len(answers),
           "results": sorted({int(a.result) for a in answers}),
           "ok": [(a.request_id, a.value) for a in answers if a.result == 0],
           "superseded": sum(a.result == 10 for a in answers),
           "changes": changes()[n0:], "stderr": stop(c)[-600:]}
    return out


def run_reinit():
    c = start(*WRITER)
    frames(3)
    out = {}
    for name, args in (("stage", ("set", "hp_corner_hz=2.5", "stale_limit=7")),
                       ("reinit", ("reinit",)), ("defaults", ("defaults",)),
                       ("reinit2", ("reinit",))):
        t, res = satmd_bg("config", *args, "--json")
        while t.is_alive():
            pump(0.02)
        pump(0.1)
        out[name] = {"rc": res["rc"], "answers": [json.loads(ln) for ln in res["out"].splitlines()
                                                  if ln.strip()],
                     "changes": changes()}
    stop(c)
    return out


print(json.dumps({"anonymous": run_anonymous, "reinit": run_reinit, "idle": run_idle, "forged": run_forged,
                  "flood": run_flood}[SCENARIO]()))
