"""make test-sanitize: one short lockstep loop over LCM with the ASan + UBSan build
(SATMD_BUILD=build-fuzz: its satmd-ctrl, rig-emu and satmd-logger). Any sanitizer report
ends a process with an error, so the loop must finish cleanly, and its commands must equal
the in-process run of the same instrumented rig-emu, bit for bit."""

import os

import numpy as np

from satmd_tools.bus import lcm_run
from satmd_tools.analysis import lcmlog
from satmd_tools.run import runner

SWEEP = ["excitation.duration_s=5"]


def test_sanitized_lockstep_loop(built, tmp_path):
    assert "fuzz" in runner.build_dir(), f"run with SATMD_BUILD=build-fuzz, not {runner.build_dir()}"
    doc = lcm_run.run_loop("fw-davbg", SWEEP, None, str(tmp_path / "lcm"))
    assert doc["controller_status"] == 0, doc["controller"]
    c = doc["counters"]
    assert c["commands_invalid"] == 0 and c["seq_mismatch"] == 0
    inproc = str(tmp_path / "inproc")
    runner.rig_emu(["run", "--model", "fw-davbg", "--set", SWEEP[0], "--out", inproc, "--quiet"])
    want = np.load(inproc + ".npy")[4::4, 7].astype(np.float32)
    import lcm
    types = {cls.__name__: cls for cls in lcmlog.load_types().values()}
    cmd = types["damper_cmd"]
    fp = cmd._get_packed_fingerprint()
    got = np.array([cmd.decode(ev.data).cmd_V for ev in lcm.EventLog(doc["log"], "r")
                    if ev.data[:8] == fp], dtype=np.float32)[: want.size]
    assert got.size == want.size == 5 * 500 - 1
    assert np.array_equal(got, want)
