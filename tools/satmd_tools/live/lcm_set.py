"""`./satmd set KEY=VALUE ...`: change controller parameters online over LCM.

Publishes one satmd.ctrl_params on SATMD_PARAMS with the mask of the fields given, this
tool's sender id (--sender, $SATMD_SENDER, default 1) and a random request id, then waits
for the controller's answer to each field (ctrl_config_ack, op OP_PARAMS) echoing both and
reports which it accepted or why it refused them; anything else on the bus is ignored.
Keys, units and ranges: the controller's online parameters (satmd_tools.params.paramtable).
Exit 0 when every field was accepted, 1 when one was refused or unanswered, 2 on bad input.
"""

from __future__ import annotations

import os
import random
import select
import sys
import time
from struct import error as struct_error

from ..bus import lcm_url
from ..analysis import lcmlog
from ..params import opreq, paramtable
from ..params.sender import SENDER_ENV, SENDER_MAX, SenderError, sender_id

CHANNEL_PARAMS = "SATMD_PARAMS"
CHANNEL_ACK = "SATMD_CONFIG_ACK"
RESULTS = ("ok", "pending", "written", "unknown", "range", "store", "bad-op", "init",
           "denied", "sender", "superseded")


SetError = opreq.RequestError   # bad KEY=VALUE: names the key, the value and what is allowed


def _types():
    return lcmlog.lcm_types("ctrl_params", "ctrl_config_ack")


def handle_until(lc, done, timeout_s: float) -> None:
    """lc's messages as they come, until done() or timeout_s have passed."""
    t_end = time.monotonic() + timeout_s
    while not done() and time.monotonic() < t_end:
        if select.select([lc.fileno()], [], [], max(0.0, t_end - time.monotonic()))[0]:
            lc.handle()


def result_name(r: int) -> str:
    return RESULTS[r] if 0 <= r < len(RESULTS) else str(r)


def parse(assignments, check=True) -> dict:
    """['w=115', 'law=dbg'] -> {'w_per_s': 115.0, 'law': 1}; SetError on bad input."""
    try:
        table = paramtable.params()
    except paramtable.TableError as e:
        raise SetError(str(e)) from None
    online = paramtable.online()
    known = {n for p in table if not p.online for n in p.names()}
    return {p.key: int(v) if p.type == "enum" else v
            for p, v in opreq.set_requests(assignments, online, known, check,
                                           " (the others: `satmd config set`)")}


def message(values: dict, request_id: int, sender: int = 1):
    """The ctrl_params message: field <key> = value, mask bit SET_<KEY> for each key."""
    ctrl_params, _ = _types()
    m = ctrl_params()
    m.utime = int(time.time() * 1e6)
    m.request_id = request_id
    m.sender_id = sender
    m.mask = 0
    for key, v in values.items():
        m.mask |= getattr(ctrl_params, "SET_" + key.upper())
        setattr(m, key, int(v) if paramtable.param(key).type == "enum" else float(v))
    return m


def publish(values: dict, url=None, timeout_s: float = 2.0, sender=None) -> dict:
    """Publish and wait for the answer to each field. Returns {"request_id", "sender",
    "acked": every field answered, "fields": {key: {"result", "value", "reason"}},
    "accepted": n, "rejected": n, "last_reject": str, "ignored": answers not ours}."""
    import lcm

    sender = sender_id() if sender is None else sender
    ctrl_params, ctrl_config_ack = _types()
    rid = random.getrandbits(62)
    lc = lcm.LCM(url or os.environ.get("LCM_DEFAULT_URL", ""))
    fields, other, ignored = {}, [], [0]

    def on_ack(_ch, data):
        try:
            a = ctrl_config_ack.decode(data)
        except (ValueError, IOError, struct_error):
            ignored[0] += 1
            return
        if a.request_id != rid or a.sender_id != sender or a.op != ctrl_config_ack.OP_PARAMS:
            ignored[0] += 1  # another request's answer, or not an answer to ctrl_params
            return
        d = {"result": result_name(a.result), "value": a.value, "reason": a.reason}
        if a.key in values:
            fields[a.key] = d
        else:
            other.append(d)  # the message as a whole (unknown mask bits)

    lc.subscribe(CHANNEL_ACK, on_ack)
    lc.publish(CHANNEL_PARAMS, message(values, rid, sender).encode())
    handle_until(lc, lambda: len(fields) >= len(values), timeout_s)
    refused = [f"{k}: {d['reason'] or d['result']}" for k, d in fields.items()
               if d["result"] != "ok"] + [d["reason"] for d in other]
    return {"request_id": rid, "sender": sender, "values": values,
            "acked": len(fields) == len(values), "fields": fields,
            "accepted": sum(d["result"] == "ok" for d in fields.values()),
            "rejected": len(refused), "last_reject": refused[-1] if refused else "",
            "refusals": refused, "other": [d["reason"] for d in other], "ignored": ignored[0]}


