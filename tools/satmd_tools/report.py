"""Plots of a study's table (`./satmd study FILE --report`, api.study + make_report).

    paths = make_report(df, spec, out_dir)    # the PNG files written

What is drawn depends on the study (spec.kind, spec.varied; without a spec: every column
that varies and is not an index):
  grid, one key      each index against the key, the best point marked   (line_<key>.png)
  grid, two or more  a map of each index over the first two keys, the best point marked;
                     with more keys, the best over the others at each cell  (map_<I>_<k1>_<k2>.png)
                     and a line plot per key of the best over the others
  optimise           objective and best-so-far against the evaluation number (history.png),
                     the path over the first two keys (path_<k1>_<k2>.png)
  montecarlo         histogram of I1 (and I2) with mean, std and 5/50/95 % percentiles
                     (hist_<I>.png), and each index against each varied key (mc_scatter.png)
  every kind         I1 against I2 with the non-dominated (Pareto) points highlighted
                     (pareto_I1_I2.png)
Indices are minimised (smaller I1/I2 is better). matplotlib with the Agg backend, no display.
"""

from __future__ import annotations

import math
import os
import re

import numpy as np

INDEX_COLUMNS = ("I1", "I2", "r_peak", "x_rms_m", "x_peak_m", "a_rms_mps2", "a_peak_mps2",
                 "damper_power_W", "on_fraction")
LABELS = {"I1": "I1 = max H (peak of the normalised FRM)",
          "I2": "I2 = integral of H dr",
          "x_rms_m": "primary x RMS (m)", "x_peak_m": "primary |x| peak (m)",
          "a_rms_mps2": "primary x'' RMS (m/s²)", "a_peak_mps2": "primary |x''| peak (m/s²)",
          "r_peak": "r at the peak", "damper_power_W": "damper power (W)",
          "on_fraction": "fraction of time ON"}
NOT_PARAMS = {"seed", "model", "version", "commit", "git_commit", "git_describe", "point",
              "wall_s", "total_wall_s", "sim_s",
              "key", "hash", "run", "eval", "study", "kind", "error", "status", "batch"}


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _label(col: str) -> str:
    return LABELS.get(col, col)


def pareto_mask(a, b) -> np.ndarray:
    """Non-dominated points when minimising both a and b: True where no other point is
    <= in both and < in one. NaNs are never on the front. O(n log n)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    mask = np.zeros(len(a), dtype=bool)
    idx = np.flatnonzero(ok)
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


def _param_column(df, key: str):
    for c in (key, f"param.{key}", f"params.{key}", f"p.{key}"):
        if c in df.columns:
            return c
    return None


def _varied(df, spec) -> list:
    """Column names of the varied keys, in the spec's order."""
    keys = list(getattr(spec, "varied", None) or []) if spec is not None else []
    if keys:
        return [c for c in (_param_column(df, k) for k in keys) if c is not None]
    out = []
    for c in df.columns:
        if c in INDEX_COLUMNS or c in NOT_PARAMS or c.startswith("_"):
            continue
        s = df[c]
        if s.dtype.kind in "fiu" and s.nunique(dropna=True) > 1:
            out.append(c)
    return out


def _indices(df, spec) -> list:
    want = list(getattr(spec, "indices", None) or []) if spec is not None else []
    for k in ("I1", "I2"):
        if k not in want:
            want.append(k)
    return [k for k in want if k in df.columns and df[k].notna().any()]


def _best(df, col):
    s = df[col]
    return df.loc[s.idxmin()] if s.notna().any() else None


