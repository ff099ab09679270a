"""The controller's parameter table, read from the program that holds it: `satmd-ctrl
--print-config --json` (or `rig-emu ctl-config --model fw-davbg --json`, the same table),
asked once and cached; the tools do not retype it (docs/parameters.md).

    params()          [Param, ...] in table order
    param(name)       the Param named by its key or its alias
    online()          the online parameters, by online id
    enum_values(key)  e.g. enum_values("law") -> ("passive", "dbg", "vbg", "davbg")
"""

from __future__ import annotations

import functools
import json
import math
import os
import subprocess
from dataclasses import dataclass

from .. import binaries


class TableError(RuntimeError):
    """The table cannot be read: the message says from where and why."""


@dataclass(frozen=True)
class Param:
    key: str
    alias: str | None
    unit: str
    type: str                 # "float" | "u8" | "u32" | "enum"
    values: tuple | None      # enum names, index = numeric value
    default: object
    min: float | None
    max: float | None
    min_exclusive: bool
    max_rate_frac: float | None   # upper bound = max_rate_frac * rate_hz, exclusive
    online: bool
    online_id: int | None
    help: str

    def names(self) -> tuple:
        return (self.key,) if not self.alias else (self.key, self.alias)

    def in_range(self, v: float, rate_hz: float | None = None) -> bool:
        """Does the controller accept v? (NaN never; a rate-relative bound needs rate_hz.)"""
        if self.type == "enum":
            return float(v).is_integer() and 0 <= v < len(self.values)
        if not math.isfinite(v):
            return False
        if self.min is not None and (v <= self.min if self.min_exclusive else v < self.min):
            return False
        if self.max_rate_frac is not None:
            return rate_hz is None or v < self.max_rate_frac * rate_hz
        return self.max is None or v <= self.max

    def range_text(self) -> str:
        if self.type == "enum":
            return "|".join(self.values)
        lo = "" if self.min is None else f"{'> ' if self.min_exclusive else ''}{self.min:g}"
        if self.max_rate_frac is not None:
            hi = f"< {self.max_rate_frac:g} rate_hz"
        else:
            hi = "" if self.max is None else f"{self.max:g}"
        return f"{lo} .. {hi}".strip()


def _param(d: dict) -> Param:
    vals = d.get("values")
    return Param(key=d["key"], alias=d.get("alias") or None, unit=d.get("unit") or "-",
                 type=d["type"], values=tuple(vals) if vals else None,
                 default=d.get("default"), min=d.get("min"), max=d.get("max"),
                 min_exclusive=bool(d.get("min_exclusive")),
                 max_rate_frac=d.get("max_rate_frac"), online=bool(d.get("online")),
                 online_id=d.get("online_id"), help=d.get("help") or "")


def _sources() -> list:
    return [[binaries.satmd_ctrl_path(), "--print-config", "--json"],
            [binaries.rig_emu_path(), "ctl-config", "--model", "fw-davbg", "--json"]]


def parse(text: str, source: str = "the parameter table") -> list:
    """[Param] from the JSON object `--print-config --json` prints."""
    try:
        doc = json.loads(text)
        return [_param(d) for d in doc["params"]]
    except (ValueError, KeyError, TypeError) as e:
        raise TableError(f"{source}: not the parameter table's JSON ({e})") from None


@functools.lru_cache(maxsize=None)
def _load(sources: tuple) -> tuple:
    why = []
    for argv in sources:
        if not os.access(argv[0], os.X_OK):
            why.append(f"'{argv[0]}' not found")
            continue
        try:
            p = subprocess.run(list(argv), capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired) as e:
            why.append(f"'{' '.join(argv)}': {e}")
            continue
        if p.returncode != 0:
            lines = [ln.strip() for ln in p.stderr.splitlines() if ln.strip()]
            err = next((ln for ln in lines if "error:" in ln),
                       lines[0] if lines else f"exit status {p.returncode}")
            why.append(f"'{' '.join(argv)}': {err}")
            continue
        return tuple(parse(p.stdout, " ".join(argv)))
    raise TableError("cannot read the controller's parameter table: " + "; ".join(why) +
                     " (run `make build`, or set SATMD_CTRL / SATMD_BUILD)")


def params() -> list:
    return list(_load(tuple(tuple(a) for a in _sources())))


def param(name: str) -> Param:
    for p in params():
        if name in p.names():
            return p
    raise KeyError(name)


def online() -> list:
    return sorted((p for p in params() if p.online), key=lambda p: p.online_id)


def enum_values(key: str) -> tuple:
    return param(key).values


def did_you_mean(name: str, names=None) -> str:
    """" (did you mean 'w_per_s'?)" for a key close to one of the table's keys or aliases
    (names: those to choose from), else ""."""
    from .opreq import did_you_mean as near
    try:
        return near(name, names if names is not None else [n for p in params() for n in p.names()])
    except TableError:
        return ""
