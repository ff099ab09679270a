"""`./satmd config --can IFACE ...` and `./satmd set --can IFACE KEY=VALUE`: the
controller's configuration and its online parameters over CAN (msgs/satmd.dbc).

Each request is one OP_CONFIG (or OP_PARAM) frame carrying this tool's sender id and a
token chosen per request; the controller answers with CTRL_CONFIG_ACK (CTRL_PARAM_ACK)
echoing both, after a CTRL_PARAM_CHANGE pair (old, new) for every value in force it
changed. The E2E alive counter continues from this tool's last run (a small state file);
a first frame refused for its counter goes once more with the next one. Standard library
only (a raw AF_CAN socket, the DBC read by satmd_tools.bus.can_wire). Exit 0 when every
request was done, 1 when one was refused or unanswered, 2 on bad input.
"""

from __future__ import annotations

import json
import os
import random
import select
import socket
import struct
import sys
import tempfile
import time

from ..bus import can_wire
from ..params import opreq
from ..params.sender import SenderError, sender_id

OPS = opreq.OPS
RESULTS = {0: "ok", 1: "pending", 2: "written", 3: "unknown", 4: "range", 5: "store",
           6: "bad-op", 7: "init", 8: "denied", 9: "sender", 10: "superseded", 11: "full"}
PARAM_RESULTS = {0: "ok", 2: "range", 3: "unknown", 8: "denied", 9: "sender",
                 10: "superseded", 11: "full"}
DONE = ("ok", "pending", "written")
RETRY_S = 0.5  # the first frame's wait before the next counter is tried (a controller answers in ms)
_FRAME = struct.Struct("=IB3x8s")


CanConfigError = opreq.RequestError   # bad input: names the key, the value, what is allowed


# ---- the bus ------------------------------------------------------------------------------

class SocketBus:
    """A raw SocketCAN socket on iface, receiving only the controller's answers."""

    def __init__(self, iface: str, ids):
        if not hasattr(socket, "AF_CAN"):
            raise OSError("this Python has no socket.AF_CAN (SocketCAN needs Linux)")
        try:
            self.s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        except OSError as e:
            raise OSError(f"cannot open a CAN socket: {e.strerror} (no SocketCAN in this "
                          f"kernel? `modprobe can-raw`)") from None
        flt = b"".join(struct.pack("=II", i, 0x7FF) for i in ids)
        self.s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, flt)
        try:
            self.s.bind((iface,))
        except OSError as e:
            self.s.close()
            raise OSError(f"CAN interface {iface}: {e.strerror}") from None

    def send(self, can_id: int, data: bytes) -> None:
        self.s.send(_FRAME.pack(can_id, len(data), data))

    def recv(self, timeout_s: float):
        """(can_id, data) of the next frame, or None after timeout_s."""
        self.s.settimeout(max(timeout_s, 1e-4))
        try:
            raw = self.s.recv(_FRAME.size)
        except (socket.timeout, BlockingIOError):
            return None
        can_id, dlc, data = _FRAME.unpack(raw[:_FRAME.size])
        return can_id & 0x1FFFFFFF, data[:dlc]

    def close(self) -> None:
        self.s.close()


class PipeBus:
    """`--can pipe:IN,OUT`: the other end of `satmd-ctrl --can replay:IN,OUT` when IN and
    OUT are named pipes (a host test of the real command line without SocketCAN): frames
    go to IN as candump lines, the controller's answers come from OUT as ID#DATA lines."""

    def __init__(self, spec: str, ids):
        inp, _, out = spec.partition(",")
        if not inp or not out:
            raise OSError(f"pipe:{spec}: give the controller's input and output, pipe:IN,OUT")
        self.ids, self.buf = set(ids), b""
        self.w = open(inp, "w")
        self.r = os.open(out, os.O_RDONLY)

    def send(self, can_id: int, data: bytes) -> None:
        self.w.write(f"(0.000000) pipe {can_id:03X}#{data.hex().upper()}\n")
        self.w.flush()

    def recv(self, timeout_s: float):
        end = time.monotonic() + timeout_s
        while True:
            while b"\n" in self.buf:
                line, _, self.buf = self.buf.partition(b"\n")
                can_id, _, hexdata = line.decode(errors="replace").strip().partition("#")
                try:
                    got = int(can_id, 16), bytes.fromhex(hexdata)
                except ValueError:
                    continue
                if got[0] in self.ids:
                    return got
            left = end - time.monotonic()
            if left <= 0 or not select.select([self.r], [], [], left)[0]:
                return None
            chunk = os.read(self.r, 4096)
            if not chunk:
                return None
            self.buf += chunk

    def close(self) -> None:
        self.w.close()
        os.close(self.r)


