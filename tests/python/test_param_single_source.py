"""One source for every controller parameter: the core's descriptor table.

The table is read from `satmd-ctrl --print-config --json` (satmd_tools.params.paramtable). For
every parameter in it, each other place that names the parameter must agree with it on
name, unit and range:

  * the satmd-ctrl command line: `--set KEY=V` (and `ALIAS=V`) is accepted for values at
    the range's ends (or just inside an open end) and refused, naming the key, just outside;
  * the emulator: `rig-emu params --json` has `controller.<key>` with the same unit and range;
  * LCM (online parameters): msgs/ctrl_params.lcm has a field <key> whose comment gives
    "[unit], min .. max", and a constant SET_<KEY> = 1 << online id; no other field or
    constant;
  * CAN: msgs/satmd.dbc's OP_PARAM and CTRL_PARAM_ACK value tables map online id -> key,
    the OP_PARAM comment gives "id key [unit] min .. max" for each, and CTRL_STATUS's law
    value table names the law enum's values.

Each check compares one place with the table, never two copies with each other, so an
edit to any one place alone fails its check. Checked by hand, one edit at a time, each
failing here and then reverted: in ctrl_params.lcm w_per_s's comment range 0 .. 1e6 ->
0 .. 1e5, and SET_CMD_OFF_V = 8 -> 16; in satmd.dbc the value table's 1 "w_per_s" -> 1 "w",
and the OP_PARAM comment's cmd_on_V range 0 .. 10 -> 0 .. 12; rig-emu params reporting
controller.cmd_failsafe_V's max as 12; the core table's cmd_on_V max 10 -> 12
(firmware/core/src/ctl_params.c: the CLI follows it, the emulator, LCM and DBC checks fail);
the JSON's cmd_on_V max 12 with the CLI unchanged (the CLI check fails).
"""

import json
import math
import os
import re
import subprocess

import pytest

from satmd_tools import binaries
from satmd_tools.params import paramtable

ROOT = binaries.ROOT
LCM = os.path.join(ROOT, "msgs", "ctrl_params.lcm")
DBC = os.path.join(ROOT, "msgs", "satmd.dbc")
CTRL_RATE_HZ = 500.0  # the rate the CLI checks rate-relative bounds at (the default)


def _table():
    try:
        return paramtable.params()
    except paramtable.TableError as e:
        pytest.fail(str(e))


TABLE = []
try:
    TABLE = paramtable.params()
except paramtable.TableError:
    pass  # test_table_is_readable says why; the parametrized tests then have no cases
ONLINE = sorted((p for p in TABLE if p.online), key=lambda p: p.online_id)
IDS = [p.key for p in TABLE]


def _num(text: str) -> float:
    return float(text)


def test_table_is_readable():
    t = _table()
    assert t and len({p.key for p in t}) == len(t)
    names = [n for p in t for n in p.names()]
    assert len(set(names)) == len(names), "a key or alias names two parameters"
    ids = sorted(p.online_id for p in t if p.online)
    assert ids == list(range(len(ids))), f"online ids {ids} are not 0..n-1"


# ---------------------------------------------------------------- satmd-ctrl --set

def _edge_values(p):
    """(accepted values, refused values) as the text given to --set."""
    if p.type == "enum":
        return list(p.values), ["no-such-" + p.key]
    integer = p.type in ("u8", "u32")
    ok, bad = [], []
    if p.min is not None:
        if p.min_exclusive:
            ok.append(p.min + (1 if integer else max(1e-3, abs(p.min) * 1e-3)))
            bad.append(p.min)
        else:
            ok.append(p.min)
            bad.append(p.min - (1 if integer else max(1e-3, abs(p.min) * 1e-3)))
    if p.max_rate_frac is not None:
        hi = p.max_rate_frac * CTRL_RATE_HZ
        ok.append(hi * 0.99)
        bad.append(hi)
    elif p.max is not None:
        ok.append(p.max)
        bad.append(p.max + (1 if integer else max(1e-3, abs(p.max) * 1e-3)))
    else:
        bad.append(math.inf)
    fmt = (lambda v: str(int(v))) if integer else (lambda v: repr(float(v)))
    return [fmt(v) for v in ok], [fmt(v) for v in bad]


def _ctrl(p, *args):
    """satmd-ctrl --print-config with args; the bounds relative to rate_hz held at values
    valid at the lowest rate, so a rate_hz edge does not trip them."""
    rate_lo = next((q.min for q in TABLE if q.key == "rate_hz"), CTRL_RATE_HZ)
    held = []
    for q in TABLE:
        if q.max_rate_frac is not None and q is not p:
            v = q.max_rate_frac * rate_lo / 2 if q.min_exclusive else q.min
            held += ["--set", f"{q.key}={v!r}"]
    return subprocess.run([binaries.satmd_ctrl_path(), "--print-config", *held, *args],
                          capture_output=True, text=True, timeout=30)


@pytest.mark.parametrize("p", TABLE, ids=IDS)
def test_cli_accepts_the_range_and_refuses_outside(p):
    ok, bad = _edge_values(p)
    for name in p.names():
        for v in ok:
            r = _ctrl(p, "--set", f"{name}={v}")
            assert r.returncode == 0, f"--set {name}={v} refused: {r.stderr.strip()}"
            assert f"\n{p.key}=" in "\n" + r.stdout, r.stdout
    for v in bad:
        r = _ctrl(p, "--set", f"{p.key}={v}")
        assert r.returncode != 0, f"--set {p.key}={v} accepted (range {p.range_text()})"
        assert p.key in r.stderr, f"the error does not name {p.key}: {r.stderr.strip()}"


