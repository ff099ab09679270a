"""An operator's requests from the command line, for both buses: `./satmd config OP ...`
and `./satmd set KEY=VALUE ...` over LCM (lcm_config, lcm_set) and over CAN (can_config).

The parameter table's entries come from either side (paramtable.Param from satmd-ctrl,
can_wire.Entry from the DBC); what is read of one: key, alias, unit, values (enum names),
range_text(), and in_range(v) where it has one. Every error is one line naming the
assignment as written (key and value) and what is allowed. Standard library only (the
VM's guest runs the CAN side).
"""

from __future__ import annotations

import difflib

OPS = ("get", "set", "save", "load", "defaults", "reinit", "rearm")
# what a done operation did, as `config` prints it over either bus
DONE_TEXT = {"save": "save: the running configuration is stored",
             "rearm": "rearm: the law drives the damper again",
             "reinit": "reinit: the controller runs the staged configuration (1 s at the "
                       "fail-safe level)",
             "load": "load: the stored block is staged (`reinit` applies it)",
             "defaults": "defaults: the compiled-in defaults are staged (`reinit` applies them)"}
# the stored configuration block's states, as both buses' answers number them
STORES = ("ok", "empty", "size", "version", "layout", "crc", "range", "none")
FLT_MIN = 1.1754943508222875e-38  # the smallest normal float (satmd-ctrl --set refuses below)


class RequestError(ValueError):
    """Bad operator input: the message names the key, the value and what is allowed."""


def did_you_mean(name: str, pool) -> str:
    """" (did you mean 'w_per_s'?)" for a name close to one of pool, else ""."""
    if not name:
        return ""
    pool = list(pool)
    best = difflib.get_close_matches(name, pool, n=2, cutoff=0.6)
    if not best:
        best = [n for n in pool if name.lower() in n.lower()][:2]
    return f" (did you mean {' or '.join(repr(b) for b in best)}?)" if best else ""


def allowed(e) -> str:
    """What an entry takes, in words."""
    names = tuple(e.values or ())
    if names:
        return ", ".join(names) + f" (or 0 .. {len(names) - 1})"
    text = e.range_text()
    return f"{text} {e.unit}" if e.unit and not text.endswith(e.unit) else text


def split(a: str, need_value: bool = True):
    """'KEY=VALUE' -> (key, value text), both stripped; None when it is not that form."""
    key, eq, text = a.partition("=")
    key, text = key.strip(), text.strip()
    return None if not eq or not key or (need_value and not text) else (key, text)


def value(a: str, e, text: str, check: bool = False) -> float:
    """The number an assignment `a` (as written) sets: an enum's name or a number; with
    check, only what the entry's in_range takes (and no float the controller reads as 0)."""
    names = tuple(getattr(e, "values", None) or ())
    if names and text.lower() in names:
        return float(names.index(text.lower()))
    try:
        v = float(text)
    except ValueError:
        what = f"unknown value '{text}'" if names else f"'{text}' is not a number"
        raise RequestError(f"'{a}': {what}" + (f"; allowed: {allowed(e)}" if e else "")) from None
    if check:
        if v != 0.0 and abs(v) < FLT_MIN:  # the wire carries a float: it would arrive as 0
            raise RequestError(f"'{a}': {e.key}={text}: '{text}' is too small for a float "
                               f"(nonzero magnitude below {FLT_MIN:g}; write 0)")
        if hasattr(e, "in_range") and not e.in_range(v):  # NaN fails too
            raise RequestError(f"'{a}': {e.key}={text} outside {allowed(e)} "
                               f"(--no-check sends it anyway)")
    return v


def config_requests(op: str, items, entry_of, keys) -> list:
    """[(op, key, entry or None, value)] of one `config OP ITEMS...` command line.
    entry_of(name): the entry of a key or alias (None: unknown, the controller refuses it);
    keys: every key, what a bare `get` asks for."""
    if op not in OPS:
        raise RequestError(f"unknown operation '{op}'; one of {', '.join(OPS)}")
    if op == "get":
        return [("get", k, entry_of(k), 0.0) for k in (list(items) or list(keys))]
    if op == "set":
        if not items:
            raise RequestError("set: give KEY=VALUE, e.g. hp_corner_hz=2")
        out = []
        for a in items:
            kv = split(a, need_value=False)
            if kv is None:
                raise RequestError(f"set '{a}': expected KEY=VALUE")
            e = entry_of(kv[0])
            try:
                out.append(("set", kv[0], e, value(a, e, kv[1])))
            except RequestError as err:
                raise RequestError(f"set {err}") from None
        return out
    if items:
        raise RequestError(f"{op} takes no arguments (got {' '.join(items)})")
    return [(op, "", None, 0.0)]


def set_requests(items, online, known=(), check=False, others="") -> list:
    """[(entry, value)] of `set KEY=VALUE ...`: online entries only (by key or alias).
    known: the other names of the table (refused as not online; `others` says where they
    are changed); check: values outside the entry's range are refused here."""
    by_name = {n: e for e in online for n in (e.key, e.alias) if n}
    listed = ", ".join(e.key + (f" ({e.alias})" if e.alias else "") for e in online)
    out = []
    for a in items:
        kv = split(a)
        if kv is None:
            raise RequestError(f"'{a}': expected KEY=VALUE, e.g. w_per_s=115")
        key, text = kv
        if key not in by_name:
            if key in known:
                raise RequestError(f"'{a}': '{key}' is not an online parameter; allowed: "
                                   f"{listed}{others}")
            raise RequestError(f"'{a}': unknown key '{key}'{did_you_mean(key, by_name)}; "
                               f"allowed: {listed}")
        e = by_name[key]
        out.append((e, value(a, e, text, check)))
    if not out:
        raise RequestError("nothing to set: give KEY=VALUE, keys: " + listed)
    return out
