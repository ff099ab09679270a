"""Plots of a study's table (`./satmd study FILE --report`, api.study + make_report).

    paths = make_report(df, spec, out_dir, fmt="pdf")   # the files written (pdf|svg|png)

What is drawn depends on the study's kind (its module's report(): study/kind_<name>.py; the
plots of each kind: tools/README.md, Results); without a spec, as a grid over every column
that varies and is not an index. Axis labels come from the parameter table
(satmd_tools.analysis.figures.param_label), the project style throughout. Indices are
minimised (smaller I1/I2 is better). matplotlib with the Agg backend, no display.
"""

from __future__ import annotations

import math
import os
import re
import sys

from satmd_tools._lazy import numpy as np

from ..analysis import figures
from ..analysis.figures import _plt, short_label
from .vocab import INDEX_NAMES as INDEX_COLUMNS

LABELS = {"I1": "I1 = max H (peak of the normalised FRM)",
          "I2": "I2 = integral of H dr",
          "x_rms_m": "primary x RMS (m)", "x_peak_m": "primary |x| peak (m)",
          "a_rms_mps2": "primary x'' RMS (m/s²)", "a_peak_mps2": "primary |x''| peak (m/s²)",
          "r_peak": "r at the peak", "damper_power_W": "damper power (W)",
          "on_fraction": "fraction of time ON"}
NOT_PARAMS = {"seed", "model", "version", "commit", "git_commit", "git_describe", "point",
              "wall_s", "total_wall_s", "sim_s",
              "key", "hash", "run", "eval", "study", "kind", "error", "status", "batch"}


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _label(col: str) -> str:
    return LABELS.get(col) or figures.param_label(col)


def pareto_mask(a, b) -> np.ndarray:
    """Non-dominated points when minimising both a and b: True where no other point is
    <= in both and < in one. NaNs are never on the front. O(n log n)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    mask = np.zeros(len(a), dtype=bool)
    idx = np.flatnonzero(np.isfinite(a) & np.isfinite(b))
    order = idx[np.lexsort((b[idx], a[idx]))]  # by a, then b
    best_b = math.inf
    last = None
    for i in order:
        if b[i] < best_b:
            mask[i] = True
            best_b = b[i]
            last = (a[i], b[i])
        elif last is not None and (a[i], b[i]) == last:
            mask[i] = True  # an exact duplicate of a front point is not dominated by it
    return mask


def pareto_front(df, x: str = "I1", y: str = "I2"):
    """The rows of df on the (x, y) Pareto front, sorted by x."""
    return df[pareto_mask(df[x], df[y])].sort_values(x)


def _varied(df, spec) -> list:
    """Column names of the varied keys, in the spec's order."""
    keys = getattr(spec, "varied", None)
    if keys:
        return [k for k in keys if k in df.columns]
    return [c for c in df.columns if c not in INDEX_COLUMNS and c not in NOT_PARAMS and
            not c.startswith("_") and df[c].dtype.kind in "fiu" and df[c].nunique() > 1]


def _indices(df, spec) -> list:
    want = list(getattr(spec, "indices", None) or [])
    want += [k for k in ("I1", "I2") if k not in want]
    return [k for k in want if k in df.columns and df[k].notna().any()]


_FORMAT = ["png"]  # make_report's fmt while it runs


def _save(fig, out_dir, name) -> list:
    """[the path written]: fig as out_dir/name in make_report's format."""
    fig.tight_layout()
    return [figures.save(fig, os.path.join(out_dir, name), _FORMAT[0])]


def _title(spec, df, extra=""):
    name = getattr(spec, "name", None) or "study"
    model = getattr(spec, "model", None)
    if model is None and "model" in df.columns and df["model"].nunique() == 1:
        model = df["model"].iloc[0]
    t = f"{name} ({model})" if model else name
    return f"{t}: {extra}" if extra else t


def line_plots(df, keys, indices, out_dir, spec=None) -> list:
    """Each index against each key (the best over the other keys at each value), one PNG
    per key with one panel per index; the best point of each index marked."""
    written = []
    for key in keys:
        fig, axes = _plt().subplots(len(indices), 1, figsize=(6.4, 2.6 * len(indices)),
                                    sharex=True, squeeze=False)
        for ax, idx in zip(axes[:, 0], indices):
            g = df.groupby(key)[idx].min().sort_index()
            ax.plot(g.index.values, g.values, "o-", ms=3.5, lw=1.4)
            if len(g):
                kbest = g.idxmin()
                ax.plot([kbest], [g[kbest]], "r*", ms=13,
                        label=f"best {idx} {g[kbest]:.4g} at {key} = {kbest:.4g}")
                ax.legend(fontsize=8, loc="best")
            ax.set_ylabel(_label(idx) if len(indices) == 1 else idx)
            ax.grid(True, alpha=0.35)
        axes[-1, 0].set_xlabel(_label(key))
        extra = f"best over the other keys at each {key}" if len(keys) > 1 else ""
        axes[0, 0].set_title(_title(spec, df, extra), fontsize=9 if extra else 10)
        written += _save(fig, out_dir, f"line_{_safe(key)}.png")
    return written


