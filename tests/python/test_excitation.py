"""Excitation kinds through the analysis: a down-sweep, a stepped sine, a random force and a
force file give the indices the up-sweep gives where they should, and say when they cannot."""

import math

import numpy as np
import pytest
from conftest import last_json, run_satmd

from satmd_tools.run import fastpath

RANDOM = {"excitation.kind": "random", "excitation.band_lo_hz": 11, "excitation.band_hi_hz": 35,
          "excitation.rms_n": 113}


@pytest.fixture(scope="module")
def up_op(rig_emu):
    return fastpath.evaluate_indices("ref-op", {}, want_series=True)


@pytest.mark.parametrize("model,tol", [("ref-op", 0.005), ("ref-isa", 0.03)])
def test_down_sweep_within_a_few_percent_of_up(rig_emu, model, tol):
    up = fastpath.evaluate_indices(model, {})
    down = fastpath.evaluate_indices(model, {"excitation.f_start": 35, "excitation.f_stop": 11})
    assert down["I1"] == pytest.approx(up["I1"], rel=tol)
    assert down["I2"] == pytest.approx(up["I2"], rel=tol)


def test_random_force_has_its_rms_and_band(rig_emu):
    r = fastpath.evaluate_indices("ref-op", RANDOM, want_series=True)
    t, f = r["series"]["t_s"], r["series"]["force_N"]
    assert np.std(f[t > 2]) == pytest.approx(113, rel=0.02)
    F = np.abs(np.fft.rfft(f[t > 2])) ** 2
    fr = np.fft.rfftfreq(int(np.sum(t > 2)), t[1] - t[0])
    assert F[(fr >= 11) & (fr <= 35)].sum() / F[1:].sum() > 0.99


def test_random_frm_of_the_linear_tmd_is_the_sweep_one(rig_emu, up_op):
    """ref-op is linear: the H1 of a broadband force is the sweep's FRM."""
    r = fastpath.evaluate_indices("ref-op", RANDOM)
    assert r["I1"] == pytest.approx(up_op["I1"], rel=0.02)
    assert r["I2"] == pytest.approx(up_op["I2"], rel=0.02)
    assert r["x_rms_m"] > 0 and r["a_rms_mps2"] > 0 and r["a_peak_mps2"] > 2 * r["a_rms_mps2"]


def test_random_indices_only_where_the_band_supports_them(rig_emu):
    # a band around the resonance but not over the index band: no I1/I2 at all, a reason
    part = fastpath.evaluate_indices("ref-op", {**RANDOM, "excitation.band_lo_hz": 15,
                                                "excitation.band_hi_hz": 30})
    assert "I1" not in part and "I2" not in part and "15-30 Hz" in part["indices_reason"]
    off = fastpath.evaluate_indices("ref-op", {**RANDOM, "excitation.band_lo_hz": 5,
                                               "excitation.band_hi_hz": 15})
    assert "I1" not in off and "I2" not in off and off["x_rms_m"] > 0


def test_steps_give_the_sweep_response_per_dwell(rig_emu, up_op):
    steps = "0:20,20:22,40:23,60:24,80:26"
    p = run_satmd("eval", "--model", "ref-op", "--json", "--set", "excitation.kind=steps",
                  "--set", f"excitation.steps={steps}", "--set", "excitation.duration_s=100")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    assert "I1" not in d and "I2" not in d and "no FRM" in d["indices_reason"]
    s = up_op["series"]
    # the sweep's FRM at the dwell frequencies, from the same analysis
    from satmd_tools.analysis import frm
    meta, _ = fastpath.run_columns("ref-op", {"excitation.duration_s": 0.01}, series=())
    a = frm.analyse(s["force_N"], s["x_m"], 2000.0, meta["k_Npm"], 23.0)
    for st in d["steps"]:
        assert st["H"] == pytest.approx(np.interp(st["r"], a.r, a.H), rel=0.03), st
    assert d["Hs_max"] == max(st["H"] for st in d["steps"])


def test_file_force_reproduces_the_run(rig_emu, up_op, tmp_path):
    """The sweep's own force written to a file and played back gives the sweep's indices."""
    s = up_op["series"]
    np.save(tmp_path / "f.npy", np.column_stack((s["t_s"], s["force_N"])))
    r = fastpath.evaluate_indices("ref-op", {"excitation.kind": "file",
                                             "excitation.file": str(tmp_path / "f.npy")},
                                  want_series=True)
    assert np.max(np.abs(r["series"]["force_N"] - s["force_N"])) < 1e-8  # of 160 N
    assert r["I1"] == pytest.approx(up_op["I1"], rel=1e-3)
    np.savetxt(tmp_path / "f.csv", s["force_N"][:4000], header="force_N")
    c = fastpath.evaluate_indices("ref-op", {"excitation.kind": "file", "excitation.file_rate_hz": 2000,
                                             "excitation.file": str(tmp_path / "f.csv"),
                                             "excitation.duration_s": 5}, want_series=True)
    assert np.allclose(c["series"]["force_N"][:4000], s["force_N"][:4000], atol=1e-9, rtol=0)
    assert "I2" not in c and "indices_reason" in c  # 5 s: too short to call the band excited


def test_bad_file_is_a_clear_error(rig_emu, tmp_path):
    (tmp_path / "bad.csv").write_text("0,1\n0.1,2\n0.25,3\n")
    p = run_satmd("eval", "--model", "ref-op", "--set", "excitation.kind=file",
                  "--set", f"excitation.file={tmp_path / 'bad.csv'}")
    assert p.returncode != 0
    assert "excitation.file=" in p.stderr and "time column not uniform at sample 1" in p.stderr


def test_relative_file_path_read_by_any_worker(rig_emu, tmp_path, monkeypatch):
    np.savetxt(tmp_path / "f.csv", 100 * np.sin(np.arange(20000) * 0.07))
    monkeypatch.chdir(tmp_path)  # the persistent worker started elsewhere
    r = fastpath.evaluate_indices("ref-op", {"excitation.kind": "file", "excitation.file": "f.csv",
                                             "excitation.file_rate_hz": 2000,
                                             "excitation.duration_s": 10})
    assert r["x_rms_m"] > 0
