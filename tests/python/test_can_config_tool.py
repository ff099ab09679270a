"""`./satmd config --can` / `./satmd set --can` (satmd_tools.live.can_config) against a fake
controller at the byte level: the tool's frames are decoded by the C codec (the one the
controller runs), the fake answers with E2E-protected frames, and the tool must take only
the answer carrying its own sender and token. No AF_CAN needed here; the real bus is the
VM's vcan0 (tests/can/test_vcan.py).
"""

import argparse
import os
import struct
import subprocess
import sys

import pytest

from can_codec_lib import LIB, MSG_NAMES, OK, c_decode, f32, load
from satmd_tools.live import can_config
from satmd_tools.bus import can_wire

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="module")
def lib():
    if not os.path.exists(LIB):
        pytest.fail(f"codec shared library not built: {LIB} (make build)")
    return load(LIB)


@pytest.fixture(scope="module")
def db():
    return can_wire.load_db()


class FakeController:
    """Answers each request frame (decoded by the C codec) with the frames `reply` gives."""

    def __init__(self, lib, db, reply, drop_first=False):
        self.lib, self.db, self.reply, self.drop_first = lib, db, reply, drop_first
        self.sent, self.out, self.counter = [], [], 0

    def send(self, can_id, data):
        st, m = c_decode(self.lib, data, can_id)
        assert st == OK, "the tool sent a frame the controller's codec refuses"
        name = MSG_NAMES[m.msg]
        req = m.u.config if name == "OP_CONFIG" else m.u.param
        self.sent.append((name, m.counter, req.sender, req.token, bytes(data)))
        if self.drop_first and len(self.sent) == 1:
            return  # e.g. refused for its alive counter: no answer
        for f in self.reply(name, m, req):
            f.counter, self.counter = self.counter, (self.counter + 1) % 16
            self.out.append(can_wire.encode(self.db, f))

    def recv(self, timeout_s):
        return self.out.pop(0) if self.out else None

    def close(self):
        pass


def ack(name, result, second, req, value, token=None, sender=None):
    return can_wire.Frame(name, 0, result, second, req.sender if sender is None else sender,
                          req.token if token is None else token, value)


def run(monkeypatch, tmp_path, fake, argv, capsys):
    monkeypatch.setattr(can_config, "SocketBus", lambda iface, ids: fake)
    from satmd_tools import live  # no interface here: the live loop's namespace is not joined
    monkeypatch.setattr(live, "join_can", lambda tool, iface: None, raising=False)
    monkeypatch.setenv("SATMD_CAN_STATE", str(tmp_path / "counters.json"))
    monkeypatch.setattr(can_config, "RETRY_S", 0.05)
    from satmd_tools import cli
    rc = cli.main(argv)
    return rc, capsys.readouterr()


def test_get_takes_only_its_own_answer(lib, db, monkeypatch, tmp_path, capsys):
    w = db.entry("w_per_s")

    def reply(name, m, req):
        assert name == "OP_CONFIG" and m.u.config.first == 0 and m.u.config.index == w.index
        return [ack("CTRL_CONFIG_ACK", 0, w.index, req, 999.0, token=(req.token + 1) % 16),  # foreign token
                ack("CTRL_CONFIG_ACK", 0, w.index, req, 998.0, sender=7),                   # foreign sender
                ack("CTRL_CONFIG_ACK", 0, w.index, req, 115.0)]
    fake = FakeController(lib, db, reply)
    rc, out = run(monkeypatch, tmp_path, fake, ["config", "--can", "vcan0", "--sender", "3",
                                                "get", "w"], capsys)
    assert rc == 0, out.err
    tok = fake.sent[0][3]
    assert out.out.strip() == f"w_per_s = 115 1/s  [token {tok}]"
    assert fake.sent[0][2] == 3


def test_set_prints_the_change_and_refusals_with_the_reason(lib, db, monkeypatch, tmp_path, capsys):
    w, hp = db.entry("w_per_s"), db.entry("hp_corner_hz")

    def reply(name, m, req):
        v = m.u.config.value
        if m.u.config.index == w.index and v <= 1e6:
            return [ack("CTRL_PARAM_CHANGE", 0, w.index, req, 115.0),
                    ack("CTRL_PARAM_CHANGE", 1, w.index, req, v),
                    ack("CTRL_CONFIG_ACK", 0, w.index, req, v)]
        if m.u.config.index == w.index:
            return [ack("CTRL_CONFIG_ACK", 4, w.index, req, 115.0)]
        if m.u.config.index == hp.index:
            return [ack("CTRL_CONFIG_ACK", 1, hp.index, req, v)]
        return [ack("CTRL_CONFIG_ACK", 3, m.u.config.index, req, float("nan"))]
    fake = FakeController(lib, db, reply)
    rc, out = run(monkeypatch, tmp_path, fake, ["config", "--can", "vcan0", "set", "w=30",
                                                "w_per_s=2e6", "hp_hz=2", "gain=3"], capsys)
    lines = out.out.splitlines()
    assert rc == 1 and len(lines) == 4, out
    assert lines[0].startswith("w_per_s = 30 1/s  (w_per_s: 115 -> 30)")
    assert "[refused, range: w_per_s=2e+06 outside 0 .. 1e+06 1/s]" in lines[1]
    assert lines[2].startswith("hp_corner_hz = 2 Hz  (staged: `satmd config --can IFACE reinit`")
    assert "[refused, unknown: unknown key 'gain'" in lines[3]
    # the unknown key went as index 255, each request with its own token
    assert fake.sent[3][4][2] == 255
    assert len({s[3] for s in fake.sent}) >= 2


