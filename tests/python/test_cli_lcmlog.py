"""./satmd analyze LOG.lcm: an lcm-logger-format log (written here with lcm.EventLog and
the lcm-gen Python types from msgs/) gives the same indices as the in-memory series,
with lost / repeated batches and foreign events counted, not fatal."""

import os

import lcm
import numpy as np
import pytest

from conftest import ROOT, last_json, run_satmd
from test_frm import FN_HZ, M_KG, sdof_sweep

from satmd_tools.analysis import frm, lcmlog, rundata
import log_writer


@pytest.fixture(scope="module")
def sdof_run():
    f, x, k = sdof_sweep(0.05, dur_s=40.0)
    n = f.size
    cols = {c: np.zeros(n) for c in lcmlog.TRUTH_COLUMNS}
    cols["t_s"] = np.arange(n) / 2000.0
    cols["force_N"], cols["x_m"] = f, x
    meta = {"params": {"primary.mass": M_KG, "primary.freq_hz": FN_HZ}, "counters": {"x": 1}}
    return rundata.RunData("sdof-lcm", cols, 2000.0, k, FN_HZ, meta, "synthetic")


@pytest.fixture(scope="module")
def types_ok():
    try:
        lcmlog.load_types()
    except rundata.RunDataError as e:
        pytest.fail(str(e))


def test_log_roundtrip_matches_series(tmp_path, sdof_run, types_ok):
    log = str(tmp_path / "sdof.lcm")
    log_writer.write_run(log, sdof_run)
    back = lcmlog.load(log)
    np.testing.assert_array_equal(back["x_m"], sdof_run["x_m"])
    assert back.model == "sdof-lcm" and back.k_Npm == sdof_run.k_Npm
    assert back.meta["log"]["samples_interpolated"] == 0
    want = frm.analyse(sdof_run["force_N"], sdof_run["x_m"], 2000.0, sdof_run.k_Npm, FN_HZ)
    p = run_satmd("analyze", log, "--json")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    assert d["I1"] == pytest.approx(want.indices.I1, rel=1e-12)
    assert d["I2"] == pytest.approx(want.indices.I2, rel=1e-12)
    assert d["model"] == "sdof-lcm" and d["analysis_rate_hz"] == 2000.0
    assert os.path.isfile(d["plot"])


def test_log_with_loss_duplicates_and_foreign_events(tmp_path, sdof_run, types_ok):
    log = str(tmp_path / "lossy.lcm")
    log_writer.write_run(log, sdof_run, drop_batches={100, 3000, 3001}, repeat_batches={7, 42})
    # a foreign event (unknown fingerprint): EventLog cannot append, so concatenate a
    # second log file (lcm-logger logs are plain sequences of event records)
    junk = str(tmp_path / "junk.lcm")
    w = lcm.EventLog(junk, "w", overwrite=True)
    w.write_event(1, "OTHER", b"\x01" * 16)
    w.close()
    with open(log, "ab") as fh, open(junk, "rb") as j:
        fh.write(j.read())
    run = lcmlog.load(log)
    c = run.meta["log"]
    assert c["truth_duplicates_dropped"] == 2
    assert c["samples_interpolated"] == 3 * 4
    assert c["gaps"] == 2 and c["longest_gap_samples"] == 8 and c["gaps_long"] == 0
    assert c["unknown_type"] == 1 and c["by_channel"]["OTHER"] == 1
    clean = frm.analyse(sdof_run["force_N"], sdof_run["x_m"], 2000.0, sdof_run.k_Npm, FN_HZ)
    lossy = frm.analyse(run["force_N"], run["x_m"], 2000.0, run.k_Npm, FN_HZ)
    assert lossy.indices.I1 == pytest.approx(clean.indices.I1, rel=0.005)
    assert lossy.indices.I2 == pytest.approx(clean.indices.I2, rel=0.005)


def test_log_too_lossy_or_empty_is_a_clear_error(tmp_path, sdof_run, types_ok):
    log = str(tmp_path / "holes.lcm")
    log_writer.write_run(log, sdof_run, drop_batches=set(range(1000, 1600)))
    p = run_satmd("analyze", log)
    assert p.returncode == 2
    assert len(p.stderr.splitlines()) == 1, p.stderr
    assert "2400 of 80000 samples missing in 1 gaps" in p.stderr
    assert "the longest 2400 samples (1.2 s after t = 2.00 s)" in p.stderr
    p = run_satmd("analyze", log, "--allow-gaps", "--json", "--plot", "none")
    assert p.returncode == 0, p.stderr
    assert "not reliable" in p.stderr and last_json(p.stdout)["warnings"]
    empty = str(tmp_path / "empty.lcm")
    w = lcm.EventLog(empty, "w", overwrite=True)
    w.write_event(1, "OTHER", b"\x00" * 8)
    w.close()
    p = run_satmd("analyze", empty)
    assert p.returncode == 2 and "no run_info message" in p.stderr
    notlog = tmp_path / "garbage.lcm"
    notlog.write_bytes(b"this is not a log at all" * 10)
    p = run_satmd("analyze", str(notlog))
    assert p.returncode == 2 and "garbage.lcm" in p.stderr, p.stderr


