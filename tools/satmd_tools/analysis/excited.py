"""Which indices a run's excitation supports (docs/physics.md, indices), the steady part
of a run whose force is stationary, and the steady response of a stepped sine.

    judge(cols, meta, analysis, band, rate_hz) -> dict
    steady_mask(n_rows, rate_hz, params) -> (mask, from_s) or None (a sweep)

The FRM indices need a force that excites the whole index band: a sweep, or a random force
or force file whose band covers it. Otherwise I1/I2 are NaN (absent from `eval --json`),
`note` (`indices_reason`) says why and the RMS over the steady part is the result; a
stepped sine also lists per dwell H = |x| k / F0 over its second half (`steps`, Hs_max).
"""

from __future__ import annotations

import math

from satmd_tools._lazy import numpy as np

from . import frm, rundata

PSD_FLOOR = 1e-3  # a file's force excites the bins within 30 dB of its strongest


def excited_band_hz(cols, params: dict, rate_hz: float):
    """(lo, hi) Hz the force excites, or None for the sinusoidal kinds."""
    kind = params.get("excitation.kind", "chirp")
    if kind == "random":
        return float(params["excitation.band_lo_hz"]), float(params["excitation.band_hi_hz"])
    if kind != "file":
        return None
    f = np.asarray(cols["force_N"], dtype=float)
    n = min(frm.NPERSEG, f.size)
    segs = f[: (f.size // n) * n].reshape(-1, n)
    psd = np.mean(np.abs(np.fft.rfft(segs - segs.mean(axis=1, keepdims=True), axis=1)) ** 2, axis=0)
    psd[0] = 0.0
    on = np.nonzero(psd >= PSD_FLOOR * psd.max())[0] if psd.max() > 0 else []
    if len(on) == 0:
        return 0.0, 0.0
    df = rate_hz / n
    return float(on[0] * df), float(on[-1] * df)


def phase_law(params: dict) -> str:
    """The kind whose phase law the force follows: an unbalance runs up or down as a chirp,
    dwells as a sine, steps as kind steps."""
    kind = params.get("excitation.kind", "chirp")
    if kind != "unbalance":
        return kind
    return {"steady": "sine", "steps": "steps"}.get(params.get("excitation.speed_profile", "up"),
                                                       "chirp")


def no_frm_reason(params: dict):
    """Why the excitation cannot give an FRM over a band whatever the band (one or two
    tones, dwells), or None (a sweep, a random force or a file: judged on their band)."""
    kind = params.get("excitation.kind", "chirp")
    law = phase_law(params)
    what = (f"excitation.kind={kind}" if kind != "unbalance"
            else f"excitation.kind=unbalance, speed_profile={params.get('excitation.speed_profile')}")
    if law == "sine":
        tones = ("two tones excite" if float(params.get("excitation.amplitude2_n", 0) or 0) > 0
                 else "one tone excites")
        return (f"{what}: {tones} no band: no I1/I2; the RMS over the steady part is the "
                f"result")
    if law == "steps":
        return f"{what}: dwells at fixed frequencies: no FRM, no I1/I2; H per dwell and the RMS instead"
    return None


def steady_mask(n_rows: int, rate_hz: float, params: dict):
    """(mask over the rows, from_s) of the steady part of a run with a stationary force, or
    None for a sweep (chirp, unbalance ramp) and a file (their figures are over the whole
    run). Sine, two tones, random: from ramp_s + max(10 s, 10 % of the run) on, at most the
    second half; steps: each dwell's second half."""
    law = phase_law(params)
    if law in ("chirp", "file"):
        return None
    t = np.arange(n_rows) / float(rate_hz)
    T = n_rows / float(rate_hz)
    if law == "steps":
        steps = parse_steps(params.get("excitation.steps", ""), float(params.get("excitation.dwell_s", 0.0)))
        ends = [s[0] for s in steps[1:]] + [T]
        mask = np.zeros(n_rows, dtype=bool)
        for (t0, _), t1 in zip(steps, ends):
            mask |= (t >= 0.5 * (t0 + t1)) & (t < t1)
        return mask, 0.5 * (steps[0][0] + ends[0])
    start = min(0.5 * T, float(params.get("excitation.ramp_s", 0.0)) + max(10.0, 0.1 * T))
    return t >= start, start


def parse_steps(text: str, dwell_s: float = 0.0) -> list:
    """'t:f,t:f' (or 'f,f' every dwell_s) -> [(t_s, f_hz)] (rig-emu has checked it)."""
    items = [item for item in text.split(",") if item.strip()]
    if dwell_s > 0:
        return [(i * dwell_s, float(f)) for i, f in enumerate(items)]
    return [tuple(float(v) for v in item.split(":")) for item in items]


def _amplitude(t, y, f_hz):
    w = 2.0 * math.pi * f_hz
    A = np.column_stack((np.cos(w * t), np.sin(w * t), np.ones_like(t)))
    c, *_ = np.linalg.lstsq(A, y, rcond=None)
    return float(math.hypot(c[0], c[1]))


def step_table(cols, meta: dict) -> list:
    params = meta["params"]
    f0 = rundata._primary_freq(params, "run", meta)
    k = rundata._stiffness(meta, params, "run")
    unbalance = params.get("excitation.kind") == "unbalance"
    amp = float(params["excitation.amplitude_n"])
    x = np.asarray(cols["x_m"])
    t = np.asarray(cols["t_s"]) if "t_s" in cols else np.arange(x.size) / float(meta["analysis_rate_hz"])
    steps = parse_steps(params["excitation.steps"], float(params.get("excitation.dwell_s", 0.0)))
    ends = [s[0] for s in steps[1:]] + [float(t[-1])]
    out = []
    for (t0, f), t1 in zip(steps, ends):
        if unbalance:  # the force of the dwell: m e (2 pi f)^2
            amp = float(params["excitation.me_kgm"]) * (2.0 * math.pi * f) ** 2
        sel = (t >= 0.5 * (t0 + t1)) & (t < t1)
        H = _amplitude(t[sel], x[sel], f) * k / amp if sel.sum() > 10 and amp > 0 else math.nan
        out.append({"t_s": t0, "f_hz": f, "r": f / f0, "H": H})
    return out


def judge(cols, meta: dict, a: frm.Analysis | None, band, rate_hz: float) -> dict:
    """I1, I2, r_peak the excitation supports (NaN where not), a note, and for kind steps
    the dwell table."""
    params = meta.get("params", {})
    nan = math.nan
    reason = no_frm_reason(params)
    if phase_law(params) == "steps":
        tab = step_table(cols, meta)
        best = max(tab, key=lambda s: -1.0 if math.isnan(s["H"]) else s["H"])
        return {"I1": nan, "I2": nan, "r_peak": nan, "steps": tab, "Hs_max": best["H"],
                "Hs_r": best["r"], "note": reason}
    if reason is not None or a is None:
        return {"I1": nan, "I2": nan, "r_peak": nan, "note": reason or "no FRM"}
    d = {"I1": a.indices.I1, "I2": a.indices.I2, "r_peak": a.indices.r_peak, "note": None}
    return judge_band(meta, d, excited_band_hz(cols, params, rate_hz), band)


def judge_band(meta: dict, d: dict, exc, band) -> dict:
    """judge's last step, also for indices the worker computed (indices.summarise_worker):
    d's I1, I2, r_peak stand where the force excites the whole band (exc: (lo, hi) Hz,
    None for a sweep), else they are NaN and d's note says why."""
    if exc is None:
        return d
    nan = math.nan
    params = meta.get("params", {})
    f0 = rundata._primary_freq(params, "run", meta)
    lo_r, hi_r = max(band[0], exc[0] / f0), min(band[1], exc[1] / f0)
    if lo_r <= band[0] * 1.001 and hi_r >= band[1] * 0.999:
        return d
    # a narrow band: an FRM over part of the band is not the index; I1 of a peak
    # inside a narrow band would compare with nothing the sweep gives
    d.update(I1=nan, I2=nan, r_peak=nan,
             note=f"the force excites {exc[0]:.4g}-{exc[1]:.4g} Hz, not the whole band "
                  f"{band[0] * f0:.4g}-{band[1] * f0:.4g} Hz: no I1/I2; the RMS over the "
                  f"steady part is the result")
    return d
