"""The configuration frames of msgs/satmd.dbc (OP_CONFIG, CTRL_CONFIG_ACK, CTRL_PARAM_CHANGE,
the requester byte of OP_PARAM / CTRL_PARAM_ACK, the new CTRL_COUNTERS indices):

* the DBC's value tables and OP_CONFIG's entry list are the controller's parameter table
  (satmd-ctrl --print-config --json), key, alias, unit and range, entry by entry;
* the C codec (firmware/wire), the tools' codec (satmd_tools.bus.can_wire) and cantools on the
  DBC give the same bytes and the same fields for random frames of all five messages;
* the result and op value tables are the configuration server's codes.
"""

import ctypes
import os
import random
import zlib

import pytest

from can_codec_lib import COUNTER_NAMES, DBC, LIB, MSG_NAMES, OK, c_decode, c_encode, c_values, f32, load

cantools = pytest.importorskip("cantools")
from cantools.autosar import end_to_end as e2e  # noqa: E402
from satmd_tools.live import can_config, lcm_config  # noqa: E402
from satmd_tools.bus import can_wire  # noqa: E402
from satmd_tools.params import paramtable  # noqa: E402

OPERATOR = ["OP_PARAM", "CTRL_PARAM_ACK", "OP_CONFIG", "CTRL_CONFIG_ACK", "CTRL_PARAM_CHANGE"]


@pytest.fixture(scope="module")
def lib():
    if not os.path.exists(LIB):
        pytest.fail(f"codec shared library not built: {LIB} (make build)")
    return load(LIB)


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(DBC)


@pytest.fixture(scope="module")
def wire():
    return can_wire.load_db(DBC)


@pytest.fixture(scope="module")
def table():
    try:
        return paramtable.params()
    except paramtable.TableError as e:
        pytest.fail(str(e))


def _range(p):
    if p.type == "enum":
        return f"0 .. {len(p.values) - 1}"
    return p.range_text()


def _dbc_text(table):
    """What msgs/satmd.dbc must say about the table: OP_CONFIG's entry list, the VAL_ body."""
    segs = []
    for i, p in enumerate(table):
        r = (f"0 .. {len(p.values) - 1} (" + ", ".join(f"{j} {v}" for j, v in enumerate(p.values))
             + ")") if p.type == "enum" else p.range_text()
        alias = f" (alias {p.alias})" if p.alias else ""
        segs.append(f"{i} {p.key}{alias} [{p.unit or '-'}] {r}")
    return "; ".join(segs), " ".join(f'{i} "{p.key}"' for i, p in enumerate(table))


def test_entry_list_is_the_parameter_table(wire, table):
    got = [(e.index, e.key, e.alias, e.unit, e.range, e.values) for e in wire.entries]
    want = [(i, p.key, p.alias, "" if p.unit in ("", "-") else p.unit, _range(p), p.values or ())
            for i, p in enumerate(table)]
    comment, vals = _dbc_text(table)
    assert got == want, ("the table changed: in msgs/satmd.dbc put after 'Entries, index key "
                         f"(alias) [unit] range: ' of OP_CONFIG's comment:\n{comment}.\nand as "
                         f"the index value tables of 784, 785, 786 (and OP_CONFIG index's "
                         f"maximum {len(table) - 1}):\n{vals}")


def test_value_tables_name_every_index(db, table):
    keys = {i: p.key for i, p in enumerate(table)}
    for name in ("OP_CONFIG", "CTRL_CONFIG_ACK", "CTRL_PARAM_CHANGE"):
        sig = db.get_message_by_name(name).get_signal_by_name("index")
        choices = {int(k): str(v) for k, v in sig.choices.items()}
        assert {k: v for k, v in choices.items() if k != 255} == keys, name
    assert str(db.get_message_by_name("CTRL_CONFIG_ACK").get_signal_by_name("index").choices[255]) == "NONE"
    op_index = db.get_message_by_name("OP_CONFIG").get_signal_by_name("index")
    assert (op_index.minimum, op_index.maximum) == (0, len(table) - 1)


def test_op_and_result_codes_are_the_servers(db):
    op = db.get_message_by_name("OP_CONFIG").get_signal_by_name("op")
    # the configuration server's ops 0 .. 6 (LCM may have more of its own after them)
    assert [str(op.choices[i]) for i in sorted(op.choices)] == [o.upper() for o in lcm_config.OPS[:7]]
    assert can_config.OPS == tuple(lcm_config.OPS[:7])
    res = db.get_message_by_name("CTRL_CONFIG_ACK").get_signal_by_name("result")
    names = {int(k): str(v) for k, v in res.choices.items()}
    # 0 .. 7 as ctrl_config_ack (LCM) names them, then the refusals of both answers
    assert [names[i] for i in range(10)] == [r.upper().replace("-", "_") for r in lcm_config.RESULTS[:10]]
    assert (names[8], names[9], names[11]) == ("DENIED", "SENDER", "FULL")
    pres = db.get_message_by_name("CTRL_PARAM_ACK").get_signal_by_name("result")
    assert {int(k): str(v) for k, v in pres.choices.items()} == {
        0: "ACCEPTED", 2: "RANGE", 3: "UNKNOWN", 8: "DENIED", 9: "SENDER", 10: "SUPERSEDED",
        11: "FULL"}