def map_plots(df, kx, ky, indices, out_dir, spec=None) -> list:
    """A map of each index over (kx, ky), the best cell marked (the minimum over any
    further keys at each cell)."""
    written = []
    for idx in indices:
        tab = df.groupby([ky, kx])[idx].min().unstack(kx).sort_index().sort_index(axis=1)
        xs, ys, z = tab.columns.values.astype(float), tab.index.values.astype(float), tab.values
        fig, ax = _plt().subplots(figsize=(6.6, 5.0))
        if len(xs) >= 2 and len(ys) >= 2:
            m = ax.pcolormesh(_edges(xs), _edges(ys), z, shading="flat", cmap="viridis_r")
            if np.isfinite(z).sum() >= 4:
                cs = ax.contour(xs, ys, z, colors="w", linewidths=0.6, alpha=0.7)
                ax.clabel(cs, fontsize=7, fmt="%.3g")
        else:
            m = ax.scatter(df[kx], df[ky], c=df[idx], cmap="viridis_r", s=50)
        fig.colorbar(m, ax=ax, label=_label(idx))
        if df[idx].notna().any():
            b = df.loc[df[idx].idxmin()]
            ax.plot([b[kx]], [b[ky]], "r*", ms=16, mec="k",
                    label=f"best {idx} {b[idx]:.4g}: {kx} = {b[kx]:.4g}, {ky} = {b[ky]:.4g}")
            ax.legend(fontsize=8, loc="upper right")
        ax.set(xlabel=_label(kx), ylabel=_label(ky))
        ax.set_title(_title(spec, df, f"{idx} over {kx} x {ky}"), fontsize=10)
        written += _save(fig, out_dir, f"map_{idx}_{_safe(kx)}_{_safe(ky)}.png")
    return written


def _edges(v):
    v = np.asarray(v, dtype=float)
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def pareto_plot(df, out_dir, spec=None, x="I1", y="I2") -> list:
    """All points in the (x, y) plane, the non-dominated ones highlighted and joined; when
    the front fills a small corner of the cloud a second panel zooms on it. The front's
    points (distinct values only) are numbered and their settings listed beside the axes."""
    if x not in df.columns or y not in df.columns or df[[x, y]].dropna().empty:
        return []
    front = pareto_front(df, x, y).drop_duplicates([x, y])
    span = lambda d, c: float(d[c].max() - d[c].min()) or 1.0  # noqa: E731
    zoom = len(front) >= 2 and (span(front, x) < 0.3 * span(df, x) or
                                span(front, y) < 0.3 * span(df, y))
    fig, axes = _plt().subplots(1, 2 if zoom else 1, figsize=(7.6 if zoom else 5.6, 4.0),
                                squeeze=False)
    for ax in axes[0]:
        ax.scatter(df[x], df[y], s=12, c="0.6", label=f"all runs ({len(df)})")
        ax.plot(front[x], front[y], "o-", color="C3", ms=5, lw=1.3,
                label=f"non-dominated ({len(front)})")
        ax.set_xlabel(_label(x))
        ax.grid(True, alpha=0.35)
    axes[0, 0].set_ylabel(_label(y))
    axes[0, 0].legend(loc="upper left")
    last = axes[0, -1]
    if zoom:
        mx, my = 0.08 * span(front, x), 0.08 * span(front, y)
        last.set_xlim(front[x].min() - mx, front[x].max() + mx)
        last.set_ylim(front[y].min() - my, front[y].max() + my)
        last.set_title("the front", loc="left")
    keys = _varied(df, spec)
    shown = front.head(12)
    texts = [", ".join(f"{short_label(k)} {r[k]:.3g}" for k in keys[:2]) for _, r in
             shown.iterrows()]
    if any(texts):
        figures.numbered_points(last, shown[x], shown[y], texts, title="front:")
    fig.suptitle(_title(spec, df, f"{x}-{y} Pareto front"), fontsize=10)
    return _save(fig, out_dir, f"pareto_{x}_{y}.png")


