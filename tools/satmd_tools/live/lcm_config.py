"""`./satmd config get|set|save|load|defaults|reinit|rearm`: the controller's configuration
over LCM (what each operation does: README.md, docs/interfaces.md).

Each request is one satmd.ctrl_config_req on SATMD_CONFIG carrying this tool's sender id
(--sender, $SATMD_SENDER, default 1) and a random request id; the controller's
ctrl_config_ack on SATMD_CONFIG_ACK counts only when it echoes both. `get` needs no
authorisation; every other operation is refused unless satmd-ctrl runs with
--allow-writes and this sender's id. Joins the live loop's namespace by itself. Exit 0
when every request was done, 1 when one was refused or unanswered, 2 on bad input.
"""

from __future__ import annotations

import json
import os
import random
import sys
import time

from . import lcm_set
from ..analysis import lcmlog
from ..params import opreq, paramtable
from ..params.sender import SenderError, sender_id

CHANNEL_REQ = "SATMD_CONFIG"
CHANNEL_ACK = "SATMD_CONFIG_ACK"
OPS = opreq.OPS
RESULTS = lcm_set.RESULTS
STORES = opreq.STORES


ConfigError = opreq.RequestError


def _types():
    return lcmlog.lcm_types("ctrl_config_req", "ctrl_config_ack")


def requests(op: str, items) -> list:
    """[(op, key, value)] of one command line; ConfigError on bad input."""
    def entry_of(key):
        try:
            return paramtable.param(key)
        except (KeyError, paramtable.TableError):
            return None
    keys = [p.key for p in paramtable.params()] if op == "get" and not items else ()
    return [(o, k, v) for o, k, _, v in opreq.config_requests(op, items, entry_of, keys)]


class Client:
    def __init__(self, url=None, timeout_s=2.0, sender=None):
        import lcm
        self.req_t, self.ack_t = _types()
        self.lc = lcm.LCM(url or os.environ.get("LCM_DEFAULT_URL", ""))
        self.timeout_s = timeout_s
        self.sender = sender_id() if sender is None else sender
        self.acks = {}
        self.ignored = 0  # answers to other requests or senders
        self.lc.subscribe(CHANNEL_ACK, self._on_ack)

    def _on_ack(self, _ch, data):
        try:
            a = self.ack_t.decode(data)
        except (ValueError, IOError):
            self.ignored += 1
            return
        if a.sender_id != self.sender or a.op == self.ack_t.OP_PARAMS:
            self.ignored += 1
            return
        self.acks[a.request_id] = a

    def ask(self, op: str, key: str = "", value: float = 0.0):
        """The controller's ack of one request, or None when none came within the timeout."""
        q = self.req_t()
        q.utime = int(time.time() * 1e6)
        q.request_id = random.getrandbits(62)
        q.sender_id = self.sender
        q.op = OPS.index(op)
        q.key = key
        q.value = float(value)
        self.lc.publish(CHANNEL_REQ, q.encode())
        lcm_set.handle_until(self.lc, lambda: q.request_id in self.acks, self.timeout_s)
        return self.acks.pop(q.request_id, None)


def ack_dict(a) -> dict:
    return {"op": OPS[a.op] if 0 <= a.op < len(OPS) else a.op, "key": a.key,
            "request_id": a.request_id, "sender": a.sender_id,
            "value": a.value, "unit": a.unit,
            "result": RESULTS[a.result] if 0 <= a.result < len(RESULTS) else a.result,
            "reason": a.reason, "pending": bool(a.pending),
            "store_boot": STORES[a.store_boot] if 0 <= a.store_boot < len(STORES) else a.store_boot,
            "store_last": STORES[a.store_last] if 0 <= a.store_last < len(STORES) else a.store_last,
            "requests": a.requests, "refused": a.refused, "saves": a.saves,
            "reinits": a.reinits}