def test_event_frames_have_their_own_data_ids(db):
    bases = [m.dbc.attributes["E2EDataIDBase"].value for m in db.messages]
    assert len(set(bases)) == len(bases)
    for name in OPERATOR:
        m = db.get_message_by_name(name)
        assert m.send_type == "Event" and not m.cycle_time, name
        for s in ("sender", "token"):
            sig = m.get_signal_by_name(s)
            assert sig.start == (24 if s == "sender" else 28) and sig.length == 4, (name, s)


def test_counter_names_in_codec_and_dbc_order(lib, db):
    mux = db.get_message_by_name("CTRL_COUNTERS")
    by_index = {s.multiplexer_ids[0]: s.name for s in mux.signals if s.multiplexer_ids}
    assert [by_index[i] for i in range(len(by_index))] == COUNTER_NAMES
    assert [lib.canc_counter_name(i).decode() for i in range(len(COUNTER_NAMES))] == COUNTER_NAMES
    for name in COUNTER_NAMES[18:]:
        assert mux.get_signal_by_name(name).comment, name


def _fields(name, rng):
    first = {"OP_PARAM": 0, "CTRL_PARAM_ACK": rng.choice([0, 2, 3, 8, 9, 10, 11]),
             "OP_CONFIG": rng.randrange(7), "CTRL_CONFIG_ACK": rng.randrange(12),
             "CTRL_PARAM_CHANGE": rng.randrange(2)}[name]
    second = rng.randrange(6) if name == "OP_PARAM" else rng.randrange(43)
    return first, second, rng.randrange(16), rng.randrange(16), f32(rng.uniform(-1e6, 1e6))


def _sig_names(name):
    return (can_wire.FIRST[name], can_wire.SECOND.get(name, "index"))


@pytest.mark.parametrize("name", OPERATOR)
def test_three_codecs_agree(lib, db, wire, name):
    rng = random.Random(zlib.crc32(name.encode()))
    idx = MSG_NAMES.index(name)
    dbm = db.get_message_by_name(name)
    first_sig, second_sig = _sig_names(name)
    for trial in range(300):
        counter = trial % 16
        first, second, sender, token, value = _fields(name, rng)
        f = can_wire.Frame(name, counter, first, second, sender, token, value)
        can_id, payload = can_wire.encode(wire, f)
        assert can_id == dbm.frame_id
        vals = {second_sig: second, "sender": sender, "token": token, "value": value}
        if first_sig:
            vals[first_sig] = first
        st, cf = c_encode(lib, idx, counter, vals)
        assert st == OK and bytes(cf.data) == payload, (name, vals)
        assert e2e.check_profile2_crc(payload, dbm.dbc.attributes["E2EDataIDBase"].value + counter)
        dec = dbm.decode(payload, decode_choices=False)
        assert dec["Counter"] == counter
        assert {k: dec[k] for k in vals} == vals
        st, m = c_decode(lib, payload, can_id)
        assert st == OK and c_values(m) == vals
        assert can_wire.decode(wire, can_id, payload) == f
    # a flipped bit anywhere: the tools' codec refuses the frame like the C codec
    for byte in range(8):
        bad = bytearray(payload)
        bad[byte] ^= 0x10
        assert can_wire.decode(wire, can_id, bytes(bad)) is None
        assert c_decode(lib, bytes(bad), can_id)[0] != OK


def test_tools_codec_refuses_fields_outside_the_wire(wire):
    for kw, what in (({"sender": 16}, "sender=16"), ({"token": -1}, "token=-1"),
                     ({"second": 256}, "param/index=256"), ({"first": 16}, "op/result/part=16")):
        with pytest.raises(can_wire.WireError, match=what):
            can_wire.encode(wire, can_wire.Frame("OP_CONFIG", **kw))


def test_requester_byte_layout(lib):
    """sender in bits 0..3 and token in bits 4..7 of byte 3, on every operator frame."""
    for name in OPERATOR:
        st, f = c_encode(lib, MSG_NAMES.index(name), 0, {"sender": 0x3, "token": 0xA, "value": 1.0})
        assert st == OK and f.data[3] == 0xA3, name
    st, f = c_encode(lib, MSG_NAMES.index("OP_CONFIG"), 2,
                     {"op": 5, "index": 42, "sender": 1, "token": 0, "value": 0.0})
    assert (f.data[1], f.data[2]) == (0x52, 42)
    assert ctypes.sizeof(ctypes.c_float) == 4
