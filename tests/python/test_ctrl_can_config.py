"""satmd-ctrl's configuration over CAN, end to end on the host: OP_CONFIG / OP_PARAM frames
between the rig's samples, replayed through satmd-ctrl's SocketCAN path (--can
replay:IN,OUT, lockstep), its CTRL_CONFIG_ACK / CTRL_PARAM_CHANGE / CTRL_PARAM_ACK answers
read back from OUT with the tools' codec. The same steps run over vcan0 in the VM with
`./satmd config --can` (tests/can/test_vcan.py).

* every entry of the parameter table written and read back; out-of-range and unknown refused
  (result and the value in force unchanged); the change pairs carry old and new;
* save -> controller restart -> the same configuration (store_boot ok); a corrupted block is
  detected (store_boot crc, one fallback) and the defaults run; LOAD answers the block status;
* writes off by default (DENIED), another sender refused (SENDER), the writer acknowledged
  with its own token.
"""

import json
import math
import os
import struct
import subprocess
import sys

import pytest

from can_codec_lib import LIB, Frame, Sample, load
from satmd_tools.bus import can_wire
from satmd_tools.params import paramtable

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tests", "lcm"))
from test_config import other_value  # noqa: E402  (the LCM test's choice of values)

BUILD = os.environ.get("SATMD_BUILD", os.path.join(ROOT, "build"))
CTRL = os.path.join(BUILD, "bin", "satmd-ctrl")
OK, PENDING, WRITTEN, UNKNOWN, RANGE, STORE = 0, 1, 2, 3, 4, 5
DENIED, SENDER = 8, 9
GET, SET, SAVE, LOAD, DEFAULTS, REINIT = range(6)


@pytest.fixture(scope="module")
def lib():
    for p in (LIB, CTRL):
        if not os.path.exists(p):
            pytest.fail(f"not built: {p} (make build)")
    import ctypes
    c = load(LIB)
    c.canc_encode_sample.argtypes = [ctypes.POINTER(Sample), Frame * 4]
    return c


@pytest.fixture(scope="module")
def wire():
    return can_wire.load_db()


@pytest.fixture(scope="module")
def table():
    return paramtable.params()


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


