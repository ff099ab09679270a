"""Honest indices: I1/I2 only where the excitation covers the band (a sweep, an unbalance
running up or down, a broadband random force); a sine, two tones, steps, a steady unbalance
and a narrow random force print none (absent, with indices_reason) and their RMS over the
steady part is the result. The unbalance force is m e Omega^2 on its speed profile."""

import math

import numpy as np
import pytest
from conftest import last_json, run_satmd

from satmd_tools.run import fastpath


def _eval(*sets, model="ref-op"):
    args = ["eval", "--model", model, "--json"]
    for s in sets:
        args += ["--set", s]
    p = run_satmd(*args)
    assert p.returncode == 0, p.stderr
    return last_json(p.stdout), p


@pytest.mark.parametrize("sets,why", [
    (("excitation.kind=sine", "excitation.duration_s=30"), "one tone excites no band"),
    (("excitation.kind=random", "excitation.band_lo_hz=20", "excitation.band_hi_hz=26",
      "excitation.duration_s=60"), "the force excites 20-26 Hz, not the whole band"),
])
def test_eval_of_a_sine_or_narrow_random_prints_no_indices(rig_emu, sets, why):
    d, p = _eval(*sets, model="fw-auto")
    assert "I1" not in d and "I2" not in d and "r_peak" not in d
    assert why in d["indices_reason"]
    assert d["x_rms_m"] > 1e-6 and d["a_rms_mps2"] > 0.01
    assert "I1" not in p.stderr  # no index in a warning either


@pytest.mark.parametrize("params,why", [
    ({"excitation.kind": "sine", "excitation.duration_s": 30, "excitation.amplitude2_n": 80},
     "two tones excite no band"),
    ({"excitation.kind": "unbalance", "excitation.speed_profile": "steady",
      "excitation.duration_s": 30}, "one tone excites no band"),
    ({"excitation.kind": "unbalance", "excitation.speed_profile": "steps",
      "excitation.steps": "20,23", "excitation.dwell_s": 10, "excitation.duration_s": 20}, "no FRM"),
    ({"excitation.kind": "steps", "excitation.steps": "20,23", "excitation.dwell_s": 10,
      "excitation.duration_s": 20}, "no FRM"),
])
def test_no_band_no_indices_on_every_path(rig_emu, params, why):
    d = fastpath.evaluate_indices("fw-auto", params)  # what studies and the suite read
    assert "I1" not in d and "I2" not in d and "r_peak" not in d
    assert why in d["indices_reason"]
    assert d["x_rms_m"] > 1e-6 and d["a_rms_mps2"] > 0.01


def test_sine_rms_is_over_the_steady_part(rig_emu):
    """The steady sine's x RMS is amplitude / sqrt 2 of the fitted steady response, not
    diluted by the ramp and the transient of the first seconds."""
    r = fastpath.evaluate_indices("ref-op", {"excitation.kind": "sine", "excitation.duration_s": 40,
                                             "excitation.ramp_s": 5}, want_series=True)
    assert r["steady_from_s"] == pytest.approx(5 + 10)
    t, x = r["series"]["t_s"], r["series"]["x_m"]
    sel = t >= 15
    w = 2 * math.pi * 23.0
    A = np.column_stack((np.cos(w * t[sel]), np.sin(w * t[sel]), np.ones(sel.sum())))
    c, *_ = np.linalg.lstsq(A, x[sel], rcond=None)
    assert r["x_rms_m"] == pytest.approx(math.hypot(c[0], c[1]) / math.sqrt(2), rel=0.01)
    assert r["x_rms_m"] > 1.03 * float(np.std(x))  # the whole run's RMS is lower (the ramp)


def test_broadband_random_reports_rms_beside_the_indices(rig_emu):
    d, _ = _eval("excitation.kind=random", "excitation.duration_s=200")
    assert 6.5 < d["I1"] < 8.0 and 2.9 < d["I2"] < 3.5  # ref-op's sweep: 7.26, 3.20
    assert d["x_rms_m"] > 0 and d["a_rms_mps2"] > 0
    assert 0 < d["x_rms_se_rel"] < 0.03
    assert "indices_reason" not in d


def test_sweeps_keep_their_indices(rig_emu):
    d = fastpath.evaluate_indices("ref-op", {})
    assert d["I1"] == pytest.approx(7.26, abs=0.05) and "indices_reason" not in d
    up = fastpath.evaluate_indices("ref-op", {"excitation.kind": "unbalance",
                                              "excitation.speed_profile": "up"})
    down = fastpath.evaluate_indices("ref-op", {"excitation.kind": "unbalance",
                                                "excitation.speed_profile": "down"})
    assert "steady_from_s" not in up  # a sweep's figures are over the whole run
    # ref-op is linear: the unbalance's f^2 force changes nothing in H
    assert up["I1"] == pytest.approx(d["I1"], rel=0.005)
    assert down["I1"] == pytest.approx(d["I1"], rel=0.005)


def test_analyze_of_a_sine_log_prints_no_indices(rig_emu, tmp_path):
    out = tmp_path / "keep"
    p = run_satmd("eval", "--model", "ref-op", "--set", "excitation.kind=sine",
                  "--set", "excitation.duration_s=20", "--keep", str(out))
    assert p.returncode == 0, p.stderr
    p = run_satmd("analyze", str(out / "ref-op"), "--json", "--plot", "none")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    d = d[0] if isinstance(d, list) else d
    assert "I1" not in d and "I2" not in d and "one tone" in d["indices_reason"]
    assert d["x_rms_m"] > 0
    import contextlib
    import io

    from satmd_tools.cli import results
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        results.print_one(d)  # the text form analyze and eval print
    assert "no I1/I2" in buf.getvalue() and "I1 " not in buf.getvalue()


def test_unbalance_force_is_me_omega_squared(rig_emu):
    """The written force of a run-up: envelope m e (2 pi f(t))^2 with f(t) linear 11 -> 35 Hz."""
    me = 0.01
    r = fastpath.evaluate_indices("ref-op", {"excitation.kind": "unbalance", "excitation.me_kgm": me,
                                             "excitation.duration_s": 24, "excitation.ramp_s": 0},
                                  want_series=True)
    t, f = r["series"]["t_s"], r["series"]["force_N"]
    phase = 2 * math.pi * (11 * t + 0.5 * 1.0 * t * t)
    expect = me * (2 * math.pi * (11 + t)) ** 2 * np.sin(phase)
    assert np.max(np.abs(f - expect)) < 1e-6 * np.max(np.abs(expect))
    assert np.max(np.abs(f[t > 23.5])) == pytest.approx(me * (2 * math.pi * 35) ** 2, rel=0.01)
