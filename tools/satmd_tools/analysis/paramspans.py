"""The controller's parameters in force over a run, span by span (`./satmd analyze`).

A run is split at the changes the controller announced on SATMD_PARAM_CHANGE; each span
names the keys that changed at its start (old -> new), the controller's own parameters in
force (its first ctrl_status, then every change), the RMS and peak of the primary's
response, and I1 / I2 only when its samples cover the whole index band of a sweep. A change
is placed at the end of the last rig_truth batch logged before it (the controller applies
it between two steps, so the new value acts from within the next batch).
"""

from __future__ import annotations

import math

from satmd_tools._lazy import numpy as np

from . import frm, logcheck
from ..params import paramtable

# the online parameters a ctrl_status reports (its fields are the keys)
STATUS_KEYS = ("law", "w_per_s", "cmd_on_V", "cmd_off_V", "cmd_passive_V", "cmd_failsafe_V",
               "auto_phi_lo_deg", "auto_phi_hi_deg", "auto_rc", "auto_width", "auto_phi_bb_deg",
               "rate_hz")
SOURCES = ("params", "set", "reinit")


def _shown(key: str, v):
    """law as its name, everything else as the number."""
    if key == "law":
        try:
            laws = paramtable.enum_values("law")
        except paramtable.TableError:
            return v
        if float(v).is_integer() and 0 <= int(v) < len(laws):
            return laws[int(v)]
    return float(v)


def start_values(status) -> dict:
    """The controller's online parameters from one ctrl_status."""
    return {k: _shown(k, getattr(status, k)) for k in STATUS_KEYS if hasattr(status, k)}


def changes(items, truth_payloads, truth_cls, t0: float) -> list:
    """[{t_s, step, key, old, new, sender, request_id, source, n}] from (ctrl_param_change,
    number of rig_truth batches logged before it)."""
    out = []
    for msg, k in items:
        t = t0
        if k > 0:
            try:
                b = truth_cls.decode(truth_payloads[k - 1])
                t = float(b.t_s[b.n - 1]) if b.n > 0 else t0
            except Exception:  # a corrupt batch: the change keeps the previous one's time
                t = out[-1]["t_s"] if out else t0
        if not (math.isfinite(msg.old_value) and math.isfinite(msg.new_value)):
            continue
        out.append({"t_s": t, "step": int(msg.step), "key": msg.key,
                    "old": _shown(msg.key, msg.old_value), "new": _shown(msg.key, msg.new_value),
                    "sender": int(msg.sender_id), "request_id": int(msg.request_id),
                    "source": SOURCES[msg.source] if 0 <= msg.source < len(SOURCES) else msg.source,
                    "n": int(msg.changes)})
    return out


def _covers(run, lo_t: float, hi_t: float, band) -> tuple:
    """(r_lo, r_hi) of the band a sweep excites between lo_t and hi_t (less one analysis
    segment at each inner edge), or None for an excitation that is not a sweep."""
    p = run.meta.get("params", {})
    sw = logcheck._sweep(p)
    if sw is None:
        return None
    f0, f1, dur = sw
    detune = 1.0 + float(p.get("primary.detune", 0.0))  # the sweep follows the structure
    seg = frm.NPERSEG / run.rate_hz
    t_first, t_last = float(run["t_s"][0]), float(run["t_s"][-1])
    a = lo_t + (seg if lo_t > t_first else 0.0)
    b = hi_t - (seg if hi_t < t_last else 0.0)
    fa, fb = (detune * (f0 + (f1 - f0) * t / dur) for t in (a, b))
    r = sorted((fa / run.f_primary_hz, fb / run.f_primary_hz))
    return max(band[0], r[0]), min(band[1], r[1])


def _indices(run, sel, band, rate) -> dict:
    try:
        a = frm.analyse(run["force_N"][sel], run["x_m"][sel], run.rate_hz, run.k_Npm,
                        run.f_primary_hz, band=band, analysis_rate_hz=rate)
    except frm.AnalysisError as e:
        return {"I1": None, "I2": None, "why": str(e)}
    return {"I1": float(a.indices.I1), "I2": float(a.indices.I2)}


