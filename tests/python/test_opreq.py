"""One parser of operator requests for both buses (satmd_tools.params.opreq): the same bad
command line gets the same one-line error over LCM (the table from satmd-ctrl) and over
CAN (the table in the DBC), naming the key, the value and what is allowed."""

import pytest

from satmd_tools.live import can_config, lcm_config, lcm_set
from satmd_tools.bus import can_wire
from satmd_tools.params.opreq import RequestError


@pytest.fixture(scope="module")
def db():
    return can_wire.load_db()


@pytest.mark.parametrize("items, words", [
    (["w=abc"], ["'w=abc'", "'abc' is not a number", "allowed: 0 .. 1e+06 1/s"]),
    (["law=fast"], ["'law=fast'", "unknown value 'fast'", "allowed: passive, dbg, vbg, davbg"]),
    (["w"], ["'w': expected KEY=VALUE"]),
    (["w_per_sec=3"], ["unknown key 'w_per_sec' (did you mean 'w_per_s'?)", "w_per_s (w)"]),
    (["rate_hz=1000"], ["'rate_hz' is not an online parameter", "the others: `satmd config"]),
    (["cmd_on=1e-40"], ["too small for a float"]),
])
def test_set_is_refused_alike_on_both_buses(db, items, words):
    errors = []
    for parse in (lambda: lcm_set.parse(items), lambda: can_config.param_requests(db, items, True)):
        with pytest.raises(RequestError) as e:
            parse()
        errors.append(str(e.value))
    for w in words:
        assert all(w in msg for msg in errors), errors
    # apart from where the offline keys are changed, one message
    assert errors[0].replace(" --can IFACE", "") == errors[1].replace(" --can IFACE", "")


def test_out_of_range_is_left_to_the_controller_over_can_without_a_range(db):
    """The DBC's table has no in_range: CAN's set sends a range violation (the controller
    refuses it with its reason), as LCM's does with --no-check."""
    assert can_config.param_requests(db, ["w=-5"], True) == [(1, "w_per_s", -5.0)]
    assert lcm_set.parse(["w=-5"], check=False) == {"w_per_s": -5.0}


@pytest.mark.parametrize("op, items, words", [
    ("set", ["law=fast"], ["set 'law=fast': unknown value 'fast'; allowed: passive"]),
    ("set", ["hp_corner_hz"], ["set 'hp_corner_hz': expected KEY=VALUE"]),
    ("set", [], ["set: give KEY=VALUE"]),
    ("save", ["x"], ["save takes no arguments (got x)"]),
    ("fly", [], ["unknown operation 'fly'; one of get, set, save"]),
])
def test_config_is_refused_alike_on_both_buses(db, op, items, words):
    errors = []
    for parse in (lambda: lcm_config.requests(op, items),
                  lambda: can_config.config_requests(db, op, items)):
        with pytest.raises(RequestError) as e:
            parse()
        errors.append(str(e.value))
    assert errors[0] == errors[1]
    for w in words:
        assert w in errors[0], errors


def test_config_requests_name_the_same_entries(db):
    lcm = lcm_config.requests("set", ["w=30", "law=dbg", "gain=3"])
    can = can_config.config_requests(db, "set", ["w=30", "law=dbg", "gain=3"])
    assert lcm == [("set", k, v) for _, _, k, v in can] == \
        [("set", "w", 30.0), ("set", "law", 1.0), ("set", "gain", 3.0)]
    assert [i for _, i, _, _ in can] == [db.entry("w").index, db.entry("law").index,
                                          can_wire.INDEX_NONE]
    assert [k for _, k, _ in lcm_config.requests("get", [])] == [e.key for e in db.entries]