def add_parser(sub) -> None:
    """Register `set` on the satmd CLI's subparsers."""
    p = sub.add_parser("set", help="change controller parameters online over LCM (ctrl_params)")
    p.add_argument("assignments", nargs="+", metavar="KEY=VALUE",
                   help="an online parameter of the controller by key or alias, e.g. "
                        "w_per_s=115 (w=115), law=dbg, cmd_on_V=8.5; `satmd-ctrl "
                        "--print-config` lists them")
    p.add_argument("--lcm-url", default=None, help="LCM provider (default $LCM_DEFAULT_URL)")
    p.add_argument("--timeout", type=float, default=2.0, help="wait for the acknowledgement [s]")
    p.add_argument("--no-check", action="store_true", help="send out-of-range values anyway")
    p.add_argument("--sender", default=None, metavar="ID",
                   help=f"this tool's sender id 1..{SENDER_MAX} (default ${SENDER_ENV} or 1); "
                        f"satmd-ctrl takes writes only from its --allow-writes ID")
    p.set_defaults(fn=cmd_set)


def cmd_set(args) -> int:
    try:
        values = parse(args.assignments, check=not args.no_check)
        sender = sender_id(args.sender)
    except (SetError, SenderError) as e:
        print(f"satmd: error: set {e}", file=sys.stderr)
        return 2
    url = args.lcm_url or os.environ.get("LCM_DEFAULT_URL", "")
    if (why := lcm_url.check(url)):
        print(f"satmd: error: set {why}", file=sys.stderr)
        return 2
    from .. import live
    live.join("set", explicit_url=bool(args.lcm_url))  # re-runs inside the live loop's namespace
    res = publish(values, args.lcm_url, args.timeout, sender)
    return report(res, args.timeout)


def report(res: dict, timeout_s: float) -> int:
    """Print the outcome of publish(); the exit code."""
    values = res["values"]
    what = " ".join(f"{k}={v:g}" for k, v in values.items())
    tag = f"request {res['request_id']}, sender {res['sender']}"
    missing = [k for k in values if k not in res["fields"]]
    for k, d in res["fields"].items():
        if d["result"] != "ok":
            print(f"satmd set: {k}={values[k]:g} refused ({d['result']}): {d['reason']}",
                  file=sys.stderr)
    for r in res["other"]:
        print(f"satmd set: refused: {r}", file=sys.stderr)
    if missing:
        print(f"satmd set: published {what} ({tag}); no answer for {', '.join(missing)} within "
              f"{timeout_s:g} s (is satmd-ctrl running on this LCM network?)", file=sys.stderr)
        return 1
    if res["rejected"]:
        n = f"{res['accepted']} accepted, {res['rejected']} refused" if res["accepted"] else "refused"
        print(f"satmd set: {what}: {n} ({tag})")
        return 1
    now = " ".join(f"{k}={_shown(k, d['value'])}" for k, d in res["fields"].items())
    print(f"satmd set: {what}: accepted ({tag}; applied at the next step: {now})")
    return 0


def _shown(key: str, v: float) -> str:
    p = paramtable.param(key)
    if p.type == "enum" and float(v).is_integer() and 0 <= v < len(p.values):
        return p.values[int(v)]
    return f"{v:g}"
