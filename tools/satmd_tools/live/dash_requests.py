"""The dashboard bridge's requests (satmd_tools.live.dash_bridge serves them): the page's
get / set / save / load / defaults / reinit / rearm, sent to the controller over LCM or CAN
as the authorised sender, one at a time from a worker thread, every one answered."""

from __future__ import annotations

import collections
import json
import sys
import threading
import time

from ..params import paramtable
from .dash_telemetry import clean

OPS = ("get", "set", "save", "load", "defaults", "reinit", "rearm")


class LcmConfig:
    """Configuration requests over LCM (ctrl_config_req / ctrl_config_ack)."""

    def __init__(self, sender, timeout_s=2.0):
        from .lcm_config import Client
        self.cl = Client(None, timeout_s, sender)

    def ask(self, op, key="", value=0.0):
        from .lcm_config import ack_dict
        a = self.cl.ask(op, key, value)
        return None if a is None else ack_dict(a)


class CanConfig:
    """The same over CAN (satmd_tools.live.can_config: OP_CONFIG / CTRL_CONFIG_ACK)."""

    def __init__(self, iface, sender, timeout_s=2.0):
        from . import can_config
        from ..bus import can_wire
        self.cc, self.db = can_config, can_wire.load_db()
        self.cl = can_config.client(iface, sender, self.db, timeout_s)
        self.sender = sender

    def ask(self, op, key="", value=0.0):
        from ..bus.can_wire import INDEX_NONE
        i, _ = self.cc._entry_of(self.db, key) if key else (INDEX_NONE, None)
        d = self.cc.answer_dict(self.db, self.sender, op, i, key, value,
                                self.cl.ask("OP_CONFIG", self.cc.OPS.index(op), i, value))
        self.cl.counters.save()
        if not d.get("answered"):
            return None
        d.setdefault("pending", False)
        return d


class Requests:
    """The page's requests waiting for the worker, in order, but: a write or an operation that
    comes during a read of the whole table (one round trip per entry: tens of seconds over
    CAN in the test VM) is served between two entries; and a read of the whole table asked
    for while another waits is answered by that one (one `config` event)."""

    def __init__(self):
        self.items = collections.deque()
        self.cv = threading.Condition()

    @staticmethod
    def whole_read(c) -> bool:
        return isinstance(c, dict) and c.get("op") == "get" and not c.get("key")

    def put(self, c):
        with self.cv:
            if self.whole_read(c) and any(self.whole_read(x) for x in self.items):
                return  # the waiting read answers it
            self.items.append(c)
            self.cv.notify()

    def get(self):
        with self.cv:
            while not self.items:
                self.cv.wait()
            return self.items.popleft()

    def urgent(self):
        """The oldest waiting request that is not a read of the whole table, or None."""
        with self.cv:
            for c in self.items:
                if not self.whole_read(c):
                    self.items.remove(c)
                    return c
            return None

    def __len__(self):
        return len(self.items)


def worker(cfg, cmds: Requests, out, alive=None):
    """The request thread: every request answered on out, whatever it raises, and on to the
    next. alive: a list whose first item is set to the monotonic time of the request being
    served (0 between requests), for the heartbeat."""
    keys = [p.key for p in paramtable.params()]
    while True:
        c = cmds.get()
        serve(cfg, c, keys, out, cmds, alive)


def serve(cfg, c, keys, out, cmds=None, alive=None) -> None:
    """One request answered on out: its answer, or `error` with the reason. Never raises
    (Out ends the process itself when the server is gone)."""
    if alive is not None:
        alive[0] = time.monotonic()
    try:
        if not isinstance(c, dict):
            raise BadRequest(f"a request is a JSON object {{\"cmd\": ID, \"op\": ...}}, not "
                            f"{json.dumps(c)[:80]}")
        if c.get("op") not in OPS:
            raise BadRequest(f"op {c.get('op')!r} unknown: one of {', '.join(OPS)}")
        _request(cfg, c, keys, out, cmds, alive)
    except BaseException as e:  # noqa: BLE001 (a thread's end is no one's answer)
        if not isinstance(e, BadRequest):  # (a bad line: the answer says it all)
            try:
                import traceback
                traceback.print_exc(file=sys.stderr)
                sys.stderr.flush()
            except Exception:  # noqa: BLE001
                pass
        d = c if isinstance(c, dict) else {}
        what = "bad-input" if isinstance(e, BadRequest) else "error"
        ev = {"ev": "ack", "cmd": d.get("cmd"), "op": d.get("op"), "key": d.get("key"),
              "result": what, "reason": str(e) if what == "bad-input" else f"{type(e).__name__}: {e}"}
        if Requests.whole_read(d):
            ev.update(ev="config", error=f"reading the configuration failed: {ev['reason']}")
        try:
            out(**ev)
        except Exception:  # noqa: BLE001 (an answer JSON cannot carry: the reason as text)
            out(ev="ack", cmd=repr(d.get("cmd"))[:40], op=repr(d.get("op"))[:40],
                key=repr(d.get("key"))[:80], result="error", reason=repr(ev["reason"])[:300])
    finally:
        if alive is not None:
            alive[0] = 0.0


class BadRequest(ValueError):
    """A line from the server that is not a request (answered bad-input, no traceback)."""


def _request(cfg, c: dict, keys, out, cmds=None, alive=None) -> None:
    op = c.get("op")
    t0 = time.monotonic()
    if op == "get" and not c.get("key"):
        entries, pending = [], False
        for k in keys:
            # a write or an operation the page sent meanwhile goes first (this read is
            # long over CAN; a get that follows its answer reads what it left)
            while cmds is not None and (u := cmds.urgent()) is not None:
                serve(cfg, u, keys, out, None, alive)
                if alive is not None:
                    alive[0] = time.monotonic()
            d = cfg.ask("get", k)
            if d is None:
                out(ev="config", cmd=c.get("cmd"), error=f"no answer to get {k} within 2 s")
                return
            pending = pending or bool(d.get("pending"))
            entries.append({"key": k, "value": clean(d.get("value")), "unit": d.get("unit")})
        out(ev="config", cmd=c.get("cmd"), entries=entries, pending=pending,
            ms=round(1e3 * (time.monotonic() - t0), 1))
        return
    try:
        d = cfg.ask(op, c.get("key") or "", float(c.get("value") or 0.0))
    except (ValueError, TypeError) as e:
        out(ev="ack", cmd=c.get("cmd"), op=op, key=c.get("key"), result="bad-input",
            reason=str(e))
        return
    if d is None:
        out(ev="ack", cmd=c.get("cmd"), op=op, key=c.get("key"), result="timeout",
            reason="no answer within 2 s (is satmd-ctrl running?)")
        return
    d = {k: v for k, v in d.items() if k not in ("ev", "cmd")}
    out(ev="ack", cmd=c.get("cmd"), ms=round(1e3 * (time.monotonic() - t0), 1),
        **{k: clean(v) for k, v in d.items()})
