"""`./satmd set`: bad input is a one-line error naming key, value and range (exit 2),
before anything is published; a good one builds the ctrl_params message with its mask."""

import pytest

from conftest import run_satmd

from satmd_tools import lcm_set


@pytest.mark.parametrize("arg, words", [
    ("w=-5", ["w=-5", "outside 0 .. 1e+06 1/s"]),
    ("cmd_on=11", ["cmd_on=11", "outside 0 .. 10 V"]),
    ("law=lqr", ["law 'lqr' unknown", "passive, dbg, vbg, davbg"]),
    ("gain=3", ["unknown key 'gain'", "law, w, cmd_on"]),
    ("w=abc", ["'abc' is not a number"]),
    ("w", ["expected KEY=VALUE"]),
])
def test_bad_assignment_is_refused(arg, words):
    p = run_satmd("set", arg, "--timeout", "0.1")
    assert p.returncode == 2
    line = p.stderr.strip()
    assert "\n" not in line and line.startswith("satmd: error: set")
    for w in words:
        assert w in line, line


def test_message_mask_and_fields():
    vals = lcm_set.parse(["w=115", "law=vbg", "cmd_off=0.5"])
    assert vals == {"w": 115.0, "law": 2, "cmd_off": 0.5}
    m = lcm_set.message(vals, 7)
    cls = type(m)
    assert m.mask == cls.SET_W_PER_S | cls.SET_LAW | cls.SET_CMD_OFF_V
    assert (m.w_per_s, m.law, m.cmd_off_V, m.request_id) == (115.0, 2, 0.5, 7)
    # out of range passes with check=False, so the controller's own refusal can be tested
    assert lcm_set.parse(["w=-1"], check=False) == {"w": -1.0}