class Run:
    """One satmd-ctrl process over a replayed bus: requests go between samples."""

    def __init__(self, lib, wire):
        self.lib, self.wire, self.lines, self.reqs = lib, wire, [], []
        self.k, self.counters = 0, {"OP_CONFIG": 0, "OP_PARAM": 0}

    def _put(self, can_id, data):
        self.lines.append(f"({self.k // 500}.{(self.k % 500) * 2000:06d}) vcan0 {can_id:03X}#{data.hex().upper()}")

    def request(self, name, first, second, value, sender=1, token=None):
        token = len(self.reqs) % 16 if token is None else token
        c = self.counters[name]
        self.counters[name] = (c + 1) % 16
        self._put(*can_wire.encode(self.wire, can_wire.Frame(name, c, first, second, sender, token,
                                                             float(value))))
        self.reqs.append((name, first, second, f32(value), sender, token))
        self.sample()  # served before the next sample, answered between the commands

    def sample(self, last=False):
        import ctypes
        s = Sample(seq=self.k, sync_flags=1 | (2 if last else 0), have=7)
        s.accel.a, s.accel.b, s.lvdt.b = 0.01, -0.01, 1e-5
        frames = (Frame * 4)()
        self.lib.canc_encode_sample(ctypes.byref(s), frames)
        for f in frames:
            self._put(f.id, bytes(f.data))
        self.k += 1

    def run(self, tmp_path, name, *args):
        for _ in range(3):
            self.sample()
        self.sample(last=True)
        src, out = tmp_path / f"{name}.in", tmp_path / f"{name}.out"
        src.write_text("\n".join(self.lines) + "\n")
        p = subprocess.run([CTRL, "--can", f"replay:{src},{out}", "--mode", "lockstep",
                            "--exit-on-last", "--status-hz", "0", "--duration", "60", *args],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr[-3000:]
        self.report = json.loads(p.stdout.strip().splitlines()[-1])["can"]
        self.stderr = p.stderr
        got = []
        for ln in out.read_text().splitlines():
            can_id, _, hexdata = ln.split()[-1].partition("#")
            f = can_wire.decode(self.wire, int(can_id, 16), bytes.fromhex(hexdata))
            if f is not None:
                got.append(f)
        return self._answers(got)

    def _answers(self, got):
        """[(request, answer, [(index, old, new)])] in request order."""
        out, changes = [], {}
        it = iter(self.reqs)
        for f in got:
            if f.name == "CTRL_PARAM_CHANGE":
                changes.setdefault(f.second, [None, None])[f.first] = f.value
                continue
            req = next(it)
            assert (f.sender, f.token) == (req[4], req[5]), (req, f)
            assert f.name == ("CTRL_CONFIG_ACK" if req[0] == "OP_CONFIG" else "CTRL_PARAM_ACK")
            out.append((req, f, [(i, o, n) for i, (o, n) in changes.items()]))
            changes = {}
        assert len(out) == len(self.reqs), "every request answered once"
        return out


def test_every_entry_written_read_back_saved_restarted_corrupted(lib, wire, table, tmp_path):
    block = str(tmp_path / "ctrl.cfg")
    plan = {i: other_value(p) for i, p in enumerate(table)}
    plan[0] = 500.0  # rate_hz: the replay's tick time is seq / the rate at start
    idx = {p.key: i for i, p in enumerate(table)}
    r = Run(lib, wire)
    for i, v in plan.items():
        r.request("OP_CONFIG", SET, i, v)
    for i in plan:
        r.request("OP_CONFIG", GET, i, 0.0, sender=3)  # reading needs no authorisation
    r.request("OP_CONFIG", SET, idx["cmd_on_V"], 12.0)
    r.request("OP_CONFIG", SET, idx["hp_order"], 2.5)
    r.request("OP_CONFIG", SET, 200, 1.0)
    r.request("OP_CONFIG", SET, idx["w_per_s"], 50.0, sender=2)
    r.request("OP_CONFIG", REINIT, 0, 0.0)
    r.request("OP_CONFIG", SAVE, 0, 0.0)
    ans = r.run(tmp_path, "run1", "--config-file", block, "--allow-writes", "1")
    n = len(table)
    sets, gets, bad, reinit, save = ans[:n], ans[n:2 * n], ans[2 * n:2 * n + 4], ans[-2], ans[-1]
    for (req, a, ch), p in zip(sets, table):
        assert a.first == (OK if p.online else PENDING), (p.key, a)
        assert a.value == req[3], p.key
        if p.online and req[3] != f32(float(p.default) if not p.values else 0):
            assert ch and ch[0][0] == req[2] and ch[0][2] == req[3], (p.key, ch)  # old -> new
    for (req, a, _), p in zip(gets, table):
        assert a.first == OK and a.value == f32(plan[req[2]]), (p.key, a.value, plan[req[2]])
    assert [a.first for _, a, _ in bad] == [RANGE, RANGE, UNKNOWN, SENDER]
    assert bad[0][1].value == f32(plan[idx["cmd_on_V"]])  # the value in force is unchanged
    assert reinit[1].first == OK
    staged = {i for i, p in enumerate(table) if not p.online and f32(plan[i]) != f32(
        float(p.values.index(p.default)) if p.values and isinstance(p.default, str) else float(p.default))}
    assert {i for i, _, _ in reinit[2]} == staged, "one change pair per staged entry"
    assert save[1].first == WRITTEN and os.path.getsize(block) > 12 + 4 * n
    assert r.report["config_saves"] == 1 and r.report["writes_wrong_sender"] == 1
    assert r.report["store_boot"] == 1 and r.report["store_fallbacks"] == 1  # no block yet

    r2 = Run(lib, wire)
    for i in plan:
        r2.request("OP_CONFIG", GET, i, 0.0)
    ans2 = r2.run(tmp_path, "run2", "--config-file", block, "--allow-writes", "1")
    assert [a.value for _, a, _ in ans2] == [f32(plan[i]) for i in plan]
    assert r2.report["store_boot"] == 0 and r2.report["store_fallbacks"] == 0

    with open(block, "r+b") as fh:
        fh.seek(20)
        b = fh.read(1)
        fh.seek(20)
        fh.write(bytes([b[0] ^ 0x04]))
    r3 = Run(lib, wire)
    r3.request("OP_CONFIG", GET, idx["w_per_s"], 0.0)
    r3.request("OP_CONFIG", LOAD, 0, 0.0)
    ans3 = r3.run(tmp_path, "run3", "--config-file", block, "--allow-writes", "1")
    default_w = f32(float(table[idx["w_per_s"]].default))
    assert ans3[0][1].value == default_w != f32(plan[idx["w_per_s"]])
    assert ans3[1][1].first == STORE and ans3[1][1].value == 5.0  # ctl_store: crc
    assert r3.report["store_boot"] == 5 and r3.report["store_fallbacks"] == 1


def test_writes_off_by_default_wrong_sender_refused_writer_acknowledged(lib, wire, table, tmp_path):
    w = next(i for i, p in enumerate(table) if p.key == "w_per_s")
    w_id = next(i for i, k in wire.online.items() if k == "w_per_s")
    r = Run(lib, wire)
    r.request("OP_CONFIG", SET, w, 60.0, sender=1, token=3)
    r.request("OP_PARAM", 0, w_id, 60.0, sender=1, token=4)
    r.request("OP_CONFIG", GET, w, 0.0, sender=1, token=5)
    off = r.run(tmp_path, "off")
    assert [a.first for _, a, _ in off] == [DENIED, DENIED, OK]
    assert off[2][1].value == f32(float(table[w].default))
    assert r.report["writes_disabled"] == 2 and r.report["params_accepted"] == 0

    r = Run(lib, wire)
    r.request("OP_CONFIG", SET, w, 60.0, sender=2, token=6)
    r.request("OP_PARAM", 0, w_id, 60.0, sender=0, token=7)
    r.request("OP_PARAM", 0, w_id, 70.0, sender=4, token=8)
    r.request("OP_CONFIG", GET, w, 0.0, sender=2, token=9)
    on = r.run(tmp_path, "on", "--allow-writes", "4")
    assert [a.first for _, a, _ in on] == [SENDER, SENDER, OK, OK]
    assert [(a.sender, a.token) for _, a, _ in on] == [(2, 6), (0, 7), (4, 8), (2, 9)]
    (_, a, ch) = on[2]
    assert a.value == 70.0 and ch == [(w, f32(float(table[w].default)), 70.0)]
    assert on[3][1].value == 70.0
    assert r.report["writes_wrong_sender"] == 2 and r.report["params_accepted"] == 1
    assert "sender 2" in r.stderr and not math.isnan(a.value)
    # the node's refusal of an OP_PARAM is told on stderr too, with its requester
    assert "param (CAN sender 0 token 7) id 1 refused: anonymous request" in r.stderr


def test_request_budget_follows_the_rigs_periods_in_lockstep(lib, wire, table, tmp_path):
    """The OP_CONFIG budget (16 per period) counts the rig's periods in lockstep, not the
    replay's wall time: a burst of 21 between two samples has 16 served at once, 4 queued
    and served before the next sample's step, the 21st refused FULL (11); then one request
    per sample for 60 samples is each answered before the next sample's command (with a budget
    of wall time the replay's fast periods ran it dry after ~19: queued, then FULL). The
    same frames give the same answer bytes on a second run."""
    FULL, n = 11, len(table)

    def frames(name):
        r = Run(lib, wire)
        r.sample()
        for i in range(21):  # one burst: no sample between
            c = r.counters["OP_CONFIG"]
            r.counters["OP_CONFIG"] = (c + 1) % 16
            r._put(*can_wire.encode(wire, can_wire.Frame("OP_CONFIG", c, GET, i, 3, i % 16, 0.0)))
        r.sample()
        for i in range(60):
            r.request("OP_CONFIG", GET, i % n, 0.0, sender=3, token=i % 16)
        for _ in range(3):
            r.sample()
        r.sample(last=True)
        src, out = tmp_path / f"{name}.in", tmp_path / f"{name}.out"
        src.write_text("\n".join(r.lines) + "\n")
        p = subprocess.run([CTRL, "--can", f"replay:{src},{out}", "--mode", "lockstep", "--quiet",
                            "--exit-on-last", "--status-hz", "0", "--duration", "60"],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr[-3000:]
        got = []
        for ln in out.read_text().splitlines():
            can_id, _, hexdata = ln.split()[-1].partition("#")
            if int(can_id, 16) == 0x080:  # CTRL_CMD: one per step
                got.append(None)
                continue
            f = can_wire.decode(wire, int(can_id, 16), bytes.fromhex(hexdata))
            if f is not None and f.name == "CTRL_CONFIG_ACK":
                got.append(f)
        return out.read_bytes(), got

    raw, got = frames("budget1")
    # (result, index) of the config answers between consecutive commands
    between, cur = [], []
    for f in got:
        if f is None:
            between.append(cur)
            cur = []
        else:
            cur.append((f.first, f.second))
    assert between[0] == []  # the first sample: no request before it
    # the burst: 16 at once, the 21st FULL as it came, the 4 queued before the next step
    assert between[1] == [(OK, i) for i in range(16)] + [(FULL, 20)] + [(OK, i) for i in range(16, 20)]
    assert between[2:62] == [[(OK, i % n)] for i in range(60)], [b for b in between[2:62] if len(b) != 1]
    assert all(b == [] for b in between[62:])
    assert frames("budget2")[0] == raw, "the same answers on a second run"