@pytest.mark.parametrize("result,reason", [
    (8, "writes are disabled on this controller"),
    (9, "sender 4 is not the authorised writer"),
    (11, "request queue was full")])
def test_authorisation_refusals_are_told(lib, db, monkeypatch, tmp_path, capsys, result, reason):
    def reply(name, m, req):
        return [ack("CTRL_CONFIG_ACK", result, can_wire.INDEX_NONE, req, 0.0)]
    fake = FakeController(lib, db, reply)
    rc, out = run(monkeypatch, tmp_path, fake, ["config", "--can", "vcan0", "--sender", "4",
                                                "save"], capsys)
    assert rc == 1 and reason in out.out and out.out.startswith("save  [refused"), out


def test_set_online_over_op_param_echo_and_superseded(lib, db, monkeypatch, tmp_path, capsys):
    law_id = next(i for i, k in db.online.items() if k == "law")

    def reply(name, m, req):
        assert name == "OP_PARAM"
        if m.u.param.param == law_id:
            return [ack("CTRL_PARAM_ACK", 10, law_id, req, m.u.param.value)]
        return [ack("CTRL_PARAM_CHANGE", 0, db.entry("w_per_s").index, req, 115.0),
                ack("CTRL_PARAM_CHANGE", 1, db.entry("w_per_s").index, req, m.u.param.value),
                ack("CTRL_PARAM_ACK", 0, m.u.param.param, req, m.u.param.value)]
    fake = FakeController(lib, db, reply)
    rc, out = run(monkeypatch, tmp_path, fake, ["set", "--can", "vcan0", "w=30", "law=dbg"], capsys)
    lines = out.out.splitlines()
    assert rc == 1
    assert lines[0].startswith("satmd set: w_per_s = 30 1/s  (w_per_s: 115 -> 30)")
    assert "law = dbg" in lines[1] and "[refused, superseded" in lines[1]
    assert struct.unpack("<f", fake.sent[1][4][4:8])[0] == 1.0  # law=dbg sent as its number


def test_set_json_answer(lib, db, monkeypatch, tmp_path, capsys):
    import json

    def reply(name, m, req):
        return [ack("CTRL_PARAM_ACK", 0, m.u.param.param, req, m.u.param.value)]
    fake = FakeController(lib, db, reply)
    rc, out = run(monkeypatch, tmp_path, fake, ["set", "--can", "vcan0", "w=40", "--json"], capsys)
    d = json.loads(out.out)
    assert rc == 0 and (d["key"], d["value"], d["result"], d["sender"]) == ("w_per_s", 40.0, "ok", 1)
    assert d["token"] == fake.sent[0][3]


def test_set_refuses_offline_keys_without_sending(lib, db, monkeypatch, tmp_path, capsys):
    fake = FakeController(lib, db, lambda *a: [])
    rc, out = run(monkeypatch, tmp_path, fake, ["set", "--can", "vcan0", "rate_hz=1000"], capsys)
    assert rc == 2 and "not an online parameter" in out.err and not fake.sent


def test_counter_refusal_costs_one_retry_then_continues(lib, db, monkeypatch, tmp_path, capsys):
    idx = db.entry("law").index

    def reply(name, m, req):
        return [ack("CTRL_CONFIG_ACK", 0, idx, req, 4.0)]
    fake = FakeController(lib, db, reply, drop_first=True)
    rc, out = run(monkeypatch, tmp_path, fake, ["config", "--can", "vcan0", "get", "law"], capsys)
    assert rc == 0 and out.out.startswith("law = auto"), out
    (_, c1, _, t1, _), (_, c2, _, t2, _) = fake.sent
    assert c2 == (c1 + 1) % 16 and t1 != t2
    # the next run continues the counter from the state file: no retry needed
    fake2 = FakeController(lib, db, reply)
    rc, out = run(monkeypatch, tmp_path, fake2, ["config", "--can", "vcan0", "get", "law"], capsys)
    assert rc == 0 and len(fake2.sent) == 1 and fake2.sent[0][1] == (c2 + 1) % 16


def test_no_answer_is_an_error(lib, db, monkeypatch, tmp_path, capsys):
    fake = FakeController(lib, db, lambda *a: [])
    rc, out = run(monkeypatch, tmp_path, fake, ["config", "--can", "vcan0", "--timeout", "0.1",
                                                "get", "law"], capsys)
    assert rc == 1 and "no answer within 0.1 s" in out.err and len(fake.sent) == 2


def test_bad_sender_and_values_are_refused_before_sending(lib, db, monkeypatch, tmp_path, capsys):
    for argv, msg in ((["config", "--can", "vcan0", "--sender", "16", "get"], "--sender '16': a sender id is a whole number in 1 .. 15"),
                      (["config", "--can", "vcan0", "set", "law=fast"], "set 'law=fast': unknown value 'fast'; allowed: passive"),
                      (["config", "--can", "vcan0", "save", "x"], "save takes no arguments")):
        fake = FakeController(lib, db, lambda *a: [])
        rc, out = run(monkeypatch, tmp_path, fake, argv, capsys)
        assert rc == 2 and msg in out.err and not fake.sent, (argv, out.err)


def test_imports_without_numpy():
    code = ("import sys; sys.modules['numpy'] = None; sys.path.insert(0, 'tools');"
            "from satmd_tools import can_config, can_wire; db = can_wire.load_db();"
            "print(len(db.entries))")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert int(p.stdout) == len(can_wire.load_db().entries) > 40


def test_lcm_form_unchanged_without_can():
    from satmd_tools import cli
    args = cli.make_parser().parse_args(["config", "get", "w"])
    assert args.can is None and args.fn is not None
    assert f32(1.0) == 1.0 and isinstance(args, argparse.Namespace)
