"""The scenario suite's scoring and printing (satmd_tools.suite runs it): each figure as a
ratio to ref-op and to fw-davbg, seed by seed; the summary per model and split; the table
and the heat map."""

from __future__ import annotations

import math
import os

REFERENCES = ("ref-op", "fw-davbg")
CRITERIA = {"frm": ("I1", "I2"), "rms": ("x_rms_m", "a_rms_mps2"), "failsafe": ("failsafe",)}
SPLITS = ("tuning", "test")

def _num(v):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _metric(run: dict, metric: str):
    if metric == "failsafe":
        return _num(run.get("failsafe_steps"))
    return _num(run.get(metric))


def score(scenarios, models, runs) -> list:
    """One row per scenario x metric: value per model (the mean over seeds), the ratio to
    ref-op and to fw-davbg (the mean of the per-seed ratios, same seed), its standard error
    over seeds (se_vs_fw_davbg), and for failsafe the outcome per model."""
    by = {}
    for r in runs:
        by.setdefault((r["scenario"], r["model"]), []).append(r)
    rows = []
    for sc in scenarios:
        for metric in CRITERIA[sc.criterion]:
            row = {"scenario": sc.id, "family": sc.family, "name": sc.name, "split": sc.split,
                   "criterion": sc.criterion, "metric": metric, "seeds": len(sc.seeds) or 1,
                   "values": {}, "vs_ref_op": {}, "vs_fw_davbg": {}, "se_vs_fw_davbg": {},
                   "errors": {}}
            if sc.criterion == "failsafe":
                row["outcome"] = {}
            refs = {ref: {r["seed"]: _metric(r, metric) for r in by.get((sc.id, ref), [])}
                    for ref in REFERENCES}
            for m in models:
                rs = by.get((sc.id, m), [])
                errs = [r.get("error") for r in rs if isinstance(r.get("error"), str)]
                vals = [_metric(r, metric) for r in rs]
                if errs:
                    row["errors"][m] = errs[0]
                if sc.criterion == "failsafe" and not errs and rs and not any(
                        _num(r.get("accel_dead")) > 0 for r in rs):
                    row["values"][m] = None
                    row["outcome"][m] = "n/a"  # no controller reading the channel
                    continue
                if not vals or any(math.isnan(v) for v in vals):
                    if not errs and sc.criterion == "frm":
                        reason = next((r.get("indices_reason") for r in rs if r.get("indices_reason")), None)
                        row["errors"][m] = f"no {metric}" + (f": {reason}" if reason else "")
                    row["values"][m] = None
                    continue
                if sc.criterion == "failsafe":
                    row["values"][m] = float(sum(vals) / len(vals))
                    if not any(_num(r.get("accel_dead")) > 0 for r in rs):
                        row["outcome"][m] = "n/a"  # it reads no accelerometer (ideal sensing)
                        continue
                    row["outcome"][m] = "failsafe" if all(v > 0 for v in vals) else (
                        "partly" if any(v > 0 for v in vals) else "none")
                    continue
                row["values"][m] = float(sum(vals) / len(vals))
                for ref in REFERENCES:
                    ratios = [v / refs[ref][r["seed"]] for v, r in zip(vals, rs)
                              if refs[ref].get(r["seed"]) not in (None, 0.0)
                              and not math.isnan(refs[ref].get(r["seed"]))]
                    if len(ratios) == len(vals):
                        mean = sum(ratios) / len(ratios)
                        row[f"vs_{ref.replace('-', '_')}"][m] = mean
                        if ref == "fw-davbg" and len(ratios) > 1:
                            var = sum((x - mean) ** 2 for x in ratios) / (len(ratios) - 1)
                            row["se_vs_fw_davbg"][m] = math.sqrt(var / len(ratios))
            rows.append(row)
    return rows


def summarise(rows, models) -> dict:
    """Per model and split (tuning, test, all): the geometric mean and the worst of the
    ratios to fw-davbg and to ref-op over every numeric figure, how many figures are
    more than 1 % worse than fw-davbg, and the fail-safe outcomes."""
    out = {}
    for m in models:
        out[m] = {}
        for split in (*SPLITS, "all"):
            sel = [r for r in rows if split == "all" or r["split"] == split]
            d = {"n": 0}
            for ref in ("fw_davbg", "ref_op"):
                xs = [r[f"vs_{ref}"][m] for r in sel if m in r[f"vs_{ref}"]]
                if xs:
                    d[f"geomean_vs_{ref}"] = math.exp(sum(math.log(x) for x in xs) / len(xs))
                    worst = max(range(len(xs)), key=lambda i: xs[i])
                    d[f"worst_vs_{ref}"] = xs[worst]
                    d[f"worst_vs_{ref}_at"] = [f"{r['scenario']} {r['metric']}" for r in sel
                                               if m in r[f"vs_{ref}"]][worst]
                    d["n"] = len(xs)
            xs = [r["vs_fw_davbg"][m] for r in sel if m in r["vs_fw_davbg"]]
            d["n_worse_than_fw_davbg_1pct"] = sum(1 for x in xs if x > 1.01)
            fs = [r for r in sel if r["criterion"] == "failsafe"
                  and r["outcome"].get(m) not in (None, "n/a")]
            if fs:
                d["failsafe_expected"] = len(fs)
                d["failsafe_seen"] = sum(1 for r in fs if r["outcome"].get(m) == "failsafe")
            d["errors"] = sum(1 for r in sel if m in r["errors"])
            out[m][split] = d
    return out


