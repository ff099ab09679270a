"""The operator frames of msgs/satmd.dbc in Python: OP_PARAM, OP_CONFIG and the
controller's answers CTRL_PARAM_ACK, CTRL_CONFIG_ACK, CTRL_PARAM_CHANGE.

Standard library only (no numpy, no cantools), so `./satmd config --can` runs where only
python3 is (the VM guest). The identifiers, the E2E Data ID bases, the value tables and
the parameter table (OP_CONFIG's comment: index, key, alias, unit, range) are read from
the DBC; the layout of the five frames is the one the C codec packs
(firmware/wire/src/can_codec.c; tests/python/test_can_config_frames.py checks both
against cantools):

    byte 0   E2E Profile 2 CRC-8 (poly 0x2F) over bytes 1..7 then the Data ID
    byte 1   bits 0..3 alive counter, bits 4..7 op / result / part (OP_PARAM: 0)
    byte 2   param (online id) / index (table index)
    byte 3   bits 0..3 sender id, bits 4..7 token
    4..7     value, IEEE-754 float, little-endian
"""

from __future__ import annotations

import os
import re
import struct
from dataclasses import dataclass, field

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NAMES = ("OP_PARAM", "CTRL_PARAM_ACK", "OP_CONFIG", "CTRL_CONFIG_ACK", "CTRL_PARAM_CHANGE")
FIRST = {"OP_PARAM": None, "CTRL_PARAM_ACK": "result", "OP_CONFIG": "op",
         "CTRL_CONFIG_ACK": "result", "CTRL_PARAM_CHANGE": "part"}
SECOND = {"OP_PARAM": "param", "CTRL_PARAM_ACK": "param"}  # else "index"
INDEX_NONE = 255


class WireError(ValueError):
    """A DBC that lacks what the operator frames need, or a frame that is not one."""


def dbc_path() -> str:
    return os.environ.get("SATMD_DBC") or os.path.join(ROOT, "msgs", "satmd.dbc")


def crc8_p2(data: bytes, data_id: int) -> int:
    """E2E Profile 2 CRC of an 8-byte payload: CRC-8/AUTOSAR of data[1:] + Data ID."""
    crc = 0xFF
    for b in bytes(data[1:]) + bytes([data_id & 0xFF]):
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x2F) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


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
    ids: dict = field(default_factory=dict)        # name -> identifier
    data_ids: dict = field(default_factory=dict)   # name -> E2E Data ID base
    tables: dict = field(default_factory=dict)     # (name, signal) -> {raw: text}
    entries: list = field(default_factory=list)    # [Entry] in table order
    online: dict = field(default_factory=dict)     # online id -> key

    def name_of(self, can_id: int):
        return next((n for n, i in self.ids.items() if i == can_id), None)

    def entry(self, name: str):
        """The Entry named by key or alias (None when the table has none)."""
        return next((e for e in self.entries if name in (e.key, e.alias)), None)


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


def load_db(path: str | None = None) -> Db:
    """The operator frames' part of the DBC at path (default msgs/satmd.dbc, $SATMD_DBC)."""
    path = path or dbc_path()
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as e:
        raise WireError(f"cannot read the CAN database {path}: {e.strerror} "
                        "(set SATMD_DBC to msgs/satmd.dbc)") from None
    db = Db()
    by_num = {}
    for num, name in re.findall(r"^BO_ (\d+) (\w+):", text, re.M):
        by_num[num] = name
        db.ids[name] = int(num)
    for num, base in re.findall(r'^BA_ "E2EDataIDBase" BO_ (\d+) (\d+);', text, re.M):
        db.data_ids[by_num.get(num, num)] = int(base)
    for num, sig, body in re.findall(r"^VAL_ (\d+) (\w+) (.*?) ;$", text, re.M):
        db.tables[(by_num.get(num, num), sig)] = {int(k): v for k, v in
                                                  re.findall(r'(-?\d+) "([^"]*)"', body)}
    missing = [n for n in NAMES if n not in db.ids or n not in db.data_ids]
    if missing:
        raise WireError(f"{path}: no {', '.join(missing)} (identifier and E2EDataIDBase)")
    m = re.search(r'^CM_ BO_ %d "([^"]*)";' % db.ids["OP_CONFIG"], text, re.M)
    db.entries = _entries(m.group(1) if m else "")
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


def encode(db: Db, f: Frame) -> tuple:
    """(identifier, 8 payload bytes) of f, E2E protected."""
    if f.name not in NAMES:
        raise WireError(f"not an operator frame: {f.name}")
    for what, v, hi in (("counter", f.counter, 15), ("op/result/part", f.first, 15),
                        ("param/index", f.second, 255), ("sender", f.sender, 15),
                        ("token", f.token, 15)):
        if not 0 <= int(v) <= hi:
            raise WireError(f"{f.name} {what}={v} outside 0 .. {hi}")
    d = bytearray(8)
    d[1] = (f.counter & 0xF) | ((f.first & 0xF) << 4)
    d[2] = f.second
    d[3] = (f.sender & 0xF) | ((f.token & 0xF) << 4)
    d[4:8] = struct.pack("<f", f.value)
    d[0] = crc8_p2(d, db.data_ids[f.name] + f.counter)
    return db.ids[f.name], bytes(d)


def decode(db: Db, can_id: int, data: bytes):
    """The Frame of (can_id, data) when it is a valid operator frame, else None."""
    name = db.name_of(can_id)
    if name not in NAMES or len(data) != 8:
        return None
    counter = data[1] & 0xF
    if crc8_p2(data, db.data_ids[name] + counter) != data[0]:
        return None
    return Frame(name, counter, data[1] >> 4, data[2], data[3] & 0xF, data[3] >> 4,
                 struct.unpack("<f", bytes(data[4:8]))[0])
