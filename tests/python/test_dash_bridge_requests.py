"""The dashboard bridge's request path and main loop stay alive: every request the page
sends is answered, with `error` and its reason when serving it failed (a CAN socket error,
a timeout, a value JSON cannot carry, a line that is not a request), and the request thread
goes on; a write waits for no long read of the whole table; the telemetry goes on when
taking messages costs more than their rate; a bridge whose bus is silent says so every few
seconds, and the page's server says when a bridge sends nothing at all."""

import errno
import json
import os
import select
import socket
import subprocess
import sys
import threading
import time

import pytest

from satmd_tools import dash_bridge, dashboard, paramtable

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class _Lines:
    """A bridge's stdout, one event at a time with a deadline."""

    def __init__(self, fh):
        self.fh, self.buf, self.seen = fh, b"", []

    def next(self, pred, timeout_s):
        """The first event so far or to come (within timeout_s) for which pred holds."""
        for ev in self.seen:
            if pred(ev):
                return ev
        end = time.monotonic() + timeout_s
        while True:
            while b"\n" in self.buf:
                line, _, self.buf = self.buf.partition(b"\n")
                ev = json.loads(line)
                self.seen.append(ev)
                if pred(ev):
                    return ev
            left = end - time.monotonic()
            if left <= 0 or not select.select([self.fh], [], [], left)[0]:
                raise AssertionError(f"no such event within {timeout_s} s; seen {self.seen[-8:]}")
            chunk = os.read(self.fh.fileno(), 65536)
            if not chunk:
                raise AssertionError(f"the bridge ended; seen {self.seen[-8:]}")
            self.buf += chunk


