"""The indices of one run, from its columns and its rig-emu JSON: the one definition that
`./satmd eval`, the Python API, the persistent worker and the studies share.

    summarise(cols, meta, band=frm.DEFAULT_BAND, analysis_rate_hz=None) -> dict

I1, I2, r_peak only where the excitation covers the band (satmd_tools.analysis.excited;
otherwise indices_reason says why); the RMS and peak of the primary's displacement and
acceleration (over the steady part for a stationary force, x_rms_se_rel for a random one);
wall_s, sim_s, damper_power_W, on_fraction, failsafe_steps, accel_dead. The keys:
tools/README.md (`analysis/indices.py`).
"""

from __future__ import annotations

import math

from satmd_tools._lazy import numpy as np

from . import excited, frm, rundata


def primary_accel(cols, meta: dict) -> np.ndarray:
    """Primary acceleration x'' (m/s^2) from the equation of motion (docs/physics.md, the
    structure) at the written samples: m x'' = F - (k+ka) x - (c+ca) x' + ka xa + ca xa' - F_d.
    The written force and damper force are those of the step that ends at the row, so this
    is the emulator's x'' to a fraction of a step (within ~0.2 % RMS of d(x')/dt).
    KeyError when a column or a plant constant is missing."""
    p = meta["params"]
    w1 = 2.0 * math.pi * float(p["primary.freq_hz"])  # nominal: c and the TMD do not detune
    c = meta.get("c_Nspm", 2.0 * float(p["primary.zeta"]) * meta["m_kg"] * w1)
    ca = meta.get("ca_Nspm", 2.0 * float(p["tmd.zeta"]) * meta["ma_kg"] * w1 * float(p["tmd.beta"]))
    ka = meta["ka_Npm"]
    return (cols["force_N"] - (meta["k_Npm"] + ka) * cols["x_m"] - (c + ca) * cols["xd_mps"]
            + ka * cols["xa_m"] + ca * cols["xad_mps"] - cols["damper_force_N"]) / meta["m_kg"]


def analysis(cols, meta: dict, band=frm.DEFAULT_BAND, analysis_rate_hz=None,
             source: str = "rig-emu"):
    """frm.analyse of the run (None for a stepped sine, which has no FRM)."""
    params = meta.get("params", {})
    if excited.no_frm_reason(params) is not None:
        return None  # one or two tones, dwells: no FRM to estimate
    try:
        return frm.analyse(cols["force_N"], cols["x_m"], float(meta["analysis_rate_hz"]),
                           rundata._stiffness(meta, params, source),
                           rundata._primary_freq(params, source, meta),
                           band=band, analysis_rate_hz=analysis_rate_hz)
    except frm.AnalysisError:
        if params.get("excitation.kind") == "steps":
            return None
        raise


def summarise(cols, meta: dict, band=frm.DEFAULT_BAND, analysis_rate_hz=None,
              source: str = "rig-emu") -> dict:
    """The index dict of one run (module doc); cols maps column name -> array."""
    params = meta.get("params", {})
    a = analysis(cols, meta, band, analysis_rate_hz, source)
    j = excited.judge(cols, meta, a, frm._check_band(band), float(meta["analysis_rate_hz"]))
    d = _judged(j)
    d.update(response(cols, meta))
    if "Hs_max" in j:
        d.update(Hs_max=j["Hs_max"], Hs_r=j["Hs_r"])
    d.update(run_figures(meta))
    return d


def _judged(j: dict) -> dict:
    """The index keys of excited.judge's verdict j: I1, I2, r_peak, or indices_reason
    alone where the excitation gives neither index."""
    if j["note"] is not None and math.isnan(j["I1"]) and math.isnan(j["I2"]):
        return {"indices_reason": j["note"]}
    return {"I1": j["I1"], "I2": j["I2"], "r_peak": j["r_peak"]}


# what rig-emu serve's own analysis of a chirp gives (meta "analysis"), in summarise's order
WORKER_KEYS = ("I1", "I2", "r_peak", "x_rms_m", "x_peak_m", "a_rms_mps2", "a_peak_mps2")


