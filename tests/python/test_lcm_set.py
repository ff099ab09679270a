"""`./satmd set`: bad input is a one-line error naming key, value and range (exit 2),
before anything is published; a good one builds the ctrl_params message with its mask.
Keys and ranges come from the controller's parameter table (satmd_tools.params.paramtable)."""

import pytest

from conftest import run_satmd

from satmd_tools.live import lcm_set


@pytest.mark.parametrize("arg, words", [
    ("w=-5", ["w=-5", "w_per_s=-5 outside 0 .. 1e+06 1/s"]),
    ("w_per_s=2e6", ["w_per_s=2e6 outside 0 .. 1e+06 1/s"]),
    ("cmd_on=11", ["cmd_on=11", "outside 0 .. 10 V"]),
    ("law=lqr", ["'law=lqr': unknown value 'lqr'", "passive, dbg, vbg, davbg"]),
    ("gain=3", ["unknown key 'gain'", "law", "w_per_s (w)", "cmd_on_V (cmd_on)"]),
    ("rate_hz=1000", ["'rate_hz' is not an online parameter", "`satmd config set`"]),
    ("w_per_sec=3", ["unknown key 'w_per_sec' (did you mean 'w_per_s'?)"]),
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


def test_key_and_alias_name_the_same_parameter():
    assert lcm_set.parse(["w=115", "cmd_on=8"]) == lcm_set.parse(["w_per_s=115", "cmd_on_V=8"])
    assert lcm_set.parse(["law=davbg"]) == lcm_set.parse(["law=3"]) == {"law": 3}


def test_message_mask_and_fields():
    vals = lcm_set.parse(["w=115", "law=vbg", "cmd_off_V=0.5"])
    assert vals == {"w_per_s": 115.0, "law": 2, "cmd_off_V": 0.5}
    m = lcm_set.message(vals, 7)
    cls = type(m)
    assert m.mask == cls.SET_W_PER_S | cls.SET_LAW | cls.SET_CMD_OFF_V
    assert (m.w_per_s, m.law, m.cmd_off_V, m.request_id) == (115.0, 2, 0.5, 7)
    # out of range passes with check=False, so the controller's own refusal can be tested
    assert lcm_set.parse(["w=-1"], check=False) == {"w_per_s": -1.0}


def test_message_carries_the_sender():
    m = lcm_set.message({"w_per_s": 30.0}, 9, sender=4)
    assert (m.request_id, m.sender_id) == (9, 4)


@pytest.mark.parametrize("cmd", [("set", "w=30"), ("config", "get", "w_per_s")])
@pytest.mark.parametrize("sender, shown", [("0", "'0'"), ("16", "'16'"), ("x", "'x'"),
                                            ("2.5", "'2.5'")])
def test_sender_outside_1_to_15_is_refused(cmd, sender, shown):
    p = run_satmd(*cmd, "--sender", sender, "--timeout", "0.1")
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip()
    assert "\n" not in line and f"--sender {shown}" in line and "1 .. 15" in line, line


def test_sender_from_the_environment(monkeypatch):
    from satmd_tools.params import sender
    monkeypatch.setenv("SATMD_SENDER", "7")
    assert sender.sender_id() == 7 and sender.sender_id("3") == 3
    monkeypatch.setenv("SATMD_SENDER", "99")
    with pytest.raises(sender.SenderError, match="SATMD_SENDER '99'"):
        sender.sender_id()
