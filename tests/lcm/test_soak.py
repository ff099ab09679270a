"""The soak in short (make soak runs it for 1 h of rig time + 10 min of real time).

60 s of rig time in lockstep and 20 s in real time, rig-emu and satmd-ctrl on two LCM URLs
with the fault relay between them: every fault class injected at least once per direction,
one controller restart per phase; the books must balance and every fault must show in the
telemetry counters (satmd_tools.soak.soak_books)."""

import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT
from satmd_tools.soak import soak_plan

SENSOR = set(soak_plan.SENSOR_PER_H)
CMD = set(soak_plan.CMD_PER_H)
# the report fixture's phase B runs the loop in real time: with the other real-time tests
pytestmark = pytest.mark.realtime


def test_plan_is_seeded_and_spaced():
    a = soak_plan.make_plan(7, 30000, 60 / 3600, 1)
    b = soak_plan.make_plan(7, 30000, 60 / 3600, 1)
    assert (a.sensor, a.cmd, a.restarts) == (b.sensor, b.cmd, b.restarts)
    assert set(c for c, _ in a.sensor.values()) == SENSOR
    assert set(c for c, _ in a.cmd.values()) == CMD
    seqs = sorted([*a.sensor, *a.cmd, *a.restarts])
    assert min(q - p for p, q in zip(seqs, seqs[1:])) >= soak_plan.SPACING // 2
    assert seqs[0] >= soak_plan.WARM_FRAMES and seqs[-1] < 30000 - soak_plan.END_GUARD
    with pytest.raises(ValueError, match="slots of 200 frames needed"):
        soak_plan.make_plan(7, 3000, 60 / 3600, 1)


def test_an_event_fires_on_the_first_datagram_at_or_after_its_frame():
    """Real time: a loaded controller may answer no command for the planned frame; the
    event rides on the next answer, and one whose window passed counts as not reached."""
    from satmd_tools.soak.soak_relay import DUE_WINDOW, Relay
    r = Relay.__new__(Relay)
    r.events = {"sensor": {}, "cmd": {1500: ("nan", None), 2000: ("dup", None)}}
    r.missed = {"sensor": 0, "cmd": 0}
    assert r._due("cmd", 1499) is None
    assert r._due("cmd", 1502) == ("nan", None)           # 1500 and 1501 unanswered
    assert r._due("cmd", 2000 + DUE_WINDOW) is None        # 2000's window passed
    assert r.not_reached() == {"sensor": 0, "cmd": 1}


@pytest.fixture(scope="module")
def report(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("soak")
    p = subprocess.run([sys.executable, "-m", "satmd_tools.soak", "--sim-s", "60", "--rt-s", "20",
                        "--seed", "3", "--rss-s", "1", "--out", str(out)],
                       capture_output=True, text=True, timeout=150,
                       env={**os.environ, "PYTHONPATH": os.path.join(ROOT, "tools")})
    path = out / "soak.json"
    assert path.exists(), p.stderr[-2000:]
    return p, json.loads(path.read_text())


def _checks(phase):
    return {c["name"]: c for c in phase["checks"]}


def test_short_soak_passes_every_check(report):
    p, rep = report
    failed = [(ph["phase"], c["name"], c["expected"], c["seen"])
              for ph in rep["phases"] for c in ph["checks"] if not c["ok"]]
    assert failed == [] and p.returncode == 0, (failed, p.stdout[-3000:])
    assert "PASS (0 checks failed)" in p.stdout


@pytest.mark.parametrize("phase", ["A", "B"])
def test_every_fault_class_injected_and_seen(report, phase):
    _, rep = report
    ph = next(x for x in rep["phases"] if x["phase"] == phase)
    assert set(ph["injected"]["sensor"]) >= SENSOR, ph["injected"]
    assert set(ph["injected"]["cmd"]) >= CMD, ph["injected"]
    assert ph["not_reached"] == {"sensor": 0, "cmd": 0}
    ck = _checks(ph)
    lost = ck["sensor loss + burst frames + reorder -> frames_lost"]
    assert lost["seen"] == lost["expected"] >= 3
    ooo = ck["sensor dup + reorder + seq_jump -> frames_out_of_order"]
    assert ooo["seen"] == ooo["expected"] >= 3
    assert ck["sensor seq_jump -> frames_seq_refused"]["seen"] >= 1
    assert ck["sensor garbage -> datagrams_not_lcm"]["seen"] >= 1
    assert ck["controller restarts -> ctrl_status.step resets"]["seen"] == 1
    assert len(ph["controllers"]) == 2
    if phase == "A":
        to = ck["frames unanswered (sensor loss, burst, reorder, delay; cmd loss, burst, "
                "reorder, delay; controller down; + late answers) -> rig timeouts"]
        assert to["seen"] >= 10 and to["ok"], to
        assert ck["cmd nan -> rig commands_not_finite"]["seen"] >= 1
    else:
        assert ck["cmd dup + reorder -> rig commands_stale"]["seen"] >= 2
        assert ck["controller restarts -> rig controller_losses"]["seen"] >= 1
        assert ck["cmd nan -> rig commands_invalid"]["seen"] >= 1


@pytest.mark.parametrize("phase", ["A", "B"])
def test_rss_flat_and_books_balanced(report, phase):
    _, rep = report
    ph = next(x for x in rep["phases"] if x["phase"] == phase)
    for name in ("rig-emu", "satmd-ctrl"):
        r = ph["rss_summary"][name]
        assert r["samples"] >= 3 and r["growth_kb"] <= r["bound_kb"], (name, r)
    ck = _checks(ph)
    sent = ck["rig frames sent = relay frames in"]
    assert sent["seen"] == sent["expected"] == ph["rig"]["counters"]["frames"]
    recv = ck["frames delivered = frames_received (every satmd-ctrl)"]
    assert recv["seen"] == recv["expected"] > 0.95 * sent["seen"]
    assert ck["satmd-ctrl processes whose own books differ"]["seen"] == 0