def open_bus(iface: str, ids):
    return PipeBus(iface[5:], ids) if iface.startswith("pipe:") else SocketBus(iface, ids)


def state_path(iface: str, sender: int) -> str:
    return os.environ.get("SATMD_CAN_STATE") or os.path.join(
        tempfile.gettempdir(), f"satmd-can-{iface.replace('/', '_').replace(',', '_')}-sender{sender}.json")


class Counters:
    """The alive counter of each request frame, continued across runs of the tool."""

    def __init__(self, path: str | None):
        self.path = path
        self.next = {}
        try:
            with open(path) as fh:
                self.next = {k: int(v) % 16 for k, v in json.load(fh).items()}
        except (OSError, ValueError, TypeError, AttributeError):
            self.next = {}

    def take(self, name: str) -> int:
        c = self.next.get(name, random.randrange(16))
        self.next[name] = (c + 1) % 16
        return c

    def save(self) -> None:
        if not self.path:
            return
        try:
            with open(self.path, "w") as fh:
                json.dump(self.next, fh)
        except OSError:
            pass  # only a later run's first frame may then need its retry


_ENTRY_OPS = (0, 1)  # OP_CONFIG's GET and SET: their answer carries the entry's index


# ---- one request --------------------------------------------------------------------------

class Client:
    def __init__(self, bus, db: can_wire.Db, sender: int, timeout_s: float = 2.0,
                 counters: Counters | None = None):
        self.bus, self.db, self.sender, self.timeout_s = bus, db, sender, timeout_s
        self.counters = counters or Counters(None)
        self.last_token = None

    def _token(self) -> int:
        t = random.choice([t for t in range(16) if t != self.last_token])
        self.last_token = t
        return t

    def ask(self, name: str, first: int, second: int, value: float):
        """(answer Frame or None, [(index, old, new)], attempts) of one request frame."""
        ack_name = "CTRL_CONFIG_ACK" if name == "OP_CONFIG" else "CTRL_PARAM_ACK"
        t_end = time.monotonic() + self.timeout_s
        tokens, changes, attempt = set(), {}, 0
        while True:
            attempt += 1
            tok = self._token()
            tokens.add(tok)
            f = can_wire.Frame(name, self.counters.take(name), first, second, self.sender, tok,
                               float(value))
            self.bus.send(*can_wire.encode(self.db, f))
            t_try = t_end if attempt > 1 else min(t_end, time.monotonic() + RETRY_S)
            while (left := t_try - time.monotonic()) > 0:
                got = self.bus.recv(left)
                if got is None:
                    break
                a = can_wire.decode(self.db, *got)
                if a is None or a.sender != self.sender or a.token not in tokens:
                    continue
                if a.name == "CTRL_PARAM_CHANGE":
                    changes.setdefault(a.second, [None, None])[a.first & 1] = a.value
                elif a.name == ack_name and (a.second == second or (
                        name == "OP_CONFIG" and first not in _ENTRY_OPS)):
                    # (GET and SET answers echo the index: a late answer to an earlier
                    # request whose token came round again is not this one's)
                    return a, [(i, o, n) for i, (o, n) in changes.items()], attempt
            if attempt > 1 or time.monotonic() >= t_end:
                return None, [(i, o, n) for i, (o, n) in changes.items()], attempt


# ---- requests from the command line -------------------------------------------------------

