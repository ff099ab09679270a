"""The FRM estimator and the indices, on cases with a known answer.

Synthetic single-DOF primary (m = 950 kg, 23 Hz), driven by the reference chirp
(11 -> 35 Hz over 200 s, 160 N, soft start), integrated exactly (bilinear transform of the
continuous transfer function, far above the band at 2 kHz). Its analytic FRF is
H(r) = 1 / sqrt((1 - r^2)^2 + (2 zeta r)^2).
"""

import math

import numpy as np
import pytest
from scipy import signal

from satmd_tools.analysis import frm

M_KG, FN_HZ = 950.0, 23.0


def sdof_sweep(zeta, rate_hz=2000.0, dur_s=200.0, noise_m=0.0, seed=1):
    t = np.arange(int(dur_s * rate_hz)) / rate_hz
    phase = 2 * np.pi * (11.0 * t + 0.5 * (35.0 - 11.0) / dur_s * t * t)
    force = 160.0 * np.clip(t / 2.0, 0.0, 1.0) * np.sin(phase)
    wn = 2 * np.pi * FN_HZ
    b, a, _ = signal.cont2discrete(([1.0 / M_KG], [1.0, 2 * zeta * wn, wn * wn]),
                                   1.0 / rate_hz, method="bilinear")
    x = signal.lfilter(np.ravel(b), a, force)
    if noise_m:
        x = x + np.random.default_rng(seed).normal(0.0, noise_m, x.size)
    return force, x, M_KG * wn * wn


def analytic(r, zeta):
    return 1.0 / np.sqrt((1 - r * r) ** 2 + (2 * zeta * r) ** 2)


def test_h1_matches_analytic_sdof_5pct():
    zeta = 0.05
    f, x, k = sdof_sweep(zeta)
    a = frm.analyse(f, x, 2000.0, k, FN_HZ)
    peak = 1 / (2 * zeta * math.sqrt(1 - zeta ** 2))          # 10.0125
    r_peak = math.sqrt(1 - 2 * zeta ** 2)                    # 0.9975
    dr = 2000.0 / frm.NPERSEG / FN_HZ                         # bin spacing in r, 0.0106
    assert a.indices.I1 == pytest.approx(peak, rel=0.02)      # measured 9.87 (-1.5 %)
    assert abs(a.indices.r_peak - r_peak) <= dr
    r = np.linspace(0.5, 1.5, 20001)
    assert a.indices.I2 == pytest.approx(np.trapz(analytic(r, zeta), r), rel=0.01)
    # away from the peak the curve itself matches within 1 %
    off = ((a.r > 0.55) & (a.r < 0.85)) | ((a.r > 1.15) & (a.r < 1.45))
    np.testing.assert_allclose(a.H[off], analytic(a.r[off], zeta), rtol=0.01)
    assert a.analysis_rate_hz == 2000.0
    assert a.n_segments == 1 + (400000 - 8192) // 2048


def test_h1_phase_convention_displacement_over_force():
    # S_fx / S_ff, not its conjugate: below resonance in phase, above it in antiphase,
    # at resonance lagging by 90 degrees.
    f, x, k = sdof_sweep(0.05)
    est = frm.welch_h1(f, x, 2000.0)
    r = est.f_hz / FN_HZ
    ph = np.degrees(np.angle(est.h1))
    assert abs(ph[np.argmin(abs(r - 0.6))]) < 10
    assert abs(abs(ph[np.argmin(abs(r - 1.4))]) - 180) < 10
    assert ph[np.argmin(abs(r - 1.0))] == pytest.approx(-90, abs=10)


def test_h1_rejects_output_noise():
    # H1 is unbiased by noise on the output: add displacement noise at 20 % of the
    # static displacement F0/k and the indices move by < 1 %.
    zeta = 0.05
    f0, x0, k = sdof_sweep(zeta)
    clean = frm.analyse(f0, x0, 2000.0, k, FN_HZ).indices
    f1, x1, _ = sdof_sweep(zeta, noise_m=0.2 * 160.0 / k)
    noisy = frm.analyse(f1, x1, 2000.0, k, FN_HZ).indices
    assert noisy.I1 == pytest.approx(clean.I1, rel=0.01)
    assert noisy.I2 == pytest.approx(clean.I2, rel=0.01)


def test_bare_primary_1pct_peak_depends_on_rate():
    # The bare primary (zeta 1 %, true peak 50) has a half-power bandwidth of 0.46 Hz,
    # close to the 8192-point resolution: I2 is robust, I1 is smeared (docs/physics.md, indices).
    f, x, k = sdof_sweep(0.01)
    at2k = frm.analyse(f, x, 2000.0, k, FN_HZ).indices
    at1k = frm.analyse(f, x, 2000.0, k, FN_HZ, analysis_rate_hz=1000.0)
    r = np.linspace(0.5, 1.5, 200001)
    i2_true = np.trapz(analytic(r, 0.01), r)                  # 4.638
    assert at2k.I2 == pytest.approx(i2_true, rel=0.03)        # measured 4.535 (-2.2 %)
    assert 0.75 * 50 < at2k.I1 < 0.85 * 50                    # measured 39.4
    assert at1k.analysis_rate_hz == 1000.0
    assert at2k.I1 < at1k.indices.I1 < 50.0                   # finer bins: 46.1