def _save(fig, path, written):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    written.append(path)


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
    plt = _plt()
    written = []
    for key in keys:
        fig, axes = plt.subplots(len(indices), 1, figsize=(6.4, 2.6 * len(indices)),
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
        axes[-1, 0].set_xlabel(key)
        if len(keys) > 1:
            axes[0, 0].set_title(_title(spec, df, f"best over the other keys at each {key}"),
                                 fontsize=9)
        else:
            axes[0, 0].set_title(_title(spec, df), fontsize=10)
        _save(fig, os.path.join(out_dir, f"line_{_safe(key)}.png"), written)
    return written


def map_plots(df, kx, ky, indices, out_dir, spec=None) -> list:
    """A map of each index over (kx, ky), the best cell marked (the minimum over any
    further keys at each cell)."""
    plt = _plt()
    written = []
    for idx in indices:
        tab = df.groupby([ky, kx])[idx].min().unstack(kx).sort_index().sort_index(axis=1)
        xs, ys, z = tab.columns.values.astype(float), tab.index.values.astype(float), tab.values
        fig, ax = plt.subplots(figsize=(6.6, 5.0))
        if len(xs) >= 2 and len(ys) >= 2:
            m = ax.pcolormesh(_edges(xs), _edges(ys), z, shading="flat", cmap="viridis_r")
            if np.isfinite(z).sum() >= 4:
                cs = ax.contour(xs, ys, z, colors="w", linewidths=0.6, alpha=0.7)
                ax.clabel(cs, fontsize=7, fmt="%.3g")
        else:
            m = ax.scatter(df[kx], df[ky], c=df[idx], cmap="viridis_r", s=50)
        fig.colorbar(m, ax=ax, label=_label(idx))
        b = _best(df, idx)
        if b is not None:
            ax.plot([b[kx]], [b[ky]], "r*", ms=16, mec="k",
                    label=f"best {idx} {b[idx]:.4g}: {kx} = {b[kx]:.4g}, {ky} = {b[ky]:.4g}")
            ax.legend(fontsize=8, loc="upper right")
        ax.set_xlabel(kx)
        ax.set_ylabel(ky)
        ax.set_title(_title(spec, df, f"{idx} over {kx} x {ky}"), fontsize=10)
        _save(fig, os.path.join(out_dir, f"map_{idx}_{_safe(kx)}_{_safe(ky)}.png"), written)
    return written


def _edges(v):
    v = np.asarray(v, dtype=float)
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def pareto_plot(df, out_dir, spec=None, x="I1", y="I2") -> list:
    """All points in the (x, y) plane, the non-dominated ones highlighted and joined."""
    if x not in df.columns or y not in df.columns or df[[x, y]].dropna().empty:
        return []
    plt = _plt()
    mask = pareto_mask(df[x], df[y])
    front = df[mask].sort_values(x)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.scatter(df[x], df[y], s=14, c="0.6", label=f"all runs ({len(df)})")
    ax.plot(front[x], front[y], "o-", color="C3", ms=6, lw=1.5,
            label=f"non-dominated ({len(front)})")
    keys = _varied(df, spec)
    for _, r in front.head(12).iterrows():
        txt = ", ".join(f"{k.split('.')[-1]}={r[k]:.3g}" for k in keys[:2])
        if txt:
            ax.annotate(txt, (r[x], r[y]), fontsize=6.5, xytext=(4, 4),
                        textcoords="offset points")
    ax.set_xlabel(_label(x))
    ax.set_ylabel(_label(y))
    ax.grid(True, alpha=0.35)
    ax.legend(fontsize=8)
    ax.set_title(_title(spec, df, f"{x}-{y} Pareto front"), fontsize=10)
    written = []
    _save(fig, os.path.join(out_dir, f"pareto_{x}_{y}.png"), written)
    return written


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
    plt = _plt()
    written = []
    for idx in indices:
        st = mc_stats(df[idx])
        if st["n"] == 0:
            continue
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        ax.hist(df[idx].dropna(), bins=max(8, min(40, int(math.sqrt(st["n"]) * 2))),
                color="C0", alpha=0.75, edgecolor="w")
        ax.axvline(st["mean"], color="k", lw=1.6, label=f"mean {st['mean']:.4g}")
        ax.axvspan(st["mean"] - st["std"], st["mean"] + st["std"], color="k", alpha=0.08,
                   label=f"± std {st['std']:.3g}")
        for p, ls in (("p5", ":"), ("p50", "--"), ("p95", ":")):
            ax.axvline(st[p], color="C3", ls=ls, lw=1.2, label=f"{p[1:]} % {st[p]:.4g}")
        ax.set_xlabel(_label(idx))
        ax.set_ylabel("runs")
        ax.legend(fontsize=8)
        ax.set_title(_title(spec, df, f"{idx} over {st['n']} runs"), fontsize=10)
        _save(fig, os.path.join(out_dir, f"hist_{idx}.png"), written)
    return written


def mc_scatter(df, keys, indices, out_dir, spec=None) -> list:
    if not keys:
        return []
    plt = _plt()
    fig, axes = plt.subplots(len(indices), len(keys), squeeze=False,
                             figsize=(3.0 * len(keys) + 0.8, 2.6 * len(indices)))
    for i, idx in enumerate(indices):
        for j, k in enumerate(keys):
            ax = axes[i, j]
            ax.scatter(df[k], df[idx], s=8, alpha=0.7)
            ax.grid(True, alpha=0.3)
            if i == len(indices) - 1:
                ax.set_xlabel(k, fontsize=8)
            if j == 0:
                ax.set_ylabel(idx)
    axes[0, 0].set_title(_title(spec, df), fontsize=9, loc="left")
    written = []
    _save(fig, os.path.join(out_dir, "mc_scatter.png"), written)
    return written


def _objective(df, spec):
    obj = getattr(spec, "objective", None) if spec is not None else None
    if isinstance(obj, str):
        obj = {obj: 1.0}
    if not obj:
        obj = {"I1": 1.0}
    if "objective" in df.columns:
        return df["objective"].to_numpy(dtype=float), obj
    return sum(w * df[k].to_numpy(dtype=float) for k, w in obj.items()), obj


def history_plot(df, out_dir, spec=None) -> list:
    """Objective per evaluation (in evaluation order) and the best so far."""
    order = next((c for c in ("eval", "evaluation", "n_eval", "point", "run")
                  if c in df.columns), None)
    d = df.sort_values(order) if order else df
    f, obj = _objective(d, spec)
    n = np.arange(1, len(f) + 1)
    best = np.fmin.accumulate(np.where(np.isfinite(f), f, np.inf))
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(n, f, "o", ms=3.5, color="0.5", label="evaluation")
    ax.plot(n, best, "-", color="C3", lw=1.8, label=f"best so far {best[-1]:.4g}")
    name = " + ".join(f"{w:g} {k}" if w != 1 else k for k, w in obj.items())
    ax.set_xlabel("evaluation")
    ax.set_ylabel(f"objective ({name})")
    ax.grid(True, alpha=0.35)
    ax.legend(fontsize=8)
    ax.set_title(_title(spec, d, f"{len(f)} evaluations"), fontsize=10)
    written = []
    _save(fig, os.path.join(out_dir, "history.png"), written)
    return written


def trajectory_plot(df, kx, ky, out_dir, spec=None) -> list:
    """An optimiser's path over two keys: the evaluations in order, coloured by the
    objective, the start and the best marked (path_<k1>_<k2>.png)."""
    order = next((c for c in ("eval", "evaluation", "n_eval", "point", "run")
                  if c in df.columns), None)
    d = df.sort_values(order) if order else df
    f, obj = _objective(d, spec)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    ax.plot(d[kx], d[ky], "-", color="0.75", lw=0.8, zorder=1)
    m = ax.scatter(d[kx], d[ky], c=f, cmap="viridis_r", s=28, zorder=2)
    name = " + ".join(f"{w:g} {k}" if w != 1 else k for k, w in obj.items())
    fig.colorbar(m, ax=ax, label=f"objective ({name})")
    ax.plot([d[kx].iloc[0]], [d[ky].iloc[0]], "ks", ms=8, mfc="none", label="start")
    if np.isfinite(f).any():
        i = int(np.nanargmin(f))
        ax.plot([d[kx].iloc[i]], [d[ky].iloc[i]], "r*", ms=16, mec="k",
                label=f"best {f[i]:.4g}: {kx} = {d[kx].iloc[i]:.4g}, {ky} = {d[ky].iloc[i]:.4g}")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.35)
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    ax.set_title(_title(spec, d, f"optimiser path, {len(d)} evaluations"), fontsize=10)
    written = []
    _save(fig, os.path.join(out_dir, f"path_{_safe(kx)}_{_safe(ky)}.png"), written)
    return written


def make_report(df, spec=None, out_dir: str = ".") -> list:
    """Write the study's plots (see the module docstring) into out_dir (created if needed);
    returns the PNG paths written."""
    os.makedirs(out_dir, exist_ok=True)
    if "error" in df.columns:
        df = df[df["error"].isna()]
    if df.empty:
        return []
    kind = getattr(spec, "kind", None) if spec is not None else None
    keys = _varied(df, spec)
    indices = _indices(df, spec)
    if kind is None:
        kind = "grid"
    written = []
    if kind == "grid" and keys:
        if len(keys) >= 2:
            written += map_plots(df, keys[0], keys[1], indices, out_dir, spec)
        written += line_plots(df, keys, indices, out_dir, spec)
    elif kind == "optimise":
        written += history_plot(df, out_dir, spec)
        if len(keys) >= 2:
            written += trajectory_plot(df, keys[0], keys[1], out_dir, spec)
    elif kind == "montecarlo":
        written += histograms(df, indices, out_dir, spec)
        written += mc_scatter(df, [k for k in keys if not k.endswith("seed")][:6], indices,
                              out_dir, spec)
    written += pareto_plot(df, out_dir, spec)
    return written
