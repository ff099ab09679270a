"""Operator requests cannot stall satmd-ctrl (issue 17, rows 1, 4, 5, 9), against a running
satmd-ctrl in a private namespace (tests/lcm/request_probe.py drives it):

* its stderr a pipe nobody reads, 3000 refused configuration writes and 300 reads in half
  a second, with --quiet and without: every frame after them is answered, every request
  is answered or counted (over its sender's rate, queue full), the controller stops on
  SIGTERM;
* --config-file a FIFO: start-up refuses it at once with a one-line error; made a FIFO
  while running, an anonymous LOAD is refused without touching it and the writer's LOAD
  says "not a regular file", the loop answering every frame throughout;
* ctrl_params w=200 then a configuration SET w=900 before the next step: 900 in force, the
  change log 115 -> 200 -> 900 (arrival order);
* a SET of w = 1e-50 over LCM is refused as --set refuses it (too small for a float);
  sender -1 is told as -1; a flipped magic byte is reported corrupt ("crc"), not empty.

Before the fix (REQ_PROBE_OLD=1 with the previous build and its types): pipe 0 of 30
frames answered after the flood and the controller hung on SIGTERM (611 answers, with and
without --quiet); the FIFO start-up hung past 6 s, the anonymous LOAD was never answered
and 0 of 20 frames were; the order case ended with 200 in force (changes 115 -> 900 ->
200); 1e-50 was accepted as 0, sender -1 told as "sender 0", the flipped magic "empty".
"""

import json
import os
import sys

import pytest

from conftest import ROOT  # noqa: F401
from satmd_tools.bus import lcm_netns, lcm_run

PROBE = os.path.join(os.path.dirname(__file__), "request_probe.py")
OK, RANGE, STORE, DENIED, SENDER = 0, 4, 5, 8, 9
STORE_CRC = 5


def probe(scenario, tmp_path):
    ctrl = os.environ.get("REQ_PROBE_CTRL") or lcm_run.satmd_ctrl_path()
    p = lcm_netns.run([sys.executable, PROBE, scenario, ctrl, str(tmp_path)],
                      capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.splitlines()[-1])


def test_unread_stderr_pipe_and_a_request_flood_never_stall_the_loop(built, tmp_path):
    r = probe("pipe", tmp_path)
    for name in ("quiet", "loud"):
        x = r[name]
        assert x["frames_before"] == 5 and x["frames_after"] == 30, (name, x)
        c = x["counters"]
        # every request answered or counted as not served
        assert x["answered"] + c["requests_limited"] + c["requests_dropped"] == x["sent"], x
        assert x["answered"] >= 50 and c["writes_denied"] >= 50  # the burst was served
        assert x["exit"] == 0, x


def test_fifo_config_file_never_freezes_start_up_or_the_loop(built, tmp_path):
    r = probe("fifo", tmp_path)
    s = r["startup"]
    assert s["rc"] == 2 and s["s"] < 2.0, s
    assert s["err"].endswith("cfg.fifo: not a regular file (a FIFO, a device or a socket is "
                             "never read)"), s
    assert r["anonymous_load"]["result"] == SENDER and r["anonymous_load_s"] < 0.5, r
    assert r["frames_before"] == 5 and r["frames_after_anonymous"] == 10
    w = r["writer_load"]
    assert w["result"] == STORE and "late.blk: not a regular file" in w["reason"], w
    assert r["frames_after_writer"] == 10 and r["exit"] == 0


def test_params_and_config_set_applied_in_arrival_order(built, tmp_path):
    r = probe("order", tmp_path)
    r1, r2 = r["ids"]
    assert r["params"]["result"] == OK and r["set"]["result"] == OK
    assert r["final"]["w_per_s"] == 900.0, r
    assert r["changes"] == [[115.0, 200.0, r1], [200.0, 900.0, r2]]


def test_minor_faults_tiny_value_sender_minus_one_flipped_magic(built, tmp_path):
    r = probe("minor", tmp_path)
    t = r["tiny"]
    assert t["result"] == RANGE and t["value"] == 115.0, t
    assert t["reason"] == ("w_per_s=1e-50: '1e-50' is too small for a float (nonzero magnitude "
                           "below 1.17549e-38; write 0); allowed: 0 .. 1e+06 1/s")
    assert r["tiny_negative"]["result"] == RANGE and "too small" in r["tiny_negative"]["reason"]
    assert r["minus_one"]["result"] == SENDER
    assert "sender -1" in r["minus_one"]["reason"] and "sender 0)" not in r["minus_one"]["reason"]
    assert r["save"]["result"] == 2  # written
    assert r["load"]["result"] == STORE and r["load"]["store_last"] == STORE_CRC, r["load"]
    assert r["load"]["reason"].endswith("minor.blk: crc")
    assert r["final"]["w_per_s"] == 115.0
    assert "stored configuration refused (crc)" in r["boot_line"][0], r["boot_line"]


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
