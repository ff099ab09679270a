"""What rig-emu says about its parameters and models, asked once per process.

    param_table()   key -> the `rig-emu params --json` entry (aliases map to the same entry)
    model_names()   the `rig-emu models --json` names
    check_value()   one value against a key's kind and range: None, or what is wrong
    resolved_params(model, params)   every parameter a run with these overrides uses
"""

from __future__ import annotations

import functools
import json
import math
import tempfile

from .. import binaries


@functools.lru_cache(maxsize=None)
def _params_json() -> tuple:
    return tuple(json.loads(binaries.rig_emu(["params", "--json"]).stdout))


@functools.lru_cache(maxsize=None)
def param_table() -> dict:
    table = {}
    for p in _params_json():
        table[p["key"]] = p
    for p in _params_json():
        if p.get("alias") and p["alias"] not in table:
            table[p["alias"]] = p
    return table


def canonical(key: str) -> str:
    return param_table()[key]["key"]


@functools.lru_cache(maxsize=None)
def _models_json() -> tuple:
    return tuple(json.loads(binaries.rig_emu(["models", "--json"]).stdout))


def model_names() -> tuple:
    return tuple(m["name"] for m in _models_json())


def is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def describe_range(p: dict) -> str:
    kind = p["kind"]
    if kind == "enum":
        return "one of " + ", ".join(f'"{c}"' for c in p["choices"])
    if kind in ("real", "integer"):
        lo, hi = p.get("min"), p.get("max")
        what = "an integer" if kind == "integer" else "a number"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        op = "<" if p.get("min_exclusive") else "<="
        unit = f" {p['unit']}" if p.get("unit") else ""
        return f"{what}, {lo_s} {op} value <= {hi_s}{unit}"
    return "a string"


def check_value(key: str, v) -> str | None:
    """None if rig-emu would take v for key, else what is wrong in a few words (the
    caller adds where, and describe_range says what is allowed)."""
    p = param_table()[key]
    kind = p["kind"]
    if kind == "enum":
        return None if isinstance(v, str) and v in p["choices"] else "not one of the choices"
    if kind in ("real", "integer"):
        if not is_number(v) or not math.isfinite(v):
            return "not a number"
        if kind == "integer" and float(v) != int(v):
            return "not an integer"
        lo, hi = p.get("min"), p.get("max")
        if lo is not None and (v < lo or (p.get("min_exclusive") and v == lo)):
            return "out of range"
        if hi is not None and v > hi:
            return "out of range"
        return None
    return None if isinstance(v, str) else "not a string"


@functools.lru_cache(maxsize=64)
def _resolved(model: str, sets: tuple) -> tuple:
    with tempfile.TemporaryDirectory(prefix="satmd-study-") as tmp:
        p = binaries.rig_emu(["run", *binaries.emu_args(model, sets),
                              "--set", "excitation.duration_s=0.001",
                              "--out", f"{tmp}/nominal", "--quiet"])
    lines = [ln for ln in p.stdout.splitlines() if ln.strip()]
    return tuple(sorted(json.loads(lines[-1])["params"].items()))


def resolved_params(model: str, params: dict) -> dict:
    """Every parameter of `model` with `params` overridden, as rig-emu resolves them (a
    1 ms run; its duration is put back to what the full run uses)."""
    sets = tuple(binaries.set_text(k, v) for k, v in sorted(params.items()))
    out = dict(_resolved(model, sets))
    dur_key = "excitation.duration_s"
    if dur_key in params:
        out[dur_key] = float(params[dur_key])
    else:
        out[dur_key] = _default_duration(model)
    return out


@functools.lru_cache(maxsize=None)
def _default_duration(model: str) -> float:
    for m in _models_json():
        if m["name"] == model and "excitation.duration_s" in m["overrides"]:
            return float(m["overrides"]["excitation.duration_s"])
    return float(param_table()["excitation.duration_s"]["default"])