# ---- printing -----------------------------------------------------------------------------

def _fmt_value(metric, v) -> str:
    if v is None:
        return "-"
    if metric == "x_rms_m":
        return f"{v * 1e6:.3f}um"
    if metric == "a_rms_mps2":
        return f"{v:.4f}"
    if metric == "failsafe":
        return f"{v:.0f}"
    return f"{v:.3f}"


def format_table(res) -> str:
    """The table: one line per scenario x metric; per model its value, the ratio to ref-op
    (/op) and to fw-davbg (/dv)."""
    models = res.models
    name_w = max(24, *(len(r["scenario"]) for r in res.rows)) if res.rows else 24
    cw = 26
    head = f"{'scenario':<{name_w}} {'split':<6} {'metric':<10}" + "".join(
        f"{m + '  (/op /dv)':>{cw}}" for m in models)
    lines = [head, "-" * len(head)]
    for r in res.rows:
        cells = []
        for m in models:
            v = r["values"].get(m)
            if r["criterion"] == "failsafe":
                oc = r.get("outcome", {}).get(m)
                cell = {None: "-", "failsafe": "fail-safe", "none": "NO fail-safe",
                        "partly": "partly", "n/a": "n/a (no accel)"}[oc]
            elif v is None:
                cell = "error" if m in r["errors"] else "-"
            else:
                op, dv = r["vs_ref_op"].get(m), r["vs_fw_davbg"].get(m)
                cell = (f"{_fmt_value(r['metric'], v)} {'-' if op is None else f'{op:.3f}'}"
                        f" {'-' if dv is None else f'{dv:.3f}'}")
            cells.append(f"{cell:>{cw}}")
        lines.append(f"{r['scenario']:<{name_w}} {r['split']:<6} {r['metric']:<10}" + "".join(cells))
    lines.append("")
    both = len({r["split"] for r in res.rows}) > 1
    for m in models:
        for split in (*SPLITS, "all"):
            d = res.summary[m][split]
            if not d.get("n") and not d.get("failsafe_expected"):
                continue
            if split == "all" and not both:
                continue  # the same as the one split shown
            parts = []
            if "geomean_vs_fw_davbg" in d:
                parts.append(f"vs fw-davbg geo-mean {d['geomean_vs_fw_davbg']:.3f}, worst "
                             f"{d['worst_vs_fw_davbg']:.3f} ({d['worst_vs_fw_davbg_at']}), "
                             f"{d['n_worse_than_fw_davbg_1pct']}/{d['n']} > +1 %")
            if "geomean_vs_ref_op" in d:
                parts.append(f"vs ref-op geo-mean {d['geomean_vs_ref_op']:.3f}")
            if "failsafe_expected" in d:
                parts.append(f"fail-safe {d['failsafe_seen']}/{d['failsafe_expected']}")
            if d.get("errors"):
                parts.append(f"{d['errors']} errors")
            lines.append(f"{m:<9} {split:<6}: " + "; ".join(parts))
    for r in res.rows:
        for m, e in r["errors"].items():
            lines.append(f"error: {r['scenario']} {r['metric']} {m}: {e}")
    return "\n".join(lines)


def heatmap(res, path: str) -> str:
    """Two heat maps side by side: each figure as a ratio to fw-davbg and to ref-op (log
    colour scale centred on 1, green better, red worse), the value written in each cell."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import TwoSlopeNorm
    rows = [r for r in res.rows if r["criterion"] != "failsafe"]
    labels = [f"{r['scenario']} {r['metric']} [{r['split'][:2]}]" for r in rows]
    models = res.models
    fig, axes = plt.subplots(1, 2, figsize=(4 + 2.2 * len(models), 1.2 + 0.22 * len(rows)),
                             constrained_layout=True)
    for ax, ref in zip(axes, ("fw_davbg", "ref_op")):
        a = np.full((len(rows), len(models)), np.nan)
        for i, r in enumerate(rows):
            for j, m in enumerate(models):
                v = r[f"vs_{ref}"].get(m)
                if v:
                    a[i, j] = math.log2(v)
        lim = max(0.05, float(np.nanmax(np.abs(a)))) if np.isfinite(a).any() else 1.0
        im = ax.imshow(a, cmap="RdYlGn_r", norm=TwoSlopeNorm(0.0, -lim, lim), aspect="auto")
        for i in range(len(rows)):
            for j in range(len(models)):
                if np.isfinite(a[i, j]):
                    ax.text(j, i, f"{2 ** a[i, j]:.2f}", ha="center", va="center", fontsize=6)
        ax.set_xticks(range(len(models)), models, fontsize=7)
        ax.set_yticks(range(len(rows)), labels if ref == "fw_davbg" else [""] * len(rows),
                      fontsize=6)
        ax.set_title(f"ratio to {ref.replace('_', '-')}", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.5, label="log2 ratio")
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
