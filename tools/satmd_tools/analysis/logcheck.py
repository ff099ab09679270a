"""What a run's files must hold before their numbers are believed (`./satmd analyze`).

Every value the analysis reads from a log or an .npy/.json pair is type- and range-checked:
a bad one is a RunDataError naming the field, the value and what is allowed. A run is
complete when it has its start and end records, no sample missing beyond what interpolation
bridges, no overlapping batch, counters that agree with its samples and samples over the
whole sweep: `completeness(run)` lists what is wrong; `covered_band(run, band)` is the part
of the index band the samples excite (`./satmd analyze --allow-partial`).
"""

from __future__ import annotations

import json
import math

from satmd_tools._lazy import numpy as np

from ..errors import RunDataError

# the numeric parameters the analysis reads: (lo, hi, lo excluded), a finite number
PARAM_RANGES = {"primary.freq_hz": (0.0, 1e4, True), "primary.mass": (0.0, 1e9, True),
                "primary.detune": (-1.0, 10.0, True),
                "excitation.f_start": (0.0, 1e5, False), "excitation.f_stop": (0.0, 1e5, False),
                "excitation.duration_s": (0.0, 1e7, True), "excitation.freq_hz": (0.0, 1e5, True),
                "excitation.amplitude_n": (0.0, 1e9, False), "excitation.dwell_s": (0.0, 1e7, False),
                "excitation.band_lo_hz": (0.0, 1e5, False), "excitation.band_hi_hz": (0.0, 1e5, False)}
# the text parameters the analysis reads
PARAM_TEXTS = ("excitation.kind", "excitation.steps")
# the series held in memory: at most 8 x the file's size (9 float64 columns per sample)
BYTES_PER_SAMPLE_HELD = 9


def _shown(v) -> str:
    s = repr(v)
    return s if len(s) <= 40 else s[:37] + "..."


def number(where: str, name: str, v, lo: float, hi: float, *, lo_open=True,
           integer=False) -> float:
    """v as a float if it is a finite number (a whole one if integer) in lo .. hi (lo
    excluded if lo_open), else a RunDataError naming where, name, v and the range."""
    what = "a whole number" if integer else "a finite number"
    allowed = f"{what} {'>' if lo_open else '>='} {lo:g} and <= {hi:g}"
    ok = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
    if ok:
        f = float(v)
        ok = (math.isfinite(f) and (f > lo if lo_open else f >= lo) and f <= hi and
              (not integer or f == int(f)))
    if not ok:
        raise RunDataError(f"{where}: {name} = {_shown(v)}; allowed: {allowed}")
    return f


def json_object(where: str, name: str, text) -> dict:
    """A JSON text that must hold an object."""
    if not isinstance(text, str):
        raise RunDataError(f"{where}: {name} = {_shown(text)}; allowed: a JSON object text")
    if not text:
        return {}
    try:
        v = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as e:
        raise RunDataError(f"{where}: {name} is not JSON: {str(e)[:80]}") from None
    if not isinstance(v, dict):
        raise RunDataError(f"{where}: {name} = {_shown(v)}; allowed: a JSON object")
    return v


def params(where: str, p, need=("primary.freq_hz",)) -> dict:
    """The run's parameters: an object whose keys the analysis reads are in range."""
    if not isinstance(p, dict):
        raise RunDataError(f"{where}: params = {_shown(p)}; allowed: an object "
                           f"{{key: value}}")
    for key in need:
        if key not in p:
            raise RunDataError(f"{where}: params has no '{key}'")
    for key, (lo, hi, lo_open) in PARAM_RANGES.items():
        if key in p:
            number(where, f"params['{key}']", p[key], lo, hi, lo_open=lo_open)
    for key in PARAM_TEXTS:
        if key in p and not isinstance(p[key], str):
            raise RunDataError(f"{where}: params['{key}'] = {_shown(p[key])}; allowed: a string")
    return p


