"""Guest side of the configuration over vcan0 (run inside the VM by tests/can/vcan_guest.sh;
asserted by tests/can/test_vcan.py): satmd-ctrl --can vcan0 with a --config-file, driven by
the real tool's code (satmd_tools.live.can_config, one python process: each ./satmd start costs
seconds under TCG) plus a few real `./satmd config --can` / `./satmd set --can` command lines.

    python3 tests/can/vcan_config.py --ctrl build/bin/satmd-ctrl --satmd ./satmd --dir /share/cfg --out /share/config.json

Steps, each recorded in the JSON (answers as the tool's --json dicts):
  set_all / get_all   every entry of the table written (a valid other value) and read back
  bad                 cmd_on_V=12, hp_order=2.5 (range), gain=3 (unknown key), 200=1 (no entry)
  reinit, save        the staged entries applied, the running configuration stored; with
                      --slow-fsync SO (the VM) this controller's fsync is 300 ms late
                      (tests/lcm/slow_fsync.py): the SAVE is answered once written, and the
                      fixed-rate loop must keep its ticks meanwhile (the write runs on the
                      store's writer thread: ctrl_can.c)
  wrong_sender        --sender 2 writes w: refused; right_sender: --sender 1 writes w, its token
  restart             a new satmd-ctrl on the same file: get_all again, its store_boot
  corrupt             one byte of the file flipped: get w (the default), load (store: crc), store_boot
  disabled            a satmd-ctrl without --allow-writes: set refused, get answered
  cli                 `./satmd config --can vcan0 get w --json`, `./satmd set --can vcan0 w=40 --json`
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, os.path.join(ROOT, "tests", "lcm"))

from satmd_tools.live import can_config  # noqa: E402
from satmd_tools.bus import can_wire  # noqa: E402

IFACE = "vcan0"
OPEN = []  # the clients' buses (closed before a controller stops)
INTEGER = ("hp_order", "stale_limit", "auto_adapt")  # the table's u8 / u32 entries


def other_value(e, d):
    """A valid value of entry e (DBC) other than d, the value in force."""
    if e.values:
        return float((int(d) + 1) % len(e.values))
    lo_t, _, hi_t = e.range.partition(" .. ")
    lo = float(lo_t.lstrip("> ")) if lo_t else None
    hi = float(hi_t) if hi_t and "rate_hz" not in hi_t else None
    if e.key in INTEGER:
        return d + 1 if hi is None or d + 1 <= hi else d - 1
    for v in (d * 1.1 if d else 0.5, d * 0.9, d + 0.25, d + 0.01, d + 1e-3,
              (0.5 * (lo + hi)) if lo is not None and hi is not None else d + 1):
        if v == d or (lo is not None and (v <= lo if lo_t.startswith(">") else v < lo)):
            continue
        if hi is not None and v > hi:
            continue
        if "rate_hz" in hi_t and v >= float(hi_t.split()[1]) * 500.0:
            continue
        return v
    return d


class Ctrl:
    """satmd-ctrl on vcan0 (fixed rate), or on the host over named pipes: IFACE
    pipe:IN,OUT = satmd-ctrl --can replay:IN,OUT (lockstep, served as requests come), the
    pipes held open here between the tool's runs."""

    def __init__(self, exe, block, writer, env=None):
        pipe = IFACE.startswith("pipe:")
        if pipe:
            self.inp, _, self.out = IFACE[5:].partition(",")
            for f in (self.inp, self.out):
                if os.path.exists(f):
                    os.unlink(f)
                os.mkfifo(f)
        can = f"replay:{self.inp},{self.out}" if pipe else IFACE
        args = [exe, "--can", can, "--mode", "lockstep" if pipe else "fixed",
                "--config-file", block, "--duration", "120"]
        if writer:
            args += ["--allow-writes", str(writer)]
        self.p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                  env=env)
        self.hold = (os.open(self.inp, os.O_WRONLY), os.open(self.out, os.O_RDONLY)) if pipe else ()

    def stop(self):
        for cl in OPEN:  # a pipe's reader ends (EOF) only when every writer is gone
            cl.bus.close()
        OPEN.clear()
        if self.hold:
            os.close(self.hold[0])  # IN: EOF; OUT stays open for the last frames
        self.p.send_signal(signal.SIGTERM)
        out, err = self.p.communicate(timeout=30)
        if self.hold:
            os.close(self.hold[1])
        lines = [ln for ln in out.splitlines() if ln.startswith("{")]
        return (json.loads(lines[-1])["can"] if lines else {}), err[-4000:]