def _entry_of(db, key: str):
    """(index, Entry or None): a key, an alias or a table index; unknown names go as
    index 255, which the controller refuses as unknown."""
    e = db.entry(key)
    if e is not None:
        return e.index, e
    if key.isdigit():
        i = int(key)
        if i > 254:
            raise CanConfigError(f"index {i} outside 0 .. 254")
        return i, next((x for x in db.entries if x.index == i), None)
    return can_wire.INDEX_NONE, None


def config_requests(db, op: str, items) -> list:
    """[(op, index, name, value)] of one `config` command line; CanConfigError on bad input."""
    reqs = opreq.config_requests(op, items, lambda k: _entry_of(db, k)[1],
                                 [e.key for e in db.entries])
    return [(o, _entry_of(db, k)[0] if k else can_wire.INDEX_NONE, k, v)
            for o, k, _, v in reqs]


def param_requests(db, items, check=False) -> list:
    """[(online id, key, value)] of `set --can KEY=VALUE ...`: online parameters only."""
    online = {k: i for i, k in db.online.items()}
    entries = [e for e in db.entries if e.key in online]
    known = {n for e in db.entries if e.key not in online for n in (e.key, e.alias) if n}
    return [(online[e.key], e.key, v) for e, v in opreq.set_requests(
        items, entries, known, check, " (the others: `satmd config --can IFACE set`)")]


# ---- answers ------------------------------------------------------------------------------

def _reason(db, result: str, op: str, name: str, e, value: float, a) -> str:
    """The refusal in words, from the result code and the DBC's parameter table."""
    if result == "unknown":
        n = len(db.entries)
        from ..params.paramtable import did_you_mean
        names = [k for x in db.entries for k in (x.key, x.alias) if k]
        return (f"unknown key '{name}'{did_you_mean(name, names)}" if not name.isdigit()
                else f"no entry {name}") + \
            f": the controller's table has entries 0 .. {n - 1} (`satmd config --can IFACE get` lists them)"
    if result == "range":
        if op == "rearm":
            return "nothing to re-arm: the fail-safe is not latched"
        bad = e if op == "set" else next((x for x in db.entries if a and x.index == a.second), None)
        if bad is None:
            return "the controller refused the value"
        if op == "set":
            return f"{bad.key}={value:g} outside {bad.range_text()}"
        return f"the staged configuration's {bad.key} is outside {bad.range_text()}"
    if result == "store":
        if op == "load" and a is not None and 0 <= a.value < len(opreq.STORES):
            return f"no valid stored block ({opreq.STORES[int(a.value)]})"
        return "the block could not be written" if op == "save" else "no store on this controller"
    return {"denied": "writes are disabled on this controller (satmd-ctrl --allow-writes ID; a "
                        "board built with SATMD_WRITER_ID)",
            "sender": "sender {s} is not the authorised writer of this controller",
            "superseded": "superseded by a newer request for the same parameter",
            "full": "the controller's request queue was full: try again",
            "bad-op": f"op {OPS.index(op) if op in OPS else op} unknown",
            "init": "the controller refused to re-initialise"}.get(result, result)


def answer_dict(db, sender: int, op: str, index: int, name: str, value: float, got) -> dict:
    a, changes, attempts = got
    e = next((x for x in db.entries if x.index == index), None)
    d = {"op": op, "key": e.key if e else name, "index": index, "sender": sender,
         "attempts": attempts, "answered": a is not None}
    if a is None:
        return d
    table = RESULTS if a.name == "CTRL_CONFIG_ACK" else PARAM_RESULTS
    d.update(result=table.get(a.first, str(a.first)), token=a.token)
    if e is not None:
        d.update(value=a.value, unit=e.unit, text=e.value_text(a.value))
    elif op not in ("get", "set"):
        d["pending"] = bool(a.value) if op != "load" else None
    d["reason"] = "" if d["result"] in DONE else \
        _reason(db, d["result"], op, name, e, value, a).replace("{s}", str(sender))
    d["changes"] = [{"key": next((x.key for x in db.entries if x.index == i), str(i)),
                     "old": o, "new": n} for i, o, n in changes]
    return d