def mc_stats(values) -> dict:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return {"n": 0}
    p5, p50, p95 = np.percentile(v, [5, 50, 95])
    return {"n": int(len(v)), "mean": float(v.mean()), "std": float(v.std(ddof=1)) if
            len(v) > 1 else 0.0, "min": float(v.min()), "p5": float(p5), "p50": float(p50),
            "p95": float(p95), "max": float(v.max())}


def histograms(df, indices, out_dir, spec=None) -> list:
    written = []
    for idx in indices:
        st = mc_stats(df[idx])
        if st["n"] == 0:
            continue
        fig, ax = _plt().subplots(figsize=(6.4, 4.4))
        ax.hist(df[idx].dropna(), bins=max(8, min(40, int(math.sqrt(st["n"]) * 2))),
                color="C0", alpha=0.75, edgecolor="w")
        ax.axvline(st["mean"], color="k", lw=1.6, label=f"mean {st['mean']:.4g}")
        ax.axvspan(st["mean"] - st["std"], st["mean"] + st["std"], color="k", alpha=0.08,
                   label=f"± std {st['std']:.3g}")
        for p, ls in (("p5", ":"), ("p50", "--"), ("p95", ":")):
            ax.axvline(st[p], color="C3", ls=ls, lw=1.2, label=f"{p[1:]} % {st[p]:.4g}")
        ax.set(xlabel=_label(idx), ylabel="runs")
        ax.legend(fontsize=8)
        ax.set_title(_title(spec, df, f"{idx} over {st['n']} runs"), fontsize=10)
        written += _save(fig, out_dir, f"hist_{idx}.png")
    return written


def mc_scatter(df, keys, indices, out_dir, spec=None) -> list:
    if not keys:
        return []
    fig, axes = _plt().subplots(len(indices), len(keys), squeeze=False,
                                figsize=(3.0 * len(keys) + 0.8, 2.6 * len(indices)))
    for i, idx in enumerate(indices):
        for j, k in enumerate(keys):
            ax = axes[i, j]
            ax.scatter(df[k], df[idx], s=8, alpha=0.7)
            ax.grid(True, alpha=0.3)
            if i == len(indices) - 1:
                ax.set_xlabel(_label(k), fontsize=8)
            if j == 0:
                ax.set_ylabel(idx)
    axes[0, 0].set_title(_title(spec, df), fontsize=9, loc="left")
    return _save(fig, out_dir, "mc_scatter.png")


def _objective(df, spec):
    """The objective of each row and its name ("I1", "I1 + 0.5 I2")."""
    obj = getattr(spec, "objective", None) or {"I1": 1.0}
    name = " + ".join(f"{w:g} {k}" if w != 1 else k for k, w in obj.items())
    if "objective" in df.columns:
        return df["objective"].to_numpy(dtype=float), name
    return sum(w * df[k].to_numpy(dtype=float) for k, w in obj.items()), name


def _evaluations(df, spec):
    """The rows in evaluation order, their objective and its name."""
    order = next((c for c in ("eval", "evaluation", "n_eval", "point", "run")
                  if c in df.columns), None)
    d = df.sort_values(order) if order else df
    return (d, *_objective(d, spec))


def history_plot(df, out_dir, spec=None) -> list:
    """Objective per evaluation (in evaluation order) and the best so far."""
    d, f, name = _evaluations(df, spec)
    n = np.arange(1, len(f) + 1)
    best = np.fmin.accumulate(np.where(np.isfinite(f), f, np.inf))
    fig, ax = _plt().subplots(figsize=(6.4, 4.2))
    ax.plot(n, f, "o", ms=3.5, color="0.5", label="evaluation")
    ax.plot(n, best, "-", color="C3", lw=1.8, label=f"best so far {best[-1]:.4g}")
    ax.set(xlabel="evaluation", ylabel=f"objective ({name})")
    ax.grid(True, alpha=0.35)
    ax.legend(fontsize=8)
    ax.set_title(_title(spec, d, f"{len(f)} evaluations"), fontsize=10)
    return _save(fig, out_dir, "history.png")


