"""Frequency response magnitude (FRM) and the performance indices I1 / I2 (docs/physics.md,
indices): a Welch H1 estimate (8192-point segments, Hann, 75 % overlap) of the primary's
displacement over the static F0/k against r = f / f_primary, then I1 = max H and
I2 = integral H dr over the band (default 0.5 <= r <= 1.5).

I1, a peak, depends on the rate the series is sampled at (the bins are rate/8192 apart;
the published numbers correspond to 2-2.5 kHz): everything here reports the analysis rate
it used, and `analyse` can resample a series to a chosen rate first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

from satmd_tools._lazy import numpy as np

NPERSEG = 8192
OVERLAP = 0.75
WINDOW = "hann"
DEFAULT_BAND = (0.5, 1.5)
RIG_BAND = (0.6, 1.4)
DEFAULT_ANALYSIS_RATE_HZ = 2000.0


class AnalysisError(ValueError):
    """Input the analysis cannot use; the message names what, which value and what is allowed."""


@dataclass
class FrmEstimate:
    """A Welch H1 estimate: raw complex H1 (m/N) at f_hz, and the coherence."""

    f_hz: np.ndarray
    h1: np.ndarray
    coherence: np.ndarray
    rate_hz: float
    nperseg: int
    n_segments: int


@dataclass
class Indices:
    I1: float
    I2: float
    r_peak: float
    band: tuple = DEFAULT_BAND

    def as_dict(self) -> dict:
        return {"I1": self.I1, "I2": self.I2, "r_peak": self.r_peak, "band": list(self.band)}


@dataclass
class Analysis:
    """Everything `analyse` found: the normalised curve and its indices."""

    r: np.ndarray
    H: np.ndarray
    coherence: np.ndarray
    indices: Indices
    analysis_rate_hz: float
    input_rate_hz: float
    n_segments: int
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        d = self.indices.as_dict()
        d.update(analysis_rate_hz=self.analysis_rate_hz, input_rate_hz=self.input_rate_hz,
                 n_segments=self.n_segments, nperseg=NPERSEG)
        d.update(self.extra)
        return d


def _check_series(name: str, y) -> np.ndarray:
    a = np.asarray(y, dtype=float)
    if a.ndim != 1:
        raise AnalysisError(f"{name}: expected a 1-D series, got shape {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        i = int(np.argmax(bad))
        raise AnalysisError(f"{name}: non-finite value {a[i]} at sample {i} "
                            f"({int(bad.sum())} of {a.size} samples); all must be finite")
    return a


def _check_positive(name: str, v: float) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise AnalysisError(f"{name}: {v!r} is not a number; must be > 0") from None
    if not math.isfinite(v) or v <= 0.0:
        raise AnalysisError(f"{name}: {v} out of range; must be finite and > 0")
    return v


def welch_sums(a, b, nperseg: int, overlap: float = OVERLAP):
    """Welch's segment sums of the pair (a, b): periodic ("DFT-even") Hann window, each
    segment's mean removed, segments every nperseg - round(overlap * nperseg) samples.
    Returns (S_aa, S_bb, S_ab, n_seg, win): the one-sided raw products summed over the
    segments (S_ab = sum conj(A) B), unscaled. No checks: the caller's (welch_h1's)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    noverlap = int(round(overlap * nperseg))
    step = nperseg - noverlap
    n_seg = 1 + (a.size - nperseg) // step
    # Scale factors (window power, rate, one-sided doubling) cancel in H1 and the
    # coherence, so welch_h1 uses the averaged raw products directly.
    win = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nperseg) / nperseg)
    s_aa = np.zeros(nperseg // 2 + 1)
    s_bb = np.zeros(nperseg // 2 + 1)
    s_ab = np.zeros(nperseg // 2 + 1, dtype=complex)
    segs_a = np.lib.stride_tricks.sliding_window_view(a, nperseg)[::step][:n_seg]
    segs_b = np.lib.stride_tricks.sliding_window_view(b, nperseg)[::step][:n_seg]
    chunk = 32  # segments per FFT batch: bounded memory (32 x 8192 complex = 4 MB)
    for i in range(0, n_seg, chunk):
        ba = segs_a[i:i + chunk]
        bb = segs_b[i:i + chunk]
        A = np.fft.rfft((ba - ba.mean(axis=1, keepdims=True)) * win, axis=1)
        B = np.fft.rfft((bb - bb.mean(axis=1, keepdims=True)) * win, axis=1)
        s_aa += np.sum(A.real ** 2 + A.imag ** 2, axis=0)
        s_bb += np.sum(B.real ** 2 + B.imag ** 2, axis=0)
        s_ab += np.sum(np.conj(A) * B, axis=0)
    return s_aa, s_bb, s_ab, n_seg, win


def welch_densities(a, b, rate_hz: float, nperseg: int, overlap: float = 0.5):
    """(f, P_aa, P_bb, P_ab): one-sided (cross) spectral densities [unit^2/Hz] of a and b
    from one pass of welch_sums, scaled as scipy.signal.csd / welch give them with their
    defaults (overlap 0.5); numpy only, for where scipy is not (the dashboard's bridge)."""
    s_aa, s_bb, s_ab, n_seg, win = welch_sums(a, b, nperseg, overlap)
    scale = 1.0 / (n_seg * rate_hz * np.sum(win * win))
    inner = slice(1, -1 if nperseg % 2 == 0 else None)  # not DC, nor Nyquist if present
    out = []
    for s in (s_aa, s_bb, s_ab):
        p = s * scale
        p[inner] *= 2.0
        out.append(p)
    return (np.fft.rfftfreq(nperseg, 1.0 / rate_hz), *out)


def welch_h1(force_N, x_m, rate_hz: float, nperseg: int = NPERSEG,
             overlap: float = OVERLAP, window: str = WINDOW) -> FrmEstimate:
    """H1 = S_fx / S_ff of displacement x_m to force force_N, both sampled at rate_hz."""
    f = _check_series("force_N", force_N)
    x = _check_series("x_m", x_m)
    rate_hz = _check_positive("rate_hz", rate_hz)
    if f.size != x.size:
        raise AnalysisError(f"force_N and x_m differ in length: {f.size} vs {x.size} samples")
    if not 0.0 <= overlap < 1.0:
        raise AnalysisError(f"overlap: {overlap} out of range [0, 1)")
    if f.size < nperseg:
        raise AnalysisError(f"series too short: {f.size} samples, the {nperseg}-point "
                            f"estimate needs at least {nperseg} "
                            f"({nperseg / rate_hz:.2f} s at {rate_hz:g} Hz)")
    if window != "hann":
        raise AnalysisError(f"window: '{window}' not supported; only 'hann'")
    s_ff, s_xx, s_fx, n_seg, _ = welch_sums(f, x, nperseg, overlap)
    fr = np.arange(nperseg // 2 + 1) * (rate_hz / nperseg)
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = np.where(s_ff > 0, s_fx / s_ff, np.nan)
        coh = np.where((s_ff > 0) & (s_xx > 0), np.abs(s_fx) ** 2 / (s_ff * s_xx), np.nan)
    return FrmEstimate(fr, h1, coh, rate_hz, nperseg, n_seg)


def normalise(est: FrmEstimate, k_Npm: float, f_primary_hz: float):
    """(r, H): r = f / f_primary, H = |H1| * k (dynamic amplification over the static F0/k)."""
    k_Npm = _check_positive("k_Npm", k_Npm)
    f_primary_hz = _check_positive("f_primary_hz", f_primary_hz)
    return est.f_hz / f_primary_hz, np.abs(est.h1) * k_Npm


def _check_band(band) -> tuple:
    try:
        lo, hi = (float(band[0]), float(band[1]))
    except (TypeError, ValueError, IndexError):
        raise AnalysisError(f"band: {band!r} is not a pair of numbers (r_lo, r_hi)") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0.0 or hi <= lo:
        raise AnalysisError(f"band: ({lo}, {hi}) invalid; need 0 <= r_lo < r_hi, finite")
    return lo, hi


def indices(r, H, band=DEFAULT_BAND) -> Indices:
    """I1 = max H over the band, I2 = trapezoid integral of H dr over the band.

    The integral runs exactly from r_lo to r_hi: where an edge falls between two
    frequency bins, H there is interpolated linearly. I1 is the largest bin inside the band.
    """
    r = _check_series("r", r)
    H = np.asarray(H, dtype=float)
    if H.shape != r.shape:
        raise AnalysisError(f"r and H differ in shape: {r.shape} vs {H.shape}")
    if r.size < 2 or np.any(np.diff(r) <= 0):
        raise AnalysisError("r must be strictly increasing with at least 2 points")
    lo, hi = _check_band(band)
    if lo < r[0] or hi > r[-1]:
        raise AnalysisError(f"band ({lo}, {hi}) lies outside the data, which covers "
                            f"r in [{r[0]:.4g}, {r[-1]:.4g}]")
    inside = (r >= lo) & (r <= hi)
    if inside.sum() < 2:
        raise AnalysisError(f"band ({lo}, {hi}) holds {int(inside.sum())} frequency bins; "
                            f"need at least 2 (bin spacing dr = {r[1] - r[0]:.4g})")
    rb, hb = r[inside], H[inside]
    if not np.all(np.isfinite(hb)):
        i = int(np.argmax(~np.isfinite(hb)))
        raise AnalysisError(f"H is not finite ({hb[i]}) at r = {rb[i]:.4g} inside the band "
                            f"(force spectrum zero there?)")
    ip = int(np.argmax(hb))
    i1 = float(hb[ip])
    if rb[0] > lo:
        rb = np.concatenate(([lo], rb))
        hb = np.concatenate(([np.interp(lo, r, H)], hb))
    if rb[-1] < hi:
        rb = np.concatenate((rb, [hi]))
        hb = np.concatenate((hb, [np.interp(hi, r, H)]))
    i2 = float(np.sum(0.5 * (hb[1:] + hb[:-1]) * np.diff(rb)))
    return Indices(i1, i2, float(r[inside][ip]), (lo, hi))


def resample(y, rate_in_hz: float, rate_out_hz: float, max_den: int = 1000) -> np.ndarray:
    """Polyphase resampling of a uniformly sampled series to rate_out_hz.

    The ratio is approximated by a fraction with denominator <= max_den; the caller
    reports the exact rate that results (see `resampled_rate`).
    """
    y = np.asarray(y, dtype=float)
    fr = Fraction(rate_out_hz / rate_in_hz).limit_denominator(max_den)
    if fr == 1:
        return y
    from scipy import signal  # only here: importing scipy.signal costs ~0.5 s per command
    return signal.resample_poly(y, fr.numerator, fr.denominator)


def resampled_rate(rate_in_hz: float, rate_out_hz: float, max_den: int = 1000) -> float:
    fr = Fraction(rate_out_hz / rate_in_hz).limit_denominator(max_den)
    return rate_in_hz * fr.numerator / fr.denominator


def analyse(force_N, x_m, rate_hz: float, k_Npm: float, f_primary_hz: float,
            band=DEFAULT_BAND, analysis_rate_hz: float | None = None) -> Analysis:
    """The whole chain: optional resampling, H1, normalisation, indices.

    analysis_rate_hz None analyses at the rate the data comes at.
    """
    rate_hz = _check_positive("rate_hz", rate_hz)
    f = _check_series("force_N", force_N)
    x = _check_series("x_m", x_m)
    band = _check_band(band)
    used = rate_hz
    if analysis_rate_hz is not None:
        analysis_rate_hz = _check_positive("analysis_rate_hz", analysis_rate_hz)
        if abs(analysis_rate_hz - rate_hz) > 1e-9 * rate_hz:
            f = resample(f, rate_hz, analysis_rate_hz)
            x = resample(x, rate_hz, analysis_rate_hz)
            used = resampled_rate(rate_hz, analysis_rate_hz)
    est = welch_h1(f, x, used)
    r, H = normalise(est, k_Npm, f_primary_hz)
    idx = indices(r, H, band)
    return Analysis(r, H, est.coherence, idx, used, rate_hz, est.n_segments)


# ---- steady-state RMS helpers (for logs of fixed-frequency runs, e.g. a live w change) ----

def rms(y, remove_mean: bool = True) -> float:
    a = _check_series("y", y)
    if a.size == 0:
        raise AnalysisError("rms of an empty series")
    if remove_mean:
        a = a - a.mean()
    return float(np.sqrt(np.mean(a * a)))


def steady_rms(t_s, y, t_from_s: float, t_to_s: float | None = None,
               remove_mean: bool = True) -> float:
    """RMS of y over t_from_s <= t < t_to_s (after the transient has settled)."""
    t = _check_series("t_s", t_s)
    a = _check_series("y", y)
    if t.size != a.size:
        raise AnalysisError(f"t_s and y differ in length: {t.size} vs {a.size}")
    hi = np.inf if t_to_s is None else t_to_s
    sel = (t >= t_from_s) & (t < hi)
    if sel.sum() < 2:
        raise AnalysisError(f"window [{t_from_s}, {t_to_s}) s holds {int(sel.sum())} samples; "
                            f"the data covers [{t[0]:.4g}, {t[-1]:.4g}] s")
    return rms(a[sel], remove_mean)


def windowed_rms(t_s, y, window_s: float, remove_mean: bool = True):
    """RMS over consecutive non-overlapping windows: (t_centre_s, rms) arrays."""
    t = _check_series("t_s", t_s)
    a = _check_series("y", y)
    window_s = _check_positive("window_s", window_s)
    if t.size != a.size:
        raise AnalysisError(f"t_s and y differ in length: {t.size} vs {a.size}")
    if t.size < 2:
        raise AnalysisError("windowed_rms needs at least 2 samples")
    edges = np.arange(t[0], t[-1] + window_s, window_s)
    centres, values = [], []
    idx = np.searchsorted(t, edges)
    for i0, i1 in zip(idx[:-1], idx[1:]):
        if i1 - i0 >= 2:
            centres.append(0.5 * (t[i0] + t[i1 - 1]))
            values.append(rms(a[i0:i1], remove_mean))
    return np.array(centres), np.array(values)


def segment_rms(t_s, y, t_edges_s, settle_s: float = 3.0, remove_mean: bool = True) -> list:
    """Steady RMS of y in each span between consecutive edges, skipping settle_s after each
    edge (the transient of a parameter change). Returns [(t_from, t_to, rms or None)];
    None where a span is shorter than its settling time."""
    t = _check_series("t_s", t_s)
    edges = list(t_edges_s)
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        lo = a + settle_s
        sel = (t >= lo) & (t < b)
        out.append((a, b, rms(np.asarray(y)[sel], remove_mean) if sel.sum() >= 2 else None))
    return out
