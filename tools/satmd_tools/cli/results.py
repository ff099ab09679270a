"""One run's indices as the dict ./satmd eval / run-all / sweep / analyze print, the
warnings that say when they are not comparable with the thesis, and the plain-text form."""

from __future__ import annotations

import math
import sys
import time

from satmd_tools._lazy import numpy as np

from ..analysis import curves, excited, frm, indices, reference, rundata
from ..run import runner
from .cli_args import PROG


def fmt(v, nd=2):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{nd}f}"


def fmt_pct(v):
    return "-" if v is None else f"{v:+.1f} %"


def result(run: rundata.RunData, band, analysis_rate_hz, total_wall_s=None,
            transport="inproc") -> dict:
    """Indices of one run as the JSON object eval / analyze print."""
    params = run.meta.get("params", {})
    kind = params.get("excitation.kind", "chirp")
    a = None  # tones and dwells have no FRM (satmd_tools.analysis.excited)
    if excited.no_frm_reason(params) is None:
        try:
            a = frm.analyse(run["force_N"], run["x_m"], run.rate_hz, run.k_Npm, run.f_primary_hz,
                            band=band, analysis_rate_hz=analysis_rate_hz)
        except frm.AnalysisError:
            if excited.phase_law(params) != "steps":
                raise
    j = excited.judge(run.columns, run.meta, a, frm._check_band(band), run.rate_hz)
    honest = not (j["note"] is not None and math.isnan(j["I1"]) and math.isnan(j["I2"]))
    d = {"model": run.model}
    if honest:
        d.update(I1=_num(j["I1"]), I2=_num(j["I2"]))
    else:  # absent, not null: the excitation does not give them (docs/interfaces.md)
        d["indices_reason"] = j["note"]
    ref = reference.thesis(run.model)
    if ref is not None and tuple(band) == tuple(ref.band) and kind == "chirp":
        d["thesis"] = {"I1": ref.I1, "I2": ref.I2}
        d["thesis_source"] = ref.source  # table/figure/page as far as known (CITATION.cff)
        d["deviation_pct"] = {"I1": reference.deviation_pct(a.indices.I1, ref.I1),
                              "I2": reference.deviation_pct(a.indices.I2, ref.I2)}
    else:
        d["thesis"] = None
        d["deviation_pct"] = None
    if honest:
        d["r_peak"] = _num(j["r_peak"])
    d.update(band=list(frm._check_band(band)),
             analysis_rate_hz=a.analysis_rate_hz if a else run.rate_hz, data_rate_hz=run.rate_hz,
             n_segments=a.n_segments if a else 0, nperseg=frm.NPERSEG, transport=transport)
    d.update(_response(run))
    if "steps" in j:
        d.update(steps=j["steps"], Hs_max=j["Hs_max"], Hs_r=j["Hs_r"])
    m = run.meta
    for key in ("wall_s", "sim_s", "sim_rate_hz", "k_Npm"):
        if key in m:
            d[key] = m[key]
    if total_wall_s is not None:
        d["total_wall_s"] = total_wall_s
    d["params"] = m.get("params", {})
    if "counters" in m:
        d["counters"] = m["counters"]
    d["source"] = run.source
    d["warnings"] = (list(m.get("warnings", ())) + ([j["note"]] if j["note"] and honest else []) +
                     _warnings(d["params"], run.f_primary_hz, band, d["analysis_rate_hz"]))
    d["_curve"] = (a.r, a.H) if a else (np.array([]), np.array([]))  # removed before printing
    d["_frm"] = curves.from_analysis(a, run.f_primary_hz, run.model) if a else None
    return d


def _num(v):
    """None for an index the excitation does not support (NaN), else the float."""
    return None if v is None or math.isnan(v) else v


def _response(run: rundata.RunData) -> dict:
    """RMS and peak of the primary displacement and acceleration, over the steady part of a
    stationary force (satmd_tools.analysis.indices.response)."""
    meta = dict(run.meta)
    meta.setdefault("analysis_rate_hz", run.rate_hz)
    return indices.response(run.columns, meta)


