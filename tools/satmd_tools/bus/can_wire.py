"""msgs/satmd.dbc read in Python: every message and signal, the E2E Profile 2 protection,
and the codec of the operator frames and the controller's answers.

The DBC is the wire's one description: `load_db` reads identifiers, DLC, E2E Data ID bases,
cycle times, every signal's place, scale, range and value table, and the parameter table
of OP_CONFIG's comment; frames are packed and unpacked by those signals (`Db.pack`,
`Db.unpack`). The C codec's tables are generated from the same reading (gen_wire). Standard
library only, so `./satmd config --can` runs where only python3 is (the VM guest).
"""

from __future__ import annotations

import os
import re
import struct
from dataclasses import dataclass, field

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
NAMES = ("OP_PARAM", "CTRL_PARAM_ACK", "OP_CONFIG", "CTRL_CONFIG_ACK", "CTRL_PARAM_CHANGE")
# the Frame fields of the operator frames: first = op / result / part (byte 1, bits 4..7),
# second = param / index (byte 2)
FIRST = {"OP_PARAM": None, "CTRL_PARAM_ACK": "result", "OP_CONFIG": "op",
         "CTRL_CONFIG_ACK": "result", "CTRL_PARAM_CHANGE": "part"}
SECOND = {"OP_PARAM": "param", "CTRL_PARAM_ACK": "param"}  # else "index"
INDEX_NONE = 255
E2E = ("CRC", "Counter")  # byte 0, byte 1 bits 0..3 of every frame


class WireError(ValueError):
    """A DBC that lacks what the wire needs, or a frame that is not one."""


def dbc_path() -> str:
    return os.environ.get("SATMD_DBC") or os.path.join(ROOT, "msgs", "satmd.dbc")


def _crc8_table() -> bytes:
    """CRC-8/AUTOSAR (polynomial 0x2F) of every byte value, so that a frame's CRC is 8 table
    lookups instead of 72 bit steps of Python (the dashboard's bridge checks every status
    frame, 20 a second on the VM's emulated CPU)."""
    t = []
    for b in range(256):
        c = b
        for _ in range(8):
            c = ((c << 1) ^ 0x2F) & 0xFF if c & 0x80 else (c << 1) & 0xFF
        t.append(c)
    return bytes(t)


_CRC8 = _crc8_table()


def crc8_p2(data: bytes, data_id: int) -> int:
    """E2E Profile 2 CRC of an 8-byte payload: CRC-8/AUTOSAR of data[1:] + Data ID."""
    crc = 0xFF
    for b in bytes(data[1:]) + bytes([data_id & 0xFF]):
        crc = _CRC8[crc ^ b]
    return crc ^ 0xFF


@dataclass(frozen=True)
class Signal:
    """One SG_ line: little-endian (the DBC has no other), start bit and length in bits."""
    name: str
    start: int
    length: int
    signed: bool
    scale: float
    offset: float
    minimum: float
    maximum: float
    unit: str
    mux: int | None = None     # multiplexed: the multiplexer value that selects it
    is_mux: bool = False       # the multiplexer itself
    is_float: bool = False     # SIG_VALTYPE_ 1: IEEE-754 single
    comment: str = ""
    choices: dict = field(default_factory=dict)   # raw -> text (VAL_)

    @property
    def mask(self) -> int:
        return (1 << self.length) - 1


@dataclass
class Message:
    name: str
    id: int
    dlc: int
    sender: str
    signals: list = field(default_factory=list)   # [Signal] in DBC order
    data_id_base: int = 0
    cycle_ms: int = 0
    comment: str = ""

    def signal(self, name: str) -> Signal:
        s = next((s for s in self.signals if s.name == name), None)
        if s is None:
            raise WireError(f"{self.name} has no signal {name}")
        return s


@dataclass(frozen=True)
class Entry:
    """One entry of the controller's parameter table as OP_CONFIG's comment gives it."""
    index: int
    key: str
    alias: str | None
    unit: str        # "" when none
    range: str       # e.g. "0 .. 1e+06", "> 0 .. < 0.1 rate_hz", "0 .. 4"
    values: tuple    # enum names (index = value), () otherwise

    def value_text(self, v: float) -> str:
        if self.values and float(v).is_integer() and 0 <= v < len(self.values):
            return self.values[int(v)]
        return f"{v:g}{(' ' + self.unit) if self.unit else ''}"

    def range_text(self) -> str:
        if self.values:
            return ", ".join(self.values) + f" (or 0 .. {len(self.values) - 1})"
        return self.range + (f" {self.unit}" if self.unit else "")