def spans(run, band, rate=None) -> list:
    """The spans of a run between the logged parameter changes (see the module text)."""
    t = run["t_s"]
    ch = run.meta.get("param_changes") or []
    in_force = dict(run.meta.get("ctrl_start") or {})
    first = {}
    for c in ch:  # the controller's own record of each key's value before its first change
        first.setdefault(c["key"], c["old"])
    in_force.update(first)
    cuts = sorted({c["t_s"] for c in ch if t[0] < c["t_s"] < t[-1]})
    edges = [float(t[0])] + cuts + [float(t[-1])]
    out = []
    for i, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
        here = [c for c in ch if (c["t_s"] == a) or (i == 0 and c["t_s"] <= a)]
        for c in here:
            in_force[c["key"]] = c["new"]
        last = i == len(edges) - 2
        sel = (t >= a) & ((t <= b) if last else (t < b))
        x, xd = run["x_m"][sel], run["xd_mps"][sel]
        sp = {"t_from_s": a, "t_to_s": b,
              "changed": [{k: c[k] for k in ("key", "old", "new", "sender", "request_id",
                                             "source")} for c in here],
              "in_force": dict(in_force), "samples": int(sel.sum()),
              "x_rms_m": frm.rms(x) if x.size > 1 else None,
              "x_peak_m": float(np.max(np.abs(x))) if x.size else None,
              "xd_rms_mps": frm.rms(xd) if xd.size > 1 else None}
        cov = _covers(run, a, b, band)
        if cov is not None and cov[0] <= band[0] and cov[1] >= band[1]:
            sp.update(_indices(run, sel, band, rate))
        else:
            sp.update(I1=None, I2=None,
                      why=("not a sweep" if cov is None else
                           f"covers r {cov[0]:.3g} .. {cov[1]:.3g} of the band "
                           f"{band[0]:g} .. {band[1]:g}" if cov[1] > cov[0] else
                           "covers none of the band"))
        out.append(sp)
    return out


def rig_mismatch(run) -> list:
    """Warnings where the rig's controller.* params differ from what the controller ran."""
    p = run.meta.get("params", {})
    start = run.meta.get("ctrl_start") or {}
    w = []
    for k, v in start.items():
        rig = p.get("controller." + k)
        if rig is None:
            continue
        same = (str(rig) == str(v)) if k == "law" else (
            isinstance(rig, (int, float)) and math.isclose(float(rig), float(v), rel_tol=1e-6,
                                                           abs_tol=1e-9))
        if not same:
            w.append(f"the controller ran {k}={v} (its ctrl_status), the rig's params say "
                     f"controller.{k}={rig}: the spans report the controller's")
    return w


def print_spans(sps: list) -> None:
    print("  parameters in force (the controller's), per span:")
    for sp in sps:
        chg = ", ".join(f"{c['key']} {c['old']:g} -> {c['new']:g}" if not isinstance(c["new"], str)
                        else f"{c['key']} {c['old']} -> {c['new']}" for c in sp["changed"])
        f = sp["in_force"]
        now = " ".join(f"{k}={f[k]:g}" if not isinstance(f[k], str) else f"{k}={f[k]}"
                       for k in ("law", "w_per_s", "cmd_on_V") if k in f)
        x = "-" if sp["x_rms_m"] is None else f"{1e6 * sp['x_rms_m']:.2f}"
        pk = "-" if sp["x_peak_m"] is None else f"{1e6 * sp['x_peak_m']:.2f}"
        idx = (f"I1 {sp['I1']:.3f} I2 {sp['I2']:.3f}" if sp.get("I1") is not None
               else f"indices: {sp.get('why', '-')}")
        print(f"    {sp['t_from_s']:8.2f} .. {sp['t_to_s']:8.2f} s  {now}  x rms {x} um, "
              f"peak {pk} um  {idx}" + (f"\n      changed: {chg}" if chg else ""))