def trajectory_plot(df, kx, ky, out_dir, spec=None) -> list:
    """An optimiser's path over two keys: the evaluations in order, coloured by the
    objective, the start and the best marked (path_<k1>_<k2>.png)."""
    d, f, name = _evaluations(df, spec)
    fig, ax = _plt().subplots(figsize=(6.4, 5.0))
    ax.plot(d[kx], d[ky], "-", color="0.75", lw=0.8, zorder=1)
    m = ax.scatter(d[kx], d[ky], c=f, cmap="viridis_r", s=28, zorder=2)
    fig.colorbar(m, ax=ax, label=f"objective ({name})")
    ax.plot([d[kx].iloc[0]], [d[ky].iloc[0]], "ks", ms=8, mfc="none", label="start")
    if np.isfinite(f).any():
        i = int(np.nanargmin(f))
        ax.plot([d[kx].iloc[i]], [d[ky].iloc[i]], "r*", ms=16, mec="k",
                label=f"best {f[i]:.4g}: {kx} = {d[kx].iloc[i]:.4g}, {ky} = {d[ky].iloc[i]:.4g}")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.35)
    ax.set(xlabel=_label(kx), ylabel=_label(ky))
    ax.set_title(_title(spec, d, f"optimiser path, {len(d)} evaluations"), fontsize=10)
    return _save(fig, out_dir, f"path_{_safe(kx)}_{_safe(ky)}.png")


def optuna_plots(df, keys, indices, out_dir, spec=None) -> list:
    """Optuna's parallel-coordinate plot and fANOVA importance of the first index, from
    the table (satmd_tools.study.insight.as_optuna: one trial per run)."""
    keys = [k for k in keys if k in df and df[k].nunique() > 1]
    if len(keys) < 2 or len(df) < 8 or not indices:
        return []
    import warnings
    from optuna.visualization import matplotlib as ovm
    from . import insight
    plt = _plt()
    target = indices[0]
    study = insight.as_optuna(df, keys, [target])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with figures.style():
            ax = ovm.plot_parallel_coordinate(study, target_name=target)
            ax.figure.set_size_inches(6.3, 3.6)
            ax.set_xticklabels([short_label(t.get_text()) for t in ax.get_xticklabels()],
                               rotation=0)
            ax.set_title(_title(spec, df, f"parallel coordinates, coloured by {target}"))
            written = _save(ax.figure, out_dir, f"parallel_{target}.png")
            imp = insight.importances(df, keys, target)
            fig, ax = plt.subplots(figsize=(5.0, 0.5 + 0.45 * len(imp)))
            names = list(imp)[::-1]
            ax.barh([_label(k) for k in names], [100 * imp[k] for k in names], color="C0")
            for i, k in enumerate(names):
                ax.text(100 * imp[k], i, f" {100 * imp[k]:.1f} %", va="center", fontsize=7)
            ax.set(xlabel=f"main-effect share of the variance of {target} (%)", xlim=(0, 115))
            ax.set_title(_title(spec, df, "parameter importance"))
            written += _save(fig, out_dir, f"importance_{target}.png")
    plt.close("all")
    return written


def frm_overlay(df, spec, out_dir, n: int = 5) -> list:
    """The stored FRM curves (keep = ["frm"]: OUT/frm/<key>.parquet) of the n best runs."""
    from ..analysis import curves
    from ..analysis.plot import frm_figure
    frm_dir = os.path.join(out_dir, "frm")
    if not os.path.isdir(frm_dir) or df.empty:
        return []
    obj, _ = _objective(df, spec)
    order = np.argsort(np.where(np.isfinite(obj), obj, np.inf))[:n]
    keys = _varied(df, spec)
    cs, labels = [], []
    for i in order:
        row = df.iloc[int(i)]
        path = os.path.join(frm_dir, f"{row['key']}.parquet")
        if not os.path.exists(path):
            continue
        c = curves.read(path)
        cs.append((str(row["model"]), c["r"].to_numpy(), c["H"].to_numpy(),
                   row.get("I1"), row.get("I2")))
        labels.append(f"point {int(row['point'])}: " +
                      ", ".join(f"{short_label(k)} {row[k]:.4g}" for k in keys[:3]))
    if not cs:
        return []
    return [frm_figure(cs, os.path.join(out_dir, "frm_best.png"), labels=labels, fmt=_FORMAT[0],
                       title=_title(spec, df, f"FRM of the {len(cs)} best runs"))]


def make_report(df, spec=None, out_dir: str = ".", fmt: str = "pdf") -> list:
    """Write the study's plots (see the module docstring) into out_dir (created if needed)
    in fmt (pdf, svg or png); returns the paths written."""
    from . import kinds
    _FORMAT[0] = figures.check_format(fmt)
    os.makedirs(out_dir, exist_ok=True)
    if "error" in df.columns:
        df = df[df["error"].isna()]
    if df.empty:
        return []
    kind = kinds.KIND[getattr(spec, "kind", None) or "grid"]   # without a spec: as a grid
    keys, indices = _varied(df, spec), _indices(df, spec)
    with figures.style():
        return (kind.report(sys.modules[__name__], df, keys, indices, out_dir, spec) +
                frm_overlay(df, spec, out_dir))