def _warnings(params: dict, f_primary_hz: float, band, rate_hz: float) -> list:
    """Conditions under which the indices are computed but do not mean what the thesis's do."""
    w = []
    kind = params.get("excitation.kind", "chirp")
    f0, f1 = params.get("excitation.f_start"), params.get("excitation.f_stop")
    if kind == "chirp" and f0 is not None and f1 is not None:
        detune = 1.0 + float(params.get("primary.detune", 0.0))  # the sweep follows the structure
        f0, f1 = f0 * detune, f1 * detune
        lo_hz, hi_hz = band[0] * f_primary_hz, band[1] * f_primary_hz
        if min(f0, f1) > lo_hz * 1.001 or max(f0, f1) < hi_hz * 0.999:
            w.append(f"the sweep {f0:g}-{f1:g} Hz does not cover the band "
                     f"{lo_hz:.4g}-{hi_hz:.4g} Hz: unexcited bins enter the indices")
    dur = params.get("excitation.duration_s")
    if kind == "chirp" and dur is not None and dur < 100.0:
        w.append(f"excitation.duration_s={dur:g}: sweeps under 100 s are not quasi-steady; "
                 f"the indices differ from the 200 s reference")
    if not 2000.0 <= rate_hz <= 2500.0:
        w.append(f"analysis rate {rate_hz:g} Hz: I1 depends on it; the thesis values "
                 f"correspond to 2000-2500 Hz")
    return w


def warn(d: dict):
    for w in d.get("warnings", ()):
        print(f"{PROG}: warning: {d['model']}: {w}", file=sys.stderr)


def public(d: dict) -> dict:
    return {k: v for k, v in d.items() if not k.startswith("_")}


def print_one(d: dict):
    print(f"model {d['model']}   (analysis rate {d['analysis_rate_hz']:g} Hz, "
          f"band {d['band'][0]:g} <= r <= {d['band'][1]:g}, {d['n_segments']} segments)")
    th = d.get("thesis") or {}
    dev = d.get("deviation_pct") or {}
    print(f"  {'index':<6}{'value':>8}{'thesis':>9}{'dev':>10}")
    if "indices_reason" in d:
        print(f"  no I1/I2: {d['indices_reason']}")
    for k in ("I1", "I2"):
        if k in d:
            print(f"  {k:<6}{fmt(d[k], 3):>8}{fmt(th.get(k)):>9}{fmt_pct(dev.get(k)):>10}")
    for s in d.get("steps", ()):
        print(f"  dwell from {s['t_s']:g} s at {s['f_hz']:g} Hz (r {s['r']:.3f}): H {fmt(s['H'], 3)}")
    if "x_rms_m" in d:
        line = f"  primary x RMS {d['x_rms_m'] * 1e6:.2f} um, peak {d['x_peak_m'] * 1e6:.2f} um"
        if "steady_from_s" in d:
            line += f" (steady part from {d['steady_from_s']:g} s)"
        if "a_rms_mps2" in d:
            line += f"; x'' RMS {d['a_rms_mps2']:.4f} m/s^2, peak {d['a_peak_mps2']:.4f} m/s^2"
        print(line)
    extra = []
    if "wall_s" in d:
        extra.append(f"emulator wall {d['wall_s']:.3f} s")
    if "sim_s" in d:
        extra.append(f"simulated {d['sim_s']:g} s")
    if "total_wall_s" in d:
        extra.append(f"total {d['total_wall_s']:.2f} s")
    if extra:
        print("  " + ", ".join(extra))


def run_and_analyse(run_fn, model, sets, config, out_dir, band, rate):
    t0 = time.perf_counter()
    try:
        run = run_fn(model, sets, config, out_dir)
        return result(run, band, rate, time.perf_counter() - t0)
    except (runner.EmuError, frm.AnalysisError, rundata.RunDataError) as e:
        return {"model": model, "error": str(e)}


def write_frm(path, results) -> str:
    """--frm FILE: the runs' curves as .csv or .parquet (satmd_tools.analysis.curves); a one-line
    error for a bad path or a run without a curve (a stepped sine)."""
    cs = [d["_frm"] for d in results if d.get("_frm") is not None]
    if not cs:
        raise curves.CurveError(f"--frm '{path}': no FRM curve in these runs "
                                f"(a stepped or fixed sine has none)")
    return curves.write(cs, path)