def npy_meta(where: str, meta) -> dict:
    """The fields of a rig-emu PREFIX.json that the analysis reads."""
    if not isinstance(meta, dict):
        raise RunDataError(f"{where}: {_shown(meta)}; allowed: a JSON object")
    if "model" in meta and not isinstance(meta["model"], str):
        raise RunDataError(f"{where}: model = {_shown(meta['model'])}; allowed: a string")
    for key in ("analysis_rate_hz", "k_Npm", "sim_rate_hz", "f_primary_hz"):
        if key in meta:
            number(where, key, meta[key], 0.0, 1e12)
    for key in ("sim_s", "wall_s"):
        if key in meta:
            number(where, key, meta[key], 0.0, 1e9, lo_open=False)
    if "rows" in meta:
        number(where, "rows", meta["rows"], 0, 2 ** 53, lo_open=False, integer=True)
    for key in ("counters",):
        if key in meta and not isinstance(meta[key], dict):
            raise RunDataError(f"{where}: {key} = {_shown(meta[key])}; allowed: an object")
    w = meta.get("warnings", [])
    if not (isinstance(w, list) and all(isinstance(x, str) for x in w)):
        raise RunDataError(f"{where}: warnings = {_shown(w)}; allowed: a list of strings")
    params(where, meta.get("params", {}))
    return meta


def run_info(where: str, info) -> None:
    """The run_info fields the analysis reads."""
    w = f"{where}: run_info"
    number(w, "k_Npm", info.k_Npm, 0.0, 1e12)
    for key in ("analysis_rate_hz", "sim_rate_hz", "ctrl_rate_hz"):
        number(w, key, getattr(info, key), 0.0, 1e9, lo_open=False)
    for key in ("sim_s", "wall_s"):
        number(w, key, getattr(info, key), 0.0, 1e9, lo_open=False)


def columns(where: str, cols: dict, have: np.ndarray) -> None:
    """Every received sample finite; time strictly increasing over the received samples."""
    for name, c in cols.items():
        bad = np.flatnonzero(~np.isfinite(c[have]))
        if bad.size:
            i = int(np.flatnonzero(have)[bad[0]])
            raise RunDataError(f"{where}: rig_truth.{name} = {c[i]!r} at sample {i} "
                               f"({bad.size} such); allowed: finite numbers")
    t = cols["t_s"][have]
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = int(np.flatnonzero(have)[back[0] + 1])
        raise RunDataError(f"{where}: rig_truth.t_s = {t[back[0] + 1]!r} at sample {i} is not "
                           f"after the previous {t[back[0]]!r} ({back.size} such); allowed: "
                           f"increasing time")