def _value_text(key: str, v: float, unit: str) -> str:
    try:
        p = paramtable.param(key)
        if p.type == "enum" and float(v).is_integer() and 0 <= v < len(p.values):
            return p.values[int(v)]
    except (KeyError, paramtable.TableError):
        pass
    return f"{v:g}{(' ' + unit) if unit else ''}"


def _line(d: dict) -> str:
    if d["key"]:
        head = f"{d['key']} = {_value_text(d['key'], d['value'], d['unit'])}"
    elif d["op"] in ("save", "rearm", "reinit") and \
            d["result"] == ("written" if d["op"] == "save" else "ok"):
        head = opreq.DONE_TEXT[d["op"]]
    else:
        head = d["op"]
    if d.get("old") is not None and d["op"] == "set" and d["result"] in ("ok", "pending"):
        # as over CAN: "w_per_s = 30 1/s  (w_per_s: 15 -> 30)"
        head += (f"  ({d['key']}: {_value_text(d['key'], d['old'], '')} -> "
                 f"{_value_text(d['key'], d['value'], '')})")
    if d["result"] == "pending":
        return head + "  (staged: `satmd config reinit` applies it)"
    if d["op"] == "get" and d.get("staged"):
        head += "  [staged]"
    if d["result"] in ("ok", "written"):
        return head
    why = d["reason"] + (paramtable.did_you_mean(d.get("asked") or d["key"])
                         if d["result"] == "unknown" else "")
    return head + f"  [refused, {d['result']}: {why}]"


def add_parser(sub) -> None:
    p = sub.add_parser("config", help="the controller's configuration over LCM: get, set, save, "
                                      "load, defaults, reinit, rearm")
    p.add_argument("op", choices=OPS)
    p.add_argument("items", nargs="*", metavar="KEY[=VALUE]")
    p.add_argument("--lcm-url", default=None, help="LCM provider (default: the live loop's)")
    p.add_argument("--timeout", type=float, default=2.0, help="wait per answer [s]")
    p.add_argument("--json", action="store_true", help="one JSON object per answer")
    p.add_argument("--sender", default=None, metavar="ID",
                   help="this tool's sender id 1..15 (default $SATMD_SENDER or 1)")
    p.set_defaults(fn=cmd_config)


def cmd_config(args) -> int:
    from .. import live
    try:
        reqs = requests(args.op, args.items)
        sender = sender_id(args.sender)
        live.join("config", explicit_url=bool(args.lcm_url))
    except (ConfigError, paramtable.TableError, SenderError) as e:
        print(f"satmd: error: config {e}", file=sys.stderr)
        return 2
    cl = Client(args.lcm_url, args.timeout, sender)
    status = 0
    staged_note = False
    for op, key, value in reqs:
        old = None
        if op == "set":  # the value before, for "old -> new"
            g = cl.ask("get", key)
            old = g.value if g is not None and g.result == 0 else None
        a = cl.ask(op, key, value)
        if a is None:
            print(f"satmd config: {op} {key}: no answer within {args.timeout:g} s (is satmd-ctrl "
                  f"running on this LCM network?)", file=sys.stderr)
            return 1
        d = ack_dict(a)
        if d["result"] == "unknown":
            d["did_you_mean"] = paramtable.did_you_mean(key).strip(" ()?").replace("did you mean ", "")
            d["asked"] = key
        if old is not None:
            d["old"] = old
        if op == "get" and d["pending"] and d["result"] == "ok":
            # while staged changes wait, an entry that cannot change online reads as its
            # staged value (what reinit applies)
            try:
                d["staged"] = not paramtable.param(d["key"]).online
            except (KeyError, paramtable.TableError):
                d["staged"] = False
            staged_note = staged_note or d["staged"]
        print(json.dumps(d) if args.json else _line(d), flush=True)
        if d["result"] not in ("ok", "pending", "written"):
            status = 1
    if staged_note and not args.json:
        print("satmd config: staged changes wait for `satmd config reinit`: the entries marked "
              "[staged] show the staged configuration's value, not the running one")
    return status