@dataclass
class Db:
    messages: dict = field(default_factory=dict)   # name -> Message, in DBC order
    ids: dict = field(default_factory=dict)        # name -> identifier
    data_ids: dict = field(default_factory=dict)   # name -> E2E Data ID base
    tables: dict = field(default_factory=dict)     # (name, signal) -> {raw: text}
    entries: list = field(default_factory=list)    # [Entry] in table order
    online: dict = field(default_factory=dict)     # online id -> key
    comment: str = ""                              # the database's own comment

    def name_of(self, can_id: int):
        return next((n for n, i in self.ids.items() if i == can_id), None)

    def entry(self, name: str):
        """The Entry named by key or alias (None when the table has none)."""
        return next((e for e in self.entries if name in (e.key, e.alias)), None)

    def pack(self, name: str, counter: int, raw: dict) -> bytes:
        """The payload of message name: raw (unscaled integer; float for a float signal)
        values by signal name, missing ones 0, then the alive counter and the E2E CRC. A
        value that does not fit its signal's bits is a WireError naming it."""
        m = self.messages[name]
        bits = 0
        for s in m.signals:
            if s.name in E2E:
                continue
            v = raw.get(s.name, 0)
            if s.is_float:
                v = struct.unpack("<I", struct.pack("<f", v))[0]
            else:
                lo, hi = (-(1 << (s.length - 1)), (1 << (s.length - 1)) - 1) if s.signed \
                    else (0, s.mask)
                if not isinstance(v, int) or not lo <= v <= hi:
                    raise WireError(f"{name} {s.name}={v} outside {lo} .. {hi}")
            bits |= (v & s.mask) << s.start
        counter_sig = m.signal("Counter")
        bits |= (counter & counter_sig.mask) << counter_sig.start
        d = bytearray(bits.to_bytes(m.dlc, "little"))
        d[0] = crc8_p2(d, m.data_id_base + (counter & counter_sig.mask))
        return bytes(d)

    def unpack(self, name: str, data: bytes):
        """(counter, {signal: raw}) of a payload of message name, or None when its length
        or E2E CRC is wrong. A multiplexed signal is there only when selected."""
        m = self.messages[name]
        if len(data) != m.dlc:
            return None
        bits = int.from_bytes(bytes(data), "little")
        raw = {}
        for s in m.signals:
            v = (bits >> s.start) & s.mask
            if s.is_float:
                v = struct.unpack("<f", struct.pack("<I", v))[0]
            elif s.signed and v >> (s.length - 1):
                v -= 1 << s.length
            raw[s.name] = v
        selector = next((s.name for s in m.signals if s.is_mux), None)
        for s in m.signals:
            if s.mux is not None and s.mux != raw[selector]:
                del raw[s.name]
        counter = raw.pop("Counter")
        if crc8_p2(data, m.data_id_base + counter) != raw.pop("CRC"):
            return None
        return counter, raw


_BO = re.compile(r"^BO_ (\d+) (\w+) *: *(\d+) (\w+)", re.M)
_SG = re.compile(r'^ SG_ (\w+) (?:(M|m\d+) )?: (\d+)\|(\d+)@([01])([+-]) \(([^,]+),([^)]+)\) '
                 r'\[([^|]+)\|([^\]]+)\] "([^"]*)"')
_ENTRY = re.compile(r"(\d+) (\w+)(?: \(alias (\w+)\))? \[([^\]]*)\] ([^;]*)")


def _entries(comment: str) -> list:
    body = comment.split("range:", 1)[1].rstrip(". ") if "range:" in comment else ""
    out = []
    for seg in body.split("; "):
        m = _ENTRY.fullmatch(seg.strip())
        if not m:
            raise WireError(f"OP_CONFIG comment: cannot read entry '{seg[:60]}'")
        idx, key, alias, unit, rng = m.groups()
        enum = re.fullmatch(r"0 \.\. \d+ \((.*)\)", rng)
        values = tuple(v.split(" ", 1)[1] for v in enum.group(1).split(", ")) if enum else ()
        out.append(Entry(int(idx), key, alias, "" if unit == "-" else unit,
                         rng.split(" (")[0] if enum else rng, values))
    return out


def _messages(path: str, text: str) -> dict:
    """Every BO_ with its SG_ lines, in file order."""
    out, cur = {}, None
    for ln in text.splitlines():
        b = _BO.match(ln)
        if b:
            num, name, dlc, sender = b.groups()
            cur = out[name] = Message(name, int(num), int(dlc), sender)
            continue
        if not ln.startswith(" SG_ "):
            cur = None if ln.strip() == "" else cur
            continue
        s = _SG.match(ln)
        if s is None or cur is None:
            raise WireError(f"{path}: cannot read signal line '{ln.strip()[:70]}'")
        name, mux, start, length, order, sign, scale, offset, lo, hi, unit = s.groups()
        if order != "1":
            raise WireError(f"{path}: {cur.name}.{name} is big-endian; the wire is little-endian")
        cur.signals.append(Signal(name, int(start), int(length), sign == "-", float(scale),
                                  float(offset), float(lo), float(hi), unit,
                                  int(mux[1:]) if mux and mux != "M" else None, mux == "M"))
    return out