def test_resample_keeps_indices_of_smooth_response():
    zeta = 0.05
    f, x, k = sdof_sweep(zeta, rate_hz=5000.0, dur_s=100.0)
    a = frm.analyse(f, x, 5000.0, k, FN_HZ, analysis_rate_hz=2000.0)
    assert a.analysis_rate_hz == 2000.0 and a.input_rate_hz == 5000.0
    assert a.indices.I1 == pytest.approx(10.0, rel=0.03)
    assert a.indices.I2 == pytest.approx(3.03, rel=0.01)


# ---- indices on hand-computable curves ----

def test_indices_linear_ramp_band_edges_between_bins():
    r = np.arange(0.0, 2.01, 0.3)          # bins at 0.3, 0.6, ..., 1.5, 1.8: edge 0.5 between
    H = 2.0 * r + 1.0
    idx = frm.indices(r, H)
    assert idx.I1 == pytest.approx(4.0)    # bin at r = 1.5
    assert idx.r_peak == pytest.approx(1.5)
    # exact integral of 2r + 1 over [0.5, 1.5] = (1.5^2 - 0.5^2) + 1 = 3
    assert idx.I2 == pytest.approx(3.0, rel=1e-12)


def test_indices_tent_and_rig_band():
    r = np.linspace(0.0, 2.0, 201)         # dr = 0.01, bins on the band edges
    H = np.maximum(0.0, 10.0 - 100.0 * np.abs(r - 1.0)) + 1.0   # tent of height 10 on 1
    idx = frm.indices(r, H)
    assert idx.I1 == pytest.approx(11.0)
    assert idx.r_peak == pytest.approx(1.0)
    assert idx.I2 == pytest.approx(1.0 * 1.0 + 0.5 * 0.2 * 10.0)   # 2.0
    rig = frm.indices(r, H, band=frm.RIG_BAND)
    assert rig.I2 == pytest.approx(0.8 + 1.0)
    assert rig.band == (0.6, 1.4)


def test_indices_peak_outside_band_is_ignored():
    r = np.linspace(0.0, 2.0, 201)
    H = np.ones_like(r)
    H[np.argmin(abs(r - 1.8))] = 99.0
    assert frm.indices(r, H).I1 == pytest.approx(1.0)


# ---- bad input: clear errors, no crash ----

def test_errors_name_the_problem():
    f, x, k = sdof_sweep(0.05, dur_s=10.0)
    x_bad = x.copy()
    x_bad[123] = np.nan
    with pytest.raises(frm.AnalysisError, match=r"x_m: non-finite value nan at sample 123"):
        frm.welch_h1(f, x_bad, 2000.0)
    with pytest.raises(frm.AnalysisError, match=r"too short: 4000 samples.*8192"):
        frm.welch_h1(f[:4000], x[:4000], 2000.0)
    with pytest.raises(frm.AnalysisError, match=r"differ in length"):
        frm.welch_h1(f, x[:-1], 2000.0)
    with pytest.raises(frm.AnalysisError, match=r"rate_hz: -5.0 out of range"):
        frm.welch_h1(f, x, -5.0)
    r = np.linspace(0.4, 1.6, 50)
    with pytest.raises(frm.AnalysisError, match=r"band \(0.2, 1.5\) lies outside"):
        frm.indices(r, np.ones_like(r), band=(0.2, 1.5))
    with pytest.raises(frm.AnalysisError, match=r"need 0 <= r_lo < r_hi"):
        frm.indices(r, np.ones_like(r), band=(1.2, 0.8))
    with pytest.raises(frm.AnalysisError, match=r"k_Npm: 0.0 out of range"):
        frm.analyse(f, x, 2000.0, 0.0, FN_HZ)


def test_rms_helpers():
    t = np.arange(0, 10, 1e-3)
    y = np.where(t < 5, 8e-3, 3.7e-3) * math.sqrt(2) * np.sin(2 * np.pi * 24.8 * t) + 1.0
    assert frm.steady_rms(t, y, 1.0, 5.0) == pytest.approx(8e-3, rel=1e-3)
    assert frm.steady_rms(t, y, 6.0) == pytest.approx(3.7e-3, rel=1e-3)
    tc, v = frm.windowed_rms(t, y, 1.0)
    assert len(tc) == 10
    assert v[0] == pytest.approx(8e-3, rel=1e-2) and v[-1] == pytest.approx(3.7e-3, rel=1e-2)
    with pytest.raises(frm.AnalysisError, match="holds 0 samples"):
        frm.steady_rms(t, y, 20.0)


def test_own_welch_agrees_with_scipy():
    # The estimator is numpy-only (fast start-up of ./satmd); scipy's Welch/CSD with the
    # same settings must give the same H1 and coherence.
    f, x, k = sdof_sweep(0.02, dur_s=60.0, noise_m=1e-7)
    est = frm.welch_h1(f, x, 2000.0)
    kw = dict(fs=2000.0, window="hann", nperseg=8192, noverlap=6144, detrend="constant")
    fr, pff = signal.welch(f, **kw)
    _, pxx = signal.welch(x, **kw)
    _, pfx = signal.csd(f, x, **kw)
    np.testing.assert_allclose(est.f_hz, fr, rtol=1e-12)
    band = (fr > 5) & (fr < 60)
    np.testing.assert_allclose(est.h1[band], (pfx / pff)[band], rtol=1e-9)
    np.testing.assert_allclose(est.coherence[band], (abs(pfx) ** 2 / (pff * pxx))[band],
                               rtol=1e-9)
