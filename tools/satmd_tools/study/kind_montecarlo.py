"""kind = "montecarlo" (or "monte-carlo", "mc"): [montecarlo] runs, seed and
[montecarlo.vary], per key a distribution around the nominal value (the model's, or the
[set] value when the key is in [set] too); draws: satmd_tools.study.spaces."""

from __future__ import annotations

from dataclasses import dataclass

from .spaces import DISTRIBUTIONS, draw_montecarlo, vary_entry
from .vocab import NOVALUE

NAME, ORDER, ALIASES = "montecarlo", 3, {"monte-carlo": "montecarlo", "mc": "montecarlo"}
TABLE, TABLE_ALIASES, KEYS = "montecarlo", (), ("runs", "seed", "vary")
SET_MAY_OVERLAP = True    # [set] is the nominal value the distribution is around


@dataclass
class MonteCarloSpec:
    runs: int
    seed: int
    vary: dict                 # key -> {"dist": ..., "low"/"high"/"tol"/"nominal"/"sd"}


def parse(ctx, d, spec) -> None:
    from ..params import emu
    t = ctx.table(d, TABLE, NAME, "montecarlo.toml", KEYS)
    runs = ctx.int(("montecarlo", "runs"), t.get("runs", 100), 1)
    seed = ctx.int(("montecarlo", "seed"), t.get("seed", 0), 0)
    vary = t.get("vary")
    if not isinstance(vary, dict) or not vary:
        ctx.fail(("montecarlo", "vary"), NOVALUE, "needs a [montecarlo.vary] table with keys",
                 f'"key" = {{ tol = 0.2, dist = "uniform" }}; dist one of '
                 f'{", ".join(DISTRIBUTIONS)}')
    keys = {ctx.check_key(("montecarlo", "vary"), k, v): (k, v)   # every key first, then
            for k, v in ctx.flatten(vary).items()}                 # their distributions
    nominal = emu.resolved_params(spec.model, spec.set)
    spec.montecarlo = MonteCarloSpec(runs, seed, {
        key: vary_entry(ctx, ("montecarlo", "vary", k), key, v, nominal)
        for key, (k, v) in keys.items()})


def varied(spec) -> list:
    return list(spec.montecarlo.vary)


def total(spec) -> int:
    return spec.montecarlo.runs


def run(spec, study, out_dir, workers) -> dict:
    mc = spec.montecarlo
    study.evaluate(draw_montecarlo(mc.vary, mc.runs, mc.seed))
    return {}


def summary(s) -> None:
    """The distribution of each index."""
    cols = ["mean", "std", "min", "5%", "50%", "95%", "max"]
    stats = s.ok[s.indices].describe(percentiles=[0.05, 0.5, 0.95]).T
    stats.insert(0, "index", stats.index)
    s.table(stats[["index", *cols]], ["index", *cols])


def report(r, df, keys, indices, out_dir, spec) -> list:
    return (r.histograms(df, indices, out_dir, spec) +
            r.mc_scatter(df, [k for k in keys if not k.endswith("seed")][:6], indices,
                         out_dir, spec) +
            r.pareto_plot(df, out_dir, spec))