def test_log_rms_per_controller_setting(tmp_path, types_ok):
    # A fixed-frequency run whose controller setting changes at t = 20 s (ctrl_status
    # in the log names the frame): the RMS is reported per setting, after settling.
    rate, n = 2000.0, 80000
    t = np.arange(n) / rate
    amp = np.where(t < 20.0, 8e-3, 3.7e-3) * np.sqrt(2)          # RMS 8 -> 3.7 mm/s
    xd = amp * np.sin(2 * np.pi * 24.8 * t)
    cols = {c: np.zeros(n) for c in lcmlog.TRUTH_COLUMNS}
    cols.update(t_s=t, xd_mps=xd, x_m=-amp / (2 * np.pi * 24.8) * np.cos(2 * np.pi * 24.8 * t),
                force_N=160 * np.sin(2 * np.pi * 24.8 * t))
    params = {"primary.mass": M_KG, "primary.freq_hz": FN_HZ, "excitation.kind": "sine",
              "excitation.freq_hz": 24.8}
    k = M_KG * (2 * np.pi * FN_HZ) ** 2  # the parameters' own stiffness (analyze checks it)
    run = rundata.RunData("live-w", cols, rate, k, FN_HZ, {"params": params}, "synthetic")
    log = str(tmp_path / "live.lcm")
    # status every 100 frames; w goes 5000 -> 115 with the frame ending at t = 20 s
    status = {b: (3, 5000.0 if b < 10000 else 115.0) for b in range(99, n // 4, 100)}
    log_writer.write_run(log, run, status=status)
    p = run_satmd("analyze", log, "--json", "--plot", "none")
    assert p.returncode == 0, p.stderr
    spans = last_json(p.stdout)["rms"]["spans"]
    assert [(s["law"], s["w_per_s"]) for s in spans] == [("davbg", 5000.0), ("davbg", 115.0)]
    assert spans[1]["t_from_s"] == pytest.approx(20.0, abs=0.06)     # status every 50 ms
    assert spans[0]["xd_rms_mps"] == pytest.approx(8e-3, rel=1e-3)
    assert spans[1]["xd_rms_mps"] == pytest.approx(3.7e-3, rel=1e-2)
    p = run_satmd("analyze", log)
    assert "5000" in p.stdout and "115" in p.stdout and "3.700" in p.stdout
    png = tmp_path / "live.rms.png"          # a fixed-frequency run plots RMS against time
    assert png.stat().st_size > 10_000


def test_vectorised_decode_equals_generated_decoder(tmp_path, sdof_run, types_ok):
    # The reader views rig_truth payloads as numpy records (layout from the generated
    # class's metadata); it must agree with the generated decode() field by field.
    log = str(tmp_path / "v.lcm")
    log_writer.write_run(log, sdof_run, batch=5)
    payloads = [ev.data for ev in lcm.EventLog(log, "r") if ev.channel == "SATMD_TRUTH"]
    cls = lcmlog.by_name(lcmlog.load_types(), "rig_truth")
    fast = lcmlog._decode_group_fast(cls, len(payloads[0]), payloads[:-1])
    (slow,) = lcmlog._decode_group_slow(cls, payloads[:-1], {"decode_errors": 0})
    for name in cls.__slots__:
        np.testing.assert_array_equal(fast[name], slow[name])
    assert fast["t_s"].shape == (len(payloads) - 1, 5)


def test_rig_emu_log_gives_the_same_indices_as_its_npy(rig_emu, tmp_path, types_ok):
    # A log written by the emulator itself (rig-emu run --lcm-log) analyses exactly
    # like the .npy pair of the same run.
    import subprocess
    prefix = str(tmp_path / "fw")
    subprocess.run([rig_emu, "run", "--model", "fw-davbg", "--set", "excitation.duration_s=30",
                    "--out", prefix, "--lcm-log", prefix + ".lcm", "--quiet"], check=True,
                   capture_output=True)
    a = last_json(run_satmd("analyze", prefix + ".lcm", "--json", "--plot", "none").stdout)
    b = last_json(run_satmd("analyze", prefix + ".npy", "--json", "--plot", "none").stdout)
    assert a["model"] == b["model"] == "fw-davbg"
    assert a["I1"] == b["I1"] and a["I2"] == b["I2"]
    assert a["params"] == b["params"] and a["k_Npm"] == b["k_Npm"]