def load_db(path: str | None = None) -> Db:
    """The DBC at path (default msgs/satmd.dbc, $SATMD_DBC)."""
    path = path or dbc_path()
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as e:
        raise WireError(f"cannot read the CAN database {path}: {e.strerror} "
                        "(set SATMD_DBC to msgs/satmd.dbc)") from None
    db = Db(messages=_messages(path, text))
    by_num = {str(m.id): m for m in db.messages.values()}
    db.ids = {n: m.id for n, m in db.messages.items()}
    for num, base in re.findall(r'^BA_ "E2EDataIDBase" BO_ (\d+) (\d+);', text, re.M):
        db.data_ids[by_num[num].name if num in by_num else num] = int(base)
    cycles = dict(re.findall(r'^BA_ "GenMsgCycleTime" BO_ (\d+) (\d+);', text, re.M))
    floats = set(re.findall(r"^SIG_VALTYPE_ (\d+) (\w+) *: *1;", text, re.M))
    bo_comments = dict(re.findall(r'^CM_ BO_ (\d+) "([^"]*)";', text, re.M))
    comments = {(num, sig): c for num, sig, c in
                re.findall(r'^CM_ SG_ (\d+) (\w+) "([^"]*)";', text, re.M)}
    for num, sig, body in re.findall(r"^VAL_ (\d+) (\w+) (.*?) ;$", text, re.M):
        db.tables[(by_num[num].name if num in by_num else num, sig)] = {
            int(k): v for k, v in re.findall(r'(-?\d+) "([^"]*)"', body)}
    for m in db.messages.values():
        num = str(m.id)
        m.data_id_base = db.data_ids.get(m.name, 0)
        m.cycle_ms = int(cycles.get(num, 0))
        m.comment = bo_comments.get(num, "")
        m.signals = [Signal(**{**s.__dict__, "is_float": (num, s.name) in floats,
                               "comment": comments.get((num, s.name), ""),
                               "choices": db.tables.get((m.name, s.name), {})})
                     for s in m.signals]
    c = re.search(r'^CM_ "([^"]*)";', text, re.M)
    db.comment = c.group(1) if c else ""
    missing = [n for n in NAMES if n not in db.ids or n not in db.data_ids]
    if missing:
        raise WireError(f"{path}: no {', '.join(missing)} (identifier and E2EDataIDBase)")
    db.entries = _entries(db.messages["OP_CONFIG"].comment)
    if not db.entries:
        raise WireError(f"{path}: OP_CONFIG's comment lists no parameter table")
    db.online = dict(db.tables.get(("OP_PARAM", "param"), {}))
    return db


@dataclass
class Frame:
    """One operator frame, decoded: name, alive counter, the fields, the value."""
    name: str
    counter: int = 0
    first: int = 0      # op / result / part (0 for OP_PARAM)
    second: int = 0     # param / index
    sender: int = 0
    token: int = 0
    value: float = 0.0


def _signals(name: str) -> tuple:
    return FIRST[name], SECOND.get(name, "index")


def encode(db: Db, f: Frame) -> tuple:
    """(identifier, 8 payload bytes) of f, E2E protected."""
    if f.name not in NAMES:
        raise WireError(f"not an operator frame: {f.name}")
    first, second = _signals(f.name)
    m = db.messages[f.name]
    for what, v, sig in (("counter", f.counter, "Counter"), ("op/result/part", f.first, first),
                         ("param/index", f.second, second), ("sender", f.sender, "sender"),
                         ("token", f.token, "token")):
        hi = m.signal(sig).mask if sig else 0
        if not 0 <= int(v) <= hi:
            raise WireError(f"{f.name} {what}={v} outside 0 .. {hi}")
    raw = {"sender": f.sender, "token": f.token, "value": f.value, second: f.second}
    if first:
        raw[first] = f.first
    return m.id, db.pack(f.name, f.counter, raw)


def decode(db: Db, can_id: int, data: bytes):
    """The Frame of (can_id, data) when it is a valid operator frame, else None."""
    name = db.name_of(can_id)
    if name not in NAMES:
        return None
    got = db.unpack(name, data)
    if got is None:
        return None
    counter, raw = got
    first, second = _signals(name)
    return Frame(name, counter, raw[first] if first else 0, raw[second], raw["sender"],
                 raw["token"], raw["value"])