def line(d: dict) -> str:
    if d.get("text") is not None and d["op"] in ("get", "set"):
        head = f"{d['key']} = {d['text']}"
    elif d["op"] in ("get", "set"):
        head = d["key"]
    else:
        head = opreq.DONE_TEXT.get(d["op"], d["op"]) if d["result"] in DONE else d["op"]
    for c in d.get("changes", []):
        head += f"  ({c['key']}: {c['old']:g} -> {c['new']:g})"
    if d["result"] in ("ok", "written") or (d["result"] == "pending" and d["op"] != "set"):
        return head + f"  [token {d['token']}]"
    if d["result"] == "pending":
        return head + f"  (staged: `satmd config --can IFACE reinit` applies it) [token {d['token']}]"
    return head + f"  [refused, {d['result']}: {d['reason']}] [token {d['token']}]"


# ---- commands -------------------------------------------------------------------------------

def client(iface: str, sender: int, db, timeout_s: float = 2.0) -> Client:
    """A Client on iface (the answers only) with this sender's alive counters continued."""
    ids = [db.ids[n] for n in ("CTRL_CONFIG_ACK", "CTRL_PARAM_ACK", "CTRL_PARAM_CHANGE")]
    return Client(open_bus(iface, ids), db, sender, timeout_s, Counters(state_path(iface, sender)))


def _run(args, reqs_of, name, fmt) -> int:
    try:
        sender = sender_id(getattr(args, "sender", None))
        db = can_wire.load_db()
        reqs = reqs_of(db)
    except (CanConfigError, can_wire.WireError, SenderError) as e:
        print(f"satmd: error: {args.command} --can {e}", file=sys.stderr)
        return 2
    if not args.can.startswith("pipe:"):
        from .. import live  # the live loop's namespace when it holds IFACE: re-runs inside it
        live.join_can(args.command, args.can)
    try:
        cl = client(args.can, sender, db, args.timeout)
    except OSError as e:
        print(f"satmd: error: {args.command} --can {args.can}: {e}", file=sys.stderr)
        return 1
    status = 0
    try:
        for op, second, key, value in reqs:
            first = OPS.index(op) if name == "OP_CONFIG" else 0
            index = second if name == "OP_CONFIG" else db.entry(key).index
            d = answer_dict(db, sender, op, index, key, value, cl.ask(name, first, second, value))
            if not d["answered"]:
                print(f"satmd {args.command} --can {args.can}: {op} {key}: no answer within "
                      f"{args.timeout:g} s (is the controller on {args.can}?)", file=sys.stderr)
                return 1
            print(json.dumps(d) if getattr(args, "json", False) else fmt(d), flush=True)
            if d["result"] not in DONE:
                status = 1
    finally:
        cl.counters.save()
        cl.bus.close()
    return status


def cmd_config(args) -> int:
    return _run(args, lambda db: config_requests(db, args.op, args.items), "OP_CONFIG", line)


def cmd_set(args) -> int:
    def reqs(db):
        return [("set", i, k, v) for i, k, v in param_requests(
            db, args.assignments, check=not getattr(args, "no_check", False))]
    return _run(args, reqs, "OP_PARAM", lambda d: "satmd set: " + line(d))


def extend(sub) -> None:
    """Give `config` and `set` their --can IFACE form (and --sender when the LCM side has
    none), keeping each one's LCM behaviour without --can. A parser built for one command
    (cli.make_parser) has only that one."""
    for name, fn in (("config", cmd_config), ("set", cmd_set)):
        p = sub.choices.get(name)
        if p is None:
            continue
        opts = p._option_string_actions
        p.add_argument("--can", metavar="IFACE", default=None,
                       help="over CAN (SocketCAN interface, e.g. vcan0) instead of LCM")
        if "--json" not in opts:
            p.add_argument("--json", action="store_true", help="with --can: one JSON object per answer")
        if "--sender" not in opts:
            p.add_argument("--sender", type=int, default=None,
                           help="this tool's sender id 1 .. 15 (default $SATMD_SENDER or 1)")
        lcm_fn = p.get_default("fn")
        p.set_defaults(fn=lambda args, fn=fn, lcm_fn=lcm_fn, name=name:
                       fn(_named(args, name)) if args.can else lcm_fn(args))


def _named(args, name):
    args.command = name
    return args