# ---------------------------------------------------------------- rig-emu params

@pytest.fixture(scope="module")
def emu_params(rig_emu):
    out = subprocess.run([rig_emu, "params", "--json"], capture_output=True, text=True,
                         timeout=30, check=True).stdout
    doc = json.loads(out)
    entries = doc["params"] if isinstance(doc, dict) else doc
    by_key = {e["key"]: e for e in entries}
    if "controller.law" not in by_key:
        pytest.skip("rig-emu params has no controller.<key> names yet (controller.law "
                    "missing): the emulator still uses its own names")
    return by_key


def _unit(u):
    return "" if u in (None, "", "-") else u


@pytest.mark.parametrize("p", TABLE, ids=IDS)
def test_emulator_key_has_the_same_unit_and_range(emu_params, p):
    e = emu_params.get("controller." + p.key)
    assert e is not None, f"rig-emu params has no controller.{p.key}"
    assert _unit(e.get("unit")) == _unit(p.unit), (e, p)
    if p.type == "enum":
        assert list(e.get("choices") or e.get("values") or ()) == list(p.values), e
        return
    assert e.get("min") == p.min, (e, p)
    assert bool(e.get("min_exclusive", False)) == p.min_exclusive, (e, p)
    if p.max_rate_frac is not None:
        assert e.get("max_rate_frac") == p.max_rate_frac, (e, p)
    else:
        assert e.get("max") == p.max, (e, p)


# ---------------------------------------------------------------- LCM ctrl_params

def _lcm():
    """({field: (unit, lo, hi, comment)}, {const: value}) from msgs/ctrl_params.lcm."""
    fields, consts = {}, {}
    with open(LCM) as fh:
        for line in fh:
            m = re.match(r"\s*const\s+\w+\s+(\w+)\s*=\s*(-?\d+)\s*;", line)
            if m:
                consts[m.group(1)] = int(m.group(2))
                continue
            m = re.match(r"\s*\w+\s+(\w+)\s*;\s*//(.*)$", line)
            if m:
                c = m.group(2)
                u = re.search(r"\[([^\]]*)\]", c)
                r = re.search(r"(-?[\d.e+]+)\s*\.\.\s*(-?[\d.e+]+)", c)
                fields[m.group(1)] = (u.group(1) if u else None,
                                      _num(r.group(1)) if r else None,
                                      _num(r.group(2)) if r else None, c)
    return fields, consts


def _wire_range(p):
    return (0.0, float(len(p.values) - 1)) if p.type == "enum" else (p.min, p.max)


@pytest.mark.parametrize("p", ONLINE, ids=[p.key for p in ONLINE])
def test_lcm_field_and_mask(p):
    fields, consts = _lcm()
    assert p.key in fields, f"ctrl_params has no field {p.key}"
    unit, lo, hi, comment = fields[p.key]
    assert _unit(unit) == _unit(p.unit), f"{p.key}: unit [{unit}] in the comment, table {p.unit}"
    assert (lo, hi) == _wire_range(p), f"{p.key}: comment range {lo} .. {hi}: {comment}"
    if p.type == "enum":
        named = re.findall(r"(\d+) (\w+)", comment.split(":", 1)[-1])
        assert [(int(i), n) for i, n in named] == list(enumerate(p.values)), comment
    assert consts.get("SET_" + p.key.upper()) == 1 << p.online_id, \
        f"SET_{p.key.upper()} should be 1 << {p.online_id}"


def test_lcm_has_nothing_the_table_lacks():
    fields, consts = _lcm()
    keys = {p.key for p in ONLINE}
    assert set(fields) - {"utime", "request_id", "sender_id", "mask"} == keys
    assert set(consts) == {"SET_" + k.upper() for k in keys}


# ---------------------------------------------------------------- DBC

@pytest.fixture(scope="module")
def dbc():
    cantools = pytest.importorskip("cantools")
    return cantools.database.load_file(DBC)


def test_dbc_parameter_ids_name_the_keys(dbc):
    want = {p.online_id: p.key for p in ONLINE}
    assert want, "no online parameters in the table"
    for msg in ("OP_PARAM", "CTRL_PARAM_ACK"):
        sig = dbc.get_message_by_name(msg).get_signal_by_name("param")
        assert {int(k): str(v) for k, v in sig.choices.items()} == want, msg
    op = dbc.get_message_by_name("OP_PARAM").get_signal_by_name("param")
    assert (op.minimum, op.maximum) == (0, max(want)), "OP_PARAM param range"
    law = dbc.get_message_by_name("CTRL_STATUS").get_signal_by_name("law")
    laws = paramtable.enum_values("law")
    assert [str(law.choices[i]) for i in sorted(law.choices)] == list(laws)
    assert (law.minimum, law.maximum) == (0, len(laws) - 1)


def test_dbc_comment_gives_unit_and_range(dbc):
    comment = dbc.get_message_by_name("OP_PARAM").comment
    got = {int(i): (k, u, _num(lo), _num(hi)) for i, k, u, lo, hi in re.findall(
        r"(\d+) (\w+) \[([^\]]*)\] (-?[\d.e+]+) \.\. (-?[\d.e+]+)", comment)}
    want = {p.online_id: (p.key, p.unit, *_wire_range(p)) for p in ONLINE}
    got = {i: (k, _unit(u), lo, hi) for i, (k, u, lo, hi) in got.items()}
    want = {i: (k, _unit(u), lo, hi) for i, (k, u, lo, hi) in want.items()}
    assert got == want, comment
