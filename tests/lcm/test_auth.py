"""Authorised parameter writes over LCM, against a running satmd-ctrl in a private
namespace (tests/lcm/auth_probe.py drives it):

* an anonymous ctrl_params (law = passive, every voltage 0) mid-run changes nothing, with
  writes off and with a writer configured, and each field is answered with the reason;
* `./satmd set` with writes disabled is refused and says so; enabled, from the wrong
  sender, refused; from the right one, acknowledged with its own request id, and the
  change is announced (old and new value, request id, sender) on SATMD_PARAM_CHANGE;
* an idle lockstep controller (no frame coming) still answers `./satmd set`;
* with no controller, a forger echoing the request id in ctrl_status (and answering
  another request id) does not make `./satmd set` report "accepted";
* 100 requests for one key between two frames: the newest is in force, 99 answered as
  superseded, none unanswered, one change announced;
* staged entries are announced when a reinit puts them in force (and back after defaults).
Before the fix (the same probe against the previous build, AUTH_PROBE_OLD=1): the
anonymous message set law 0 and all voltages 0; the idle set exited 1 "no controller
acknowledged" while w_per_s became 30; the forged status gave exit 0 "accepted"; the
flood left w_per_s = 16 in force with 36 requests dropped as "queue full".
"""

import json
import os
import sys

import pytest

from conftest import ROOT
from satmd_tools.bus import lcm_netns, lcm_run

SATMD = os.path.join(ROOT, "satmd")
PROBE = os.path.join(os.path.dirname(__file__), "auth_probe.py")
DENIED, SENDER, SUPERSEDED = 8, 9, 10
DISABLED_TEXT = "writes are disabled on this controller (start satmd-ctrl with --allow-writes ID)"


def probe(scenario):
    p = lcm_netns.run([sys.executable, PROBE, scenario, lcm_run.satmd_ctrl_path(), SATMD],
                      capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.splitlines()[-1])


@pytest.fixture(scope="module")
def anonymous(built):
    return probe("anonymous")


def _unchanged(r):
    keys = ("law", "cmd_on_V", "cmd_off_V", "cmd_passive_V", "cmd_failsafe_V", "w_per_s")
    assert {k: r["after"][k] for k in keys} == {k: r["before"][k] for k in keys}
    assert r["before"]["law"] == 3 and r["before"]["cmd_on_V"] == 10.0  # not passive, not 0 V
    assert r["after"]["params_accepted"] == 0 and r["after"]["params_rejected"] == 5
    assert r["after"]["writes_denied"] == 1 and r["after"]["step"] >= 19  # it kept running


def test_anonymous_params_refused_when_writes_are_off(anonymous):
    r = anonymous["off"]
    _unchanged(r)
    assert r["after"]["writer_id"] == 0
    assert sorted(a["key"] for a in r["acks"]) == sorted(
        ["law", "cmd_on_V", "cmd_off_V", "cmd_passive_V", "cmd_failsafe_V"])
    assert all(a["result"] == DENIED and a["reason"] == DISABLED_TEXT and a["sender"] == 0
               for a in r["acks"])
    assert r["changes"] == [] and r["final"]["param_changes"] == 0


def test_set_refused_while_writes_are_disabled_and_says_so(anonymous):
    r = anonymous["off"]
    for who in ("set1", "set3"):
        assert r[who]["rc"] == 1, r[who]
        assert DISABLED_TEXT in r[who]["err"] and r[who]["out"].startswith(
            "satmd set: w_per_s=30: refused (request "), r[who]
    c = json.loads(r["config_set"]["out"])
    assert r["config_set"]["rc"] == 1 and c["result"] == "denied" and c["value"] == 10.0
    g = json.loads(r["config_get"]["out"])  # reading needs no authorisation
    assert r["config_get"]["rc"] == 0 and g["result"] == "ok" and g["value"] == 115.0
    assert r["final"]["w_per_s"] == 115.0 and r["final"]["cmd_on_V"] == 10.0


def test_wrong_sender_refused_right_one_acknowledged_with_its_own_id(anonymous):
    r = anonymous["writer1"]
    _unchanged(r)  # the anonymous message: not the authorised writer either
    assert all(a["result"] == SENDER and "the authorised writer is 1" in a["reason"]
               for a in r["acks"]) and len(r["acks"]) == 5
    s3 = r["set3"]
    assert s3["rc"] == 1 and "sender 3 is not the authorised writer (1)" in s3["err"], s3
    s1 = r["set1"]
    assert s1["rc"] == 0 and "accepted" in s1["out"] and "sender 1" in s1["out"], s1
    rid = int(s1["out"].split("request ")[1].split(",")[0])
    (w,) = [c for c in r["changes"] if c["key"] == "w_per_s"]
    assert (w["old"], w["new"], w["rid"], w["sender"], w["source"]) == (115.0, 30.0, rid, 1, 0)
    (on,) = [c for c in r["changes"] if c["key"] == "cmd_on_V"]  # `./satmd config set`
    assert (on["old"], on["new"], on["source"]) == (10.0, 9.0, 1)
    assert json.loads(r["config_set"]["out"])["result"] == "ok"
    assert r["final"]["w_per_s"] == 30.0 and r["final"]["cmd_on_V"] == 9.0
    assert r["final"]["param_changes"] == 2 and [c["n"] for c in r["changes"]] == [1, 2]
    assert r["final"]["writes_denied"] == 2  # the anonymous message and sender 3


def test_idle_lockstep_controller_answers_set(built):
    r = probe("idle")
    assert r["set"]["rc"] == 0 and "accepted" in r["set"]["out"], r["set"]
    assert r["final"]["w_per_s"] == 30.0
    assert [(c["old"], c["new"]) for c in r["changes"]] == [(115.0, 30.0)]


def test_forged_status_without_controller_is_not_an_answer(built):
    r = probe("forged")["set"]
    assert r["rc"] == 1 and "no answer for w_per_s" in r["err"], r
    assert "accepted" not in r["out"]


def test_flood_of_one_key_newest_wins_none_unanswered(built):
    r = probe("flood")
    assert r["final"]["w_per_s"] == 100.0  # the newest of 1 .. 100
    assert r["answered"] == 100 and r["answers"] == 100  # every request, once
    assert r["ok"] == [[10099, 100.0]] and r["superseded"] == 99
    assert r["final"]["params_superseded"] == 99 and r["final"]["params_rejected"] == 0
    assert [(c["old"], c["new"], c["rid"]) for c in r["changes"]] == [(115.0, 100.0, 10099)]


def test_reinit_announces_each_entry_it_changed(built):
    r = probe("reinit")
    assert r["stage"]["rc"] == 0 and [a["result"] for a in r["stage"]["answers"]] == [
        "pending", "pending"]
    assert r["stage"]["changes"] == []  # staged: not in force yet
    ch = r["reinit"]["changes"]
    rid = r["reinit"]["answers"][0]["request_id"]
    assert sorted((c["key"], c["new"], c["source"], c["rid"]) for c in ch) == [
        ("hp_corner_hz", 2.5, 2, rid), ("stale_limit", 7.0, 2, rid)]
    back = r["reinit2"]["changes"][len(ch):]
    assert sorted((c["key"], c["old"], c["source"]) for c in back) == [
        ("hp_corner_hz", 2.5, 2), ("stale_limit", 7.0, 2)]
    assert {c["key"]: c["new"] for c in back} == {c["key"]: c["old"] for c in ch}
    assert [c["n"] for c in r["reinit2"]["changes"]] == [1, 2, 3, 4]