def worker_analysed(meta: dict, band=frm.DEFAULT_BAND, analysis_rate_hz=None) -> bool:
    """Whether meta holds rig-emu serve's analysis ("analysis": true, a chirp) of this band
    at the data's own rate: what summarise would give, to ~1e-13 relative
    (satmd_emu/sweep_indices.hpp; tests/python/test_multirun.py holds it to 1e-12)."""
    a = meta.get("analysis")
    return (isinstance(a, dict) and "I1" in a and analysis_rate_hz is None
            and tuple(float(b) for b in band) == tuple(frm.DEFAULT_BAND))


def summarise_worker(meta: dict) -> dict:
    """summarise's dict of a run rig-emu serve analysed itself (worker_analysed): a sweep's
    (a chirp, an unbalance's run-up or run-down: "analysis": "all-kinds"), or a random
    force's, whose figures are over its steady part and whose I1/I2 stand only where its
    band covers the index band (excited.judge_band, as summarise judges it)."""
    a = meta["analysis"]
    if a.get("kind", "chirp") != "random":
        d = {k: float(a[k]) for k in WORKER_KEYS}
    else:
        j = excited.judge_band(meta, {"I1": float(a["I1"]), "I2": float(a["I2"]),
                                      "r_peak": float(a["r_peak"]), "note": None},
                               excited.excited_band_hz(None, meta.get("params", {}),
                                                       float(meta["analysis_rate_hz"])),
                               frm._check_band(frm.DEFAULT_BAND))
        d = _judged(j)
        se = a.get("x_rms_se_rel")
        d.update(x_rms_m=float(a["x_rms_m"]), x_peak_m=float(a["x_peak_m"]),
                 steady_from_s=float(a["steady_from_s"]),
                 x_rms_se_rel=math.nan if se is None else float(se),
                 a_rms_mps2=float(a["a_rms_mps2"]), a_peak_mps2=float(a["a_peak_mps2"]))
    d.update(run_figures(meta))
    return d


def run_figures(meta: dict) -> dict:
    """wall_s, sim_s and the counters' figures of summarise's dict."""
    d = {}
    for key in ("wall_s", "sim_s"):
        if key in meta:
            d[key] = float(meta[key])
    c = meta.get("counters", {})
    for key in ("damper_power_W", "on_fraction", "accel_dead"):
        if isinstance(c.get(key), (int, float)):
            d[key] = float(c[key])
    fs = (c.get("controller") or {}).get("failsafe_steps")
    if isinstance(fs, (int, float)):
        d["failsafe_steps"] = float(fs)
    return d


def batch_se_rel(x, n_batches: int = 20) -> float:
    """Relative standard error of RMS(x) from the spread of n_batches batch mean squares
    (half the mean square's, to first order); NaN when too short."""
    x = np.asarray(x, dtype=float)
    x = x - x.mean()
    m = x.size // n_batches
    if m < 10:
        return math.nan
    ms = np.mean(x[: m * n_batches].reshape(n_batches, m) ** 2, axis=1)
    return float(0.5 * np.std(ms, ddof=1) / math.sqrt(n_batches) / ms.mean()) if ms.mean() > 0 else math.nan


def response(cols, meta: dict) -> dict:
    """x_rms_m, x_peak_m, a_rms_mps2, a_peak_mps2 over the whole run (a sweep, a file) or
    its steady part (steady_from_s; x_rms_se_rel too for a random force)."""
    params = meta.get("params", {})
    x = np.asarray(cols["x_m"])
    st = excited.steady_mask(x.size, float(meta["analysis_rate_hz"]), params)
    sel = st[0] if st is not None and st[0].any() else slice(None)
    xs = x[sel]
    d = {"x_rms_m": frm.rms(xs), "x_peak_m": float(np.max(np.abs(xs)))}
    if st is not None:
        d["steady_from_s"] = float(st[1])
        if params.get("excitation.kind") == "random":
            d["x_rms_se_rel"] = batch_se_rel(xs)
    try:
        acc = primary_accel(cols, meta)[sel]
        d.update(a_rms_mps2=frm.rms(acc), a_peak_mps2=float(np.max(np.abs(acc))))
    except KeyError:
        pass
    return d
