"""What a study's table says beyond its best row: parameters that change nothing, duplicate
results, parameter importance, and the table as an Optuna study (for Optuna's plots).

A key is inert (inert(df, keys, indices) -> {key: reason}) when, at every combination of
the other varied keys that the table has with two or more of its values, the indices are
bit-for-bit the same (the emulator is deterministic: e.g. controller.w_per_s under ref-dbg,
whose law ignores w). That needs
rows that differ in that key alone (a grid); for scattered points (an optimiser's, Monte
Carlo's) no key is called inert: the summary prints each key's importance instead (its
main-effect share of the first index's variance; with tens of points a share under
~10 % cannot be told from none). Duplicate rows are collapsed in the best list.
"""

from __future__ import annotations

import math


def _ok(df):
    return df[df["error"].isna()] if "error" in df else df


def inert(df, keys, indices) -> dict:
    df = _ok(df)
    indices = [ix for ix in indices if ix in df]
    out = {}
    if not indices or len(df) < 3:
        return out
    for k in keys:
        if k not in df or df[k].nunique(dropna=True) < 2:
            continue
        others = [o for o in keys if o != k and o in df]
        groups = df.groupby(others, dropna=False) if others else [((), df)]
        tested = [g for _, g in groups if g[k].nunique() > 1]   # k varies within the group
        if tested and not any(g[ix].nunique(dropna=False) > 1 for g in tested for ix in indices):
            n = len(tested)
            out[k] = (f"the indices are identical at every value of {k} "
                      f"({n} setting{'s' if n != 1 else ''} of the other keys)")
    return out


def collapse(df, indices):
    """Rows whose indices repeat an earlier row's exactly are dropped: (frame, n dropped)."""
    cols = [ix for ix in indices if ix in df]
    if not cols:
        return df, 0
    keep = ~df[cols].round(12).duplicated(keep="first")
    return df[keep], int((~keep).sum())


def as_optuna(df, keys, targets):
    """An in-memory Optuna study with one COMPLETE trial per successful row: the params are
    the varied keys (FloatDistribution over the table's range), the values the targets."""
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    df = _ok(df).dropna(subset=list(targets))
    dists = {k: optuna.distributions.FloatDistribution(float(df[k].min()), float(df[k].max()))
             for k in keys if df[k].max() > df[k].min()}
    study = optuna.create_study(directions=["minimize"] * len(targets))
    trials = []
    for _, r in df.iterrows():
        vals = [float(r[t]) for t in targets]
        if not all(math.isfinite(v) for v in vals):
            continue
        trials.append(optuna.trial.create_trial(
            params={k: float(r[k]) for k in dists}, distributions=dists,
            values=vals if len(vals) > 1 else None, value=vals[0] if len(vals) == 1 else None))
    study.add_trials(trials)
    return study


def importances(df, keys, target: str, bins: int = 8) -> dict:
    """The first-order (main-effect) share of target's variance per key: the variance of
    target's mean over quantile bins of the key (its distinct values for a grid axis)
    over target's total variance; for scattered values with the small-sample bias removed
    (the between-bin variance a key with no effect shows from sampling alone). 0 for a key
    that changes nothing, near 1 for a key that explains it all; keys sorted most important
    first. (Optuna's fANOVA would need scikit-learn; this needs nothing and is exact on a
    grid.)"""
    import numpy as np
    import pandas as pd
    d = _ok(df).dropna(subset=[target])
    d = d[np.isfinite(d[target].to_numpy(dtype=float))]
    y = d[target].to_numpy(dtype=float)
    total = float(np.var(y)) if len(y) > 1 else 0.0
    out = {}
    for k in keys:
        if k not in d or d[k].nunique() < 2 or total == 0.0:
            out[k] = 0.0
            continue
        x = d[k]
        binned = x.nunique() > bins   # scattered values; a grid axis groups by its values
        groups = pd.qcut(x.rank(method="first"), bins, labels=False) if binned else x
        g = d.groupby(groups)[target]
        means, sizes, var_in = g.mean().to_numpy(), g.size().to_numpy(), g.var(ddof=1)
        between = float(np.sum(sizes * (means - y.mean()) ** 2) / len(y))
        # the between-bin variance a key with no effect still shows: ~ (bins - 1)/n x within
        within = float(np.nansum((sizes - 1) * var_in.to_numpy()) / len(y))
        # (a grid's axis is balanced: the other keys' effects cancel in its means exactly)
        bias = (len(means) - 1) / max(len(y) - len(means), 1) * within if binned else 0.0
        out[k] = max(0.0, between - bias) / total
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


__all__ = ["as_optuna", "collapse", "importances", "inert"]