def series_span(where: str, base: int, n_total: int, present: int, file_size: int) -> None:
    """The index range of the truth batches must be one the file can hold: memory is
    bounded by the file's size, whatever first_index claims."""
    number(where, "rig_truth.first_index (smallest)", base, 0, 2 ** 53, lo_open=False,
           integer=True)
    limit = max(64, file_size // BYTES_PER_SAMPLE_HELD)
    if n_total > limit:
        raise RunDataError(f"{where}: rig_truth.first_index spans {n_total} samples from "
                           f"{base} with {present} present; allowed for a {file_size}-byte "
                           f"file: at most {limit} (a corrupt first_index?)")


def overlaps(first: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Batches (in the given order: first index, length) whose samples overlap an earlier
    kept one's: a bool mask of those to drop (the first one written stays)."""
    order = np.argsort(first, kind="stable")
    drop = np.zeros(first.size, dtype=bool)
    end = None
    for i in order:
        if end is not None and first[i] < end:
            drop[i] = True
        else:
            end = first[i] + n[i]
    return drop


# ---- completeness --------------------------------------------------------------------

def _sweep(p: dict):
    """(f_start, f_stop, duration_s) of a chirp, or None."""
    if p.get("excitation.kind", "chirp") != "chirp":
        return None
    try:
        return (float(p["excitation.f_start"]), float(p["excitation.f_stop"]),
                float(p["excitation.duration_s"]))
    except KeyError:
        return None


def completeness(run) -> list:
    """What makes the run incomplete (empty: complete)."""
    m, why = run.meta, []
    log = m.get("log")
    rate = run.rate_hz
    t = run["t_s"]
    slack = 2.0 * max(1, int(log.get("batch_samples", 1)) if log else 1) / rate
    if log is not None:
        if not log.get("start_run_info"):
            why.append("no start record (run_info at t = 0)")
        if not log.get("final_run_info"):
            why.append("no end record (the final run_info): the rig stopped or the "
                       "logger was killed before the end")
        if log.get("first_index", 0) != 0:
            why.append(f"the samples start at index {log['first_index']}, not 0")
        if log.get("truth_overlaps"):
            why.append(f"{log['truth_overlaps']} truth batches overlap others "
                       f"({log['truth_overlap_samples']} samples sent twice with other "
                       f"values)")
        if log.get("truncated"):
            why.append(f"the file ends inside a record ({log['truncated']})")
        if log.get("corrupt_records"):
            why.append(f"{log['corrupt_records']} corrupt records ({log['corrupt_bytes']} "
                       f"bytes) skipped")
        if log.get("truth_crc_errors"):
            why.append(f"{log['truth_crc_errors']} truth batches failed their CRC-32 and were "
                       f"dropped")
        if log.get("run_info_crc_errors"):
            why.append(f"{log['run_info_crc_errors']} run_info records failed their CRC-32 "
                       f"and were skipped")
        if log.get("samples_interpolated") and not log.get("gaps_allowed"):  # --allow-gaps
            why.append(f"{log['samples_interpolated']} of {log.get('samples', '?')} samples "
                       f"missing in {log.get('gaps', '?')} gaps (the longest "
                       f"{log.get('longest_gap_samples', '?')}), interpolated")
    if m.get("sim_s") is not None and (log is None or log.get("final_run_info")):
        if abs(float(m["sim_s"]) - float(t[-1])) > slack + 1.0 / rate:
            why.append(f"the counters say the rig reached t = {float(m['sim_s']):g} s, the "
                       f"samples end at t = {float(t[-1]):g} s")
        elif log is not None and float(t[-1]) < float(m["sim_s"]) - 1.5 / rate:
            # the last sample is at sim_s (a log's writer) or one sample before (rig-emu's
            # end time): anything earlier is samples lost at the end
            lost = int(round((float(m["sim_s"]) - float(t[-1])) * rate)) - 1
            why.append(f"the final run_info says the rig reached t = {float(m['sim_s']):g} s, "
                       f"the samples end at t = {float(t[-1]):g} s ({lost} samples missing at "
                       f"the end)")
    if "rows" in m and int(m["rows"]) != run.n:
        why.append(f"the counters say {int(m['rows'])} rows, the file holds {run.n}")
    p = m.get("params", {})
    dur, sw = p.get("excitation.duration_s"), _sweep(p)
    if dur is not None and (t[-1] < float(dur) - slack - 1.0 / rate or t[0] > slack):
        what = (f"sweep {sw[0]:g} -> {sw[1]:g} Hz" if sw is not None else
                f"excitation ({p.get('excitation.kind', 'chirp')})")
        why.append(f"the samples cover t = {float(t[0]):g} .. {float(t[-1]):g} s of the "
                   f"{float(dur):g} s {what}")
    return why


def require_complete(run, path: str, allow_partial: bool):
    """run, if complete; else a RunDataError naming why, or with allow_partial the run
    with meta["incomplete"] (the reasons) and a warning."""
    why = completeness(run)
    if why and not allow_partial:
        raise RunDataError(f"'{path}': incomplete: {'; '.join(why)} (--allow-partial "
                           f"analyses the band the samples cover)")
    if why:
        run.meta["incomplete"] = why
        run.meta.setdefault("warnings", []).append("incomplete run: " + "; ".join(why))
    return run


def covered_band(run, band, segment_s: float) -> tuple:
    """The part of band (r_lo, r_hi) the samples excite: the sweep's frequencies over the
    samples' time span, less one analysis segment at each end the data stops at."""
    sw = _sweep(run.meta.get("params", {}))
    if sw is None:
        return tuple(band)
    f0, f1, dur = sw
    t0, t1 = float(run["t_s"][0]), float(run["t_s"][-1])
    ta, tb = t0 + (segment_s if t0 > 0 else 0.0), t1 - (segment_s if t1 < dur else 0.0)
    fa, fb = (f0 + (f1 - f0) * ta / dur, f0 + (f1 - f0) * tb / dur)
    lo, hi = sorted((fa / run.f_primary_hz, fb / run.f_primary_hz))
    return max(band[0], lo), min(band[1], hi)


# ---- physical plausibility -----------------------------------------------------------
# Bounds from the run's own parameters, each with a wide margin: a run the rig can make
# never comes near them (measured: x 6e-5 m against a bound of 4e-3 m, force 160 N of
# 160 N, random 4.1 sigma of 10), while a corrupt or forged value (x = -1.98 m or 1e30,
# a force of 1e9 N) is refused, naming the value, the sample and the bound.
MARGIN = 10.0


def _p(p: dict, key: str, default=None):
    v = p.get(key, default)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else default


def _bounds(run) -> dict:
    """{column: (lo, hi, why)} the run's parameters allow (a column without a bound from
    its parameters is not listed)."""
    p = run.meta.get("params", {}) or {}
    out = {"cmd_V": (0.0, 10.0, "the amplifier's 0 .. 10 V")}
    kind = p.get("excitation.kind", "chirp")
    amp, rms = _p(p, "excitation.amplitude_n"), _p(p, "excitation.rms_n")
    f_peak = None
    if kind in ("chirp", "sine", "steps") and amp is not None:
        f_peak = amp
        out["force_N"] = (-1.01 * amp, 1.01 * amp, f"excitation.amplitude_n = {amp:g} N")
    elif kind == "random" and rms is not None:
        f_peak = MARGIN * rms
        out["force_N"] = (-f_peak, f_peak, f"{MARGIN:g} x excitation.rms_n = {rms:g} N")
    freqs = [_p(p, k) for k in ("excitation.f_start", "excitation.f_stop", "excitation.freq_hz",
                                "excitation.band_hi_hz")]
    fp = _p(p, "primary.freq_hz")
    if fp is not None:
        freqs.append(fp * (1.0 + (_p(p, "primary.detune", 0.0) or 0.0)))
    freqs = [f for f in freqs if f is not None and f > 0]
    f_hi = 2.0 * max(freqs) if freqs else None
    if f_hi is not None and "f_exc_hz" in run.columns and kind in ("chirp", "sine", "steps"):
        out["f_exc_hz"] = (0.0, MARGIN * f_hi, f"{MARGIN:g} x twice the highest frequency of "
                                                f"the run, {f_hi / 2:g} Hz")
    zeta, k = _p(p, "primary.zeta"), float(run.k_Npm)
    x_b = []
    if f_peak is not None and zeta is not None and zeta > 0 and k > 0:
        x_b.append((MARGIN * f_peak / k * (1.0 / (2.0 * zeta) + 1.0),
                    f"{MARGIN:g} x the bare primary's resonant amplitude F/k (1/(2 zeta) + 1) "
                    f"at {f_peak:g} N"))
    lv = _p(p, "sensors.lvdt_table_range_m")
    if lv is not None and lv > 0:
        x_b.append((MARGIN * lv, f"{MARGIN:g} x sensors.lvdt_table_range_m = {lv:g} m"))
    if not x_b:
        return out
    xb, xwhy = max(x_b)
    out["x_m"] = (-xb, xb, xwhy)
    zt = _p(p, "tmd.zeta")
    lva = _p(p, "sensors.lvdt_aux_range_m", 0.0) or 0.0
    xab, xawhy = xb + MARGIN * lva, f"x's bound + {MARGIN:g} x sensors.lvdt_aux_range_m"
    if zt is not None and zt > 0:
        xab = max(xab, xb * (1.0 / (2.0 * zt) + 1.0))
        xawhy = f"x's bound x (1/(2 tmd.zeta) + 1), or + {MARGIN:g} x the auxiliary LVDT range"
    out["xa_m"] = (-xab, xab, xawhy)
    if f_hi is not None:
        w = 2.0 * math.pi * f_hi
        out["xd_mps"] = (-w * xb, w * xb, f"2 pi {f_hi:g} Hz x x's bound")
        out["xad_mps"] = (-w * xab, w * xab, f"2 pi {f_hi:g} Hz x xa's bound")
    dt, fmax = p.get("damper.type"), _p(p, "damper.f_max")
    if dt == "none":
        out["damper_force_N"] = (0.0, 0.0, "damper.type = none")
    elif dt == "lugre" and fmax is not None:
        out["damper_force_N"] = (-MARGIN * fmax, MARGIN * fmax,
                                 f"{MARGIN:g} x damper.f_max = {fmax:g} N")
    return out


def plausible(run, path: str) -> None:
    """A RunDataError naming the first value outside the physics and sensor bounds of the
    run's own parameters, a time that is not its sample's (indices not contiguous), or a
    recorded stiffness or rate that disagrees with the parameters."""
    where = f"'{path}': implausible"
    p = run.meta.get("params", {}) or {}
    for name, (lo, hi, why) in _bounds(run).items():
        c = run.columns.get(name)
        if c is None or c.size == 0:
            continue
        bad = np.flatnonzero((c < lo) | (c > hi))
        if bad.size:
            i = int(bad[0])
            rng = f"|{name}| <= {hi:.4g}" if lo == -hi else f"{lo:.4g} <= {name} <= {hi:.4g}"
            raise RunDataError(f"{where}: rig_truth.{name} = {c[i]!r} at sample {i} (t = "
                               f"{float(run['t_s'][i]):.4f} s, {bad.size} such); allowed: "
                               f"{rng} ({why})")
    t, rate = run["t_s"], float(run.rate_hz)
    base = int((run.meta.get("log") or {}).get("first_index", 0))
    t0 = float(t[0]) - base / rate
    off = np.abs(t - (t0 + (base + np.arange(t.size)) / rate))
    bad = np.flatnonzero(off > 0.25 / rate)
    if bad.size:
        i = int(bad[0])
        raise RunDataError(f"{where}: rig_truth.t_s = {t[i]!r} at sample {base + i} is not "
                           f"that sample's time {t0 + (base + i) / rate!r} at {rate:g} Hz "
                           f"({bad.size} such); allowed: contiguous samples, within a "
                           f"quarter of a sample")
    m, f = _p(p, "primary.mass"), _p(p, "primary.freq_hz")
    if m is not None and f is not None and m > 0 and f > 0:
        k = m * (2.0 * math.pi * f * (1.0 + (_p(p, "primary.detune", 0.0) or 0.0))) ** 2
        if abs(float(run.k_Npm) - k) > 1e-6 * k:
            raise RunDataError(f"{where}: k_Npm = {float(run.k_Npm)!r} disagrees with the run's "
                               f"parameters (primary.mass, primary.freq_hz, primary.detune: "
                               f"{k:.9g} N/m); allowed: within 1e-6 of it")
    for key, have in (("sim.analysis_rate_hz", rate), ("sim.rate_hz",
                                                        run.meta.get("sim_rate_hz"))):
        want = _p(p, key)
        if want is not None and isinstance(have, (int, float)) and have and \
                abs(float(have) - want) > 1e-9 * want:
            raise RunDataError(f"{where}: the recorded rate {float(have)!r} Hz disagrees with "
                               f"params['{key}'] = {want:g} Hz; allowed: equal")