def client(db, sender, timeout=3.0):
    ids = [db.ids[n] for n in ("CTRL_CONFIG_ACK", "CTRL_PARAM_ACK", "CTRL_PARAM_CHANGE")]
    cl = can_config.Client(can_config.open_bus(IFACE, ids), db, sender, timeout,
                           can_config.Counters(can_config.state_path(IFACE, sender)))
    OPEN.append(cl)
    return cl


def ask(db, cl, op, items=()):
    out = []
    for op_, index, key, value in can_config.config_requests(db, op, list(items)):
        got = cl.ask("OP_CONFIG", can_config.OPS.index(op_), index, value)
        d = can_config.answer_dict(db, cl.sender, op_, index, key, value, got)
        d["line"] = can_config.line(d) if d["answered"] else ""
        out.append(d)
    cl.counters.save()
    return out


def reopen(db, cl):
    """A new client of cl's sender (the pipes are new with each controller)."""
    if cl in OPEN:
        cl.bus.close()
        OPEN.remove(cl)
    return client(db, cl.sender)


def wait_up(db, cl, tries=40):
    for _ in range(tries):
        a = ask(db, cl, "get", ["law"])
        if a[0]["answered"]:
            return True
        time.sleep(0.25)
    return False


def run(args):
    global IFACE
    IFACE = args.iface
    db = can_wire.load_db()
    block = os.path.join(args.dir, "ctrl.cfg")
    os.makedirs(args.dir, exist_ok=True)
    if os.path.exists(block):
        os.unlink(block)
    res = {}
    env, marks = None, os.path.join(args.dir, "fsync.marks")
    if args.slow_fsync:  # this controller's fsync 300 ms late: the save's write
        import slow_fsync
        env = slow_fsync.preload(os.environ, args.slow_fsync, marks)
        res["slow_fsync_us"] = 300000
    c = Ctrl(args.ctrl, block, 1, env=env)
    one, two = client(db, 1), client(db, 2)
    res["up"] = wait_up(db, one)
    res["iface"] = IFACE
    defaults = {d["key"]: d["value"] for d in ask(db, one, "get")}
    plan = {e.key: other_value(e, defaults[e.key]) for e in db.entries}
    plan["rate_hz"] = defaults["rate_hz"]  # the timer keeps its rate
    res["plan"] = dict(plan)  # what set_all wrote (get_all must read it back)
    res["set_all"] = ask(db, one, "set", [f"{k}={v!r}" for k, v in plan.items()])
    res["get_all"] = ask(db, one, "get")
    res["bad"] = ask(db, one, "set", ["cmd_on_V=12", "hp_order=2.5", "gain=3", "200=1"])
    res["reinit"] = ask(db, one, "reinit")
    time.sleep(1.5)  # the fail-safe hold after a re-initialise
    two = reopen(db, two) if IFACE.startswith("pipe:") else two
    res["wrong_sender"] = ask(db, two, "set", ["w=5"])
    res["right_sender"] = ask(db, one, "set", [f"w={plan['w_per_s'] * 1.5!r}"])
    plan["w_per_s"] = float(res["right_sender"][0].get("value", plan["w_per_s"]))
    res["plan_saved"] = dict(plan)  # ... and with the right sender's w: what save stores
    t0 = time.monotonic()
    res["save"] = ask(db, one, "save")
    res["save_s"] = time.monotonic() - t0
    res["fsync_marks"] = open(marks).read() if os.path.exists(marks) else ""
    res["report1"], res["stderr1"] = c.stop()

    c = Ctrl(args.ctrl, block, 1)
    one = reopen(db, one)
    wait_up(db, one)
    res["restart"] = ask(db, one, "get")
    res["report2"], _ = c.stop()

    with open(block, "r+b") as fh:
        fh.seek(20)
        b = fh.read(1)
        fh.seek(20)
        fh.write(bytes([b[0] ^ 0x04]))
    c = Ctrl(args.ctrl, block, 1)
    one = reopen(db, one)
    wait_up(db, one)
    res["corrupt"] = ask(db, one, "get", ["w_per_s"]) + ask(db, one, "load")
    res["report3"], _ = c.stop()

    c = Ctrl(args.ctrl, block, 0)
    one = reopen(db, one)
    wait_up(db, one)
    res["disabled"] = ask(db, one, "set", ["w=7"]) + ask(db, one, "get", ["w"])
    res["report4"], _ = c.stop()

    c = Ctrl(args.ctrl, block, 1)
    one = reopen(db, one)
    wait_up(db, one)
    one.bus.close()
    OPEN.remove(one)
    res["cli"] = []
    cli = [["config", "--can", IFACE, "get", "w", "--json"],
           ["config", "--can", IFACE, "--sender", "3", "set", "w=41", "--json"]]
    if not IFACE.startswith("pipe:"):  # OP_PARAM waits for a step: the pipe has no ticks
        cli.append(["set", "--can", IFACE, "w=40", "--json"])
    for argv in cli:
        p = subprocess.run([args.satmd, *argv], capture_output=True, text=True, timeout=60)
        res["cli"].append({"argv": argv, "rc": p.returncode, "stderr": p.stderr[-2000:],
                           "answers": [json.loads(ln) for ln in p.stdout.splitlines()
                                       if ln.startswith("{")]})
    res["report5"], _ = c.stop()
    with open(args.out, "w") as fh:
        json.dump(res, fh)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--ctrl", required=True)
    ap.add_argument("--satmd", required=True)
    ap.add_argument("--dir", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--iface", default=IFACE, help="vcan0 (the VM), or pipe:IN,OUT (a host test)")
    ap.add_argument("--slow-fsync", metavar="SO", help="the first controller's fsync 300 ms late "
                    "through this LD_PRELOAD shim (tests/lcm/slow_fsync.py)")
    run(ap.parse_args())


def check(res):
    """The host-side assertions over the guest's JSON (tests/can/test_vcan.py calls this)."""
    assert res["up"], "satmd-ctrl never answered a GET on vcan0"
    plan = res["plan"]

    def same(a, b):
        return abs(a - b) <= 1e-6 * max(1.0, abs(b))

    assert all(d["answered"] and d["result"] in ("ok", "pending") for d in res["set_all"]), \
        [d["line"] for d in res["set_all"] if d.get("result") not in ("ok", "pending")]
    got = {d["key"]: d["value"] for d in res["get_all"]}
    assert all(same(got[k], v) for k, v in plan.items()), \
        {k: (got[k], v) for k, v in plan.items() if not same(got[k], v)}
    assert [d["result"] for d in res["bad"]] == ["range", "range", "unknown", "unknown"]
    assert "cmd_on_V=12 outside 0 .. 10 V" in res["bad"][0]["reason"]
    assert "unknown key 'gain'" in res["bad"][2]["reason"]
    assert res["reinit"][0]["result"] == "ok"
    assert res["wrong_sender"][0]["result"] == "sender"
    assert "sender 2 is not the authorised writer" in res["wrong_sender"][0]["reason"]
    rs = res["right_sender"][0]
    assert rs["result"] == "ok" and rs["sender"] == 1 and rs["changes"], rs
    assert res["save"][0]["result"] == "written"
    if res.get("slow_fsync_us"):
        # the save's fsync 300 ms late, on the store's writer thread: answered once written,
        # while the fixed-rate loop kept its ticks (on the loop, 300 ms at 500 Hz would have
        # missed ~150 of them and held every command as long)
        assert res["fsync_marks"] == "fsync delayed\n", res["fsync_marks"]
        assert res["save_s"] >= 0.3, res["save_s"]
        # (the first controller's whole life, against the later ones' of about as long
        # without a slow store: the guest's one CPU under TCG adds the same misses to each)
        others = max(res[f"report{i}"].get("timer_missed", 0) for i in (2, 3, 4, 5))
        assert res["report1"]["timer_missed"] < 50 + others, (res["report1"], others)
    again = {d["key"]: d["value"] for d in res["restart"]}
    saved = res.get("plan_saved", plan)
    assert all(same(again[k], v) for k, v in saved.items()), \
        {k: (again[k], v) for k, v in saved.items() if not same(again[k], v)}  # save -> restart -> the same
    assert res["report2"]["store_boot"] == 0 and res["report2"]["store_fallbacks"] == 0
    w, load = res["corrupt"]
    assert not same(w["value"], saved["w_per_s"]), "a corrupt block: the defaults run"
    assert load["result"] == "store" and "crc" in load["reason"]
    assert res["report3"]["store_boot"] == 5 and res["report3"]["store_fallbacks"] == 1
    off_set, off_get = res["disabled"]
    assert off_set["result"] == "denied" and "writes are disabled" in off_set["reason"]
    assert off_get["result"] == "ok" and res["report4"]["writes_disabled"] >= 1
    get_w, foreign = res["cli"][:2]
    assert get_w["rc"] == 0 and get_w["answers"][0]["key"] == "w_per_s", get_w
    assert foreign["rc"] == 1 and foreign["answers"][0]["result"] == "sender", foreign
    if not res["iface"].startswith("pipe:"):
        set_w = res["cli"][2]
        assert set_w["rc"] == 0 and set_w["answers"][0]["result"] == "ok" and \
            set_w["answers"][0]["value"] == 40.0, set_w