def test_the_real_bridge_answers_lines_that_are_no_request_and_the_next_request():
    """The bridge process as the page's server runs it (LCM over memq://: no controller, so
    a set times out after 2 s): a JSON line that is not an object, one with an unknown op
    and one that is not JSON each get their answer, and the set after them still gets its
    own (before: the first line ended the request thread, whose error handler called .get on
    it, and no request was ever answered again)."""
    env = dict(os.environ, LCM_DEFAULT_URL="memq://", PYTHONPATH=os.path.join(ROOT, "tools"))
    p = subprocess.Popen([sys.executable, "-m", "satmd_tools.dash_bridge"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    try:
        ev = _Lines(p.stdout)
        ev.next(lambda e: e["ev"] == "hello", 30)
        p.stdin.write(b'[1]\n{"cmd": 1, "op": "frob"}\nnot json\n'
                      b'{"cmd": 2, "op": "set", "key": "w_per_s", "value": 15}\n')
        p.stdin.flush()
        a = ev.next(lambda e: e["ev"] == "ack" and e["cmd"] is None, 10)
        assert a["result"] == "bad-input" and "JSON object" in a["reason"] and "[1]" in a["reason"], a
        a = ev.next(lambda e: e["ev"] == "ack" and e["cmd"] == 1, 10)
        assert a["result"] == "bad-input" and "'frob' unknown" in a["reason"], a
        e = ev.next(lambda e: e["ev"] == "error", 10)
        assert "not a JSON command" in e["what"], e
        a = ev.next(lambda e: e["ev"] == "ack" and e["cmd"] == 2, 10)
        assert a["result"] == "timeout" and a["key"] == "w_per_s", a
        # its heartbeat while the request ran (the request's age) and the bus's silence
        beats = [e for e in ev.seen if e["ev"] == "bridge"]
        assert beats and beats[-1]["flushes_per_s"] > 5, beats
        ev.next(lambda e: e["ev"] == "quiet", 10)
    finally:
        p.kill()
        p.wait()


class _Cfg:
    """What the request thread asks (LcmConfig / CanConfig's ask) with the failures of a
    CAN path injected by key: the real ones need a VM (SocketCAN) and luck."""

    def __init__(self, fail=None, delay_s=0.0):
        self.fail, self.delay_s, self.asked = fail or {}, delay_s, []

    def ask(self, op, key="", value=0.0):
        self.asked.append((op, key))
        time.sleep(self.delay_s)
        f = self.fail.get((op, key))
        if isinstance(f, BaseException):
            raise f
        if f == "nan":
            return {"op": op, "key": key, "result": "ok", "value": float("nan"), "unit": "-"}
        if f == "none":
            return None
        return {"op": op, "key": key, "result": "ok", "value": float(value or 1.0), "unit": "-"}


def _worker(cfg):
    out, lock = [], threading.Lock()

    def emit(**ev):
        line = json.dumps(ev, allow_nan=False)  # what Out sends must be JSON
        with lock:
            out.append(json.loads(line))
    cmds = dash_bridge.Requests()
    t = threading.Thread(target=dash_bridge.worker, args=(cfg, cmds, _Emit(emit)), daemon=True)
    t.start()
    return cmds, out, t


class _Emit:
    def __init__(self, fn):
        self.fn = fn

    def __call__(self, **ev):
        try:
            self.fn(**ev)
        except ValueError:  # as Out does: non-finite values as null
            self.fn(**dash_bridge._finite(ev))


def _wait(out, pred, timeout_s=5.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        got = [e for e in list(out) if pred(e)]
        if got:
            return got[0]
        time.sleep(0.01)
    raise AssertionError(f"not answered within {timeout_s} s: {out[-5:]}")


def test_every_failure_on_the_request_path_is_answered_and_the_thread_goes_on():
    keys = [p.key for p in paramtable.params()]
    cfg = _Cfg({("get", keys[3]): OSError(errno.ENOBUFS, "No buffer space available"),
                ("set", "w_per_s"): socket.timeout("timed out"),
                ("set", "law"): RuntimeError("the bus went away"),
                ("get", "rate_hz"): "nan"})
    cmds, out, t = _worker(cfg)
    cmds.put({"cmd": 1, "op": "get"})
    c = _wait(out, lambda e: e.get("cmd") == 1)
    assert c["ev"] == "config" and "OSError" in c["error"] and "No buffer space" in c["error"], c
    cmds.put({"cmd": 2, "op": "set", "key": "w_per_s", "value": 15})
    cmds.put({"cmd": 3, "op": "set", "key": "law", "value": 1})
    cmds.put({"cmd": 4, "op": "set", "key": "w_per_s", "value": "fifteen"})
    a2, a3, a4 = (_wait(out, lambda e, i=i: e.get("cmd") == i) for i in (2, 3, 4))
    assert a2["result"] == "error" and "timed out" in a2["reason"], a2
    assert a3["result"] == "error" and a3["reason"] == "RuntimeError: the bus went away", a3
    assert a4["result"] == "bad-input" and "fifteen" in a4["reason"], a4
    # a value JSON cannot carry (NaN) comes as null, the rest of the table as read
    cfg.fail.pop(("get", keys[3]))
    cmds.put({"cmd": 5, "op": "get"})
    c = _wait(out, lambda e: e.get("cmd") == 5)
    assert c["ev"] == "config" and len(c["entries"]) == len(keys), c
    assert c["entries"][keys.index("rate_hz")]["value"] is None
    assert t.is_alive()


def test_a_write_does_not_wait_for_a_long_read_of_the_table():
    """Over CAN in the test VM a read of the whole table is one round trip per entry (tens of
    seconds when answers need their retry); a set sent meanwhile is answered between two
    entries, and a second read asked for meanwhile is the same answer."""
    keys = [p.key for p in paramtable.params()]
    cfg = _Cfg(delay_s=0.01)
    cmds, out, _ = _worker(cfg)
    cmds.put({"cmd": 1, "op": "get"})
    time.sleep(0.05)
    cmds.put({"cmd": 2, "op": "get"})
    cmds.put({"cmd": 3, "op": "get"})  # answered by cmd 2's read
    cmds.put({"cmd": 4, "op": "set", "key": "w_per_s", "value": 15})
    _wait(out, lambda e: e.get("cmd") == 2, 10)
    order = [e.get("cmd") for e in out]
    assert order.index(4) < order.index(1) < order.index(2), order
    assert 3 not in order
    assert cfg.asked.count(("get", keys[-1])) == 2  # two reads, not three


class _Busy:
    """A socket that always has something to take, each take costing cost_s (a backlog on a
    CPU slower than the messages come)."""

    def __init__(self, tel, raws, cost_s):
        self.a, self.b = socket.socketpair()
        self.b.send(b"x")  # readable for good
        self.tel, self.raws, self.cost_s, self.k = tel, raws, cost_s, 0

    def fileno(self):
        return self.a.fileno()

    def handle(self):
        time.sleep(self.cost_s)
        self.tel.truth_raw(self.raws[self.k % len(self.raws)])
        self.k += 1


def _truths(n_msgs=200, n=10, rate=2500.0):
    from satmd_tools import lcmlog
    lcmlog.load_types()
    from satmd.rig_truth import rig_truth
    out = []
    for k in range(n_msgs):
        m = rig_truth()
        m.utime, m.seq, m.first_index, m.analysis_rate_hz, m.n = k, k, k * n, rate, n
        m.t_s = [(k * n + j) / rate for j in range(n)]
        m.force_N = m.x_m = m.xd_mps = m.xa_m = m.xad_mps = m.damper_force_N = [0.0] * n
        m.cmd_V, m.f_exc_hz, m.crc32 = [0.0] * n, [24.0] * n, 0
        out.append(m.encode())
    return out, rig_truth


def test_telemetry_goes_on_when_taking_messages_costs_more_than_they_come(monkeypatch):
    """The drain between two flushes is bounded: a socket that is never empty (each message
    costing 5 ms) still lets the flushes through at their rate, and the heartbeat says how
    many (an unbounded drain never reached the flush: the page's plots stopped for good
    while the bridge ran)."""
    monkeypatch.setattr(dash_bridge, "HEARTBEAT_S", 0.5)
    out = []
    tel = dash_bridge.Telemetry(lambda **ev: out.append(ev), span_s=100.0)
    raws, rig_truth = _truths()
    tel.fingerprint, tel.decode_one = rig_truth._get_packed_fingerprint(), rig_truth.decode
    pump = dash_bridge.Pump(lambda **ev: out.append(ev), tel, [_Busy(tel, raws, 0.005)])
    end = time.monotonic() + 1.6
    while time.monotonic() < end:
        pump.once()
    samples = [e for e in out if e["ev"] == "samples"]
    beats = [e for e in out if e["ev"] == "bridge"]
    assert len(samples) >= 16, len(samples)  # 20 a second nominal: >= 10 a second
    assert beats and min(b["flushes_per_s"] for b in beats) >= 10, beats
    assert not [e for e in out if e["ev"] in ("quiet", "error")], out[-3:]


def test_a_silent_bus_is_said_again_and_a_silent_bridge_is_called_stuck(monkeypatch):
    monkeypatch.setattr(dash_bridge, "QUIET_S", 0.2)
    monkeypatch.setattr(dash_bridge, "QUIET_AGAIN_S", 0.3)
    out = []
    tel = dash_bridge.Telemetry(lambda **ev: out.append(ev), span_s=2.0)
    a, _b = socket.socketpair()
    src = type("S", (), {"fileno": a.fileno, "handle": lambda self: None})()
    pump = dash_bridge.Pump(lambda **ev: out.append(ev), tel, [src])
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        pump.once()
    quiet = [e["s"] for e in out if e["ev"] == "quiet"]
    assert len(quiet) >= 2 and quiet[-1] > quiet[0], quiet  # said again, with its length
    # the page's server: a bridge that sent nothing for STALL_S is stuck, not "running"
    hub = dashboard.Hub("ns", None, None)
    hub.state, hub.last_rx = "up", time.monotonic() - dashboard.STALL_S - 1
    hub.check_stall()
    assert hub.state == "stalled" and "sent nothing" in hub.why, hub.why
    hub._event({"ev": "bridge", "flushes_per_s": 20.0})
    assert hub.state == "up"


def test_out_sends_non_finite_values_as_null():
    r, w = os.pipe()
    with os.fdopen(w, "w") as fh:
        dash_bridge.Out(fh)(ev="samples", t=[0.0, 1.0], x_um=[float("nan"), float("inf")])
    with os.fdopen(r) as fh:
        assert json.loads(fh.readline()) == {"ev": "samples", "t": [0.0, 1.0], "x_um": [None, None]}


def test_the_plots_come_back_after_a_quiet_spell_of_the_bus(monkeypatch):
    """rig_truth for 0.3 s, none for 0.6 s (the bridge says quiet), then again: the samples
    come back (in both full opt-in VM runs of the last stop they never did), and the page's
    server goes from silent back to running."""
    monkeypatch.setattr(dash_bridge, "QUIET_S", 0.2)
    out = []
    tel = dash_bridge.Telemetry(lambda **ev: out.append(ev), span_s=100.0)
    raws, rig_truth = _truths(n_msgs=400)
    tel.fingerprint, tel.decode_one = rig_truth._get_packed_fingerprint(), rig_truth.decode
    t0 = time.monotonic()
    src = _Busy(tel, raws, 0.002)
    src.handle_busy = src.handle
    src.handle = lambda: src.handle_busy() if not 0.3 < time.monotonic() - t0 < 0.9 else time.sleep(0.001)
    pump = dash_bridge.Pump(lambda **ev: out.append(ev), tel, [src])
    while time.monotonic() - t0 < 1.5:
        pump.once()
    kinds = [e["ev"] for e in out if e["ev"] in ("samples", "quiet")]
    q = kinds.index("quiet")
    assert "samples" in kinds[:q] and kinds[q + 1:].count("samples") >= 5, kinds
    hub = dashboard.Hub("ns", None, None)
    hub._event({"ev": "hello", "bus": "LCM"})
    hub._event({"ev": "quiet", "s": 3.0})
    assert hub.state == "quiet" and "the bridge runs" in hub.why
    hub._event(next(e for e in out[::-1] if e["ev"] == "samples"))
    assert hub.state == "up"
