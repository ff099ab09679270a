"""Optimisation of any set of real keys for an index or a weighted sum of indices
([optimise]: tools/README.md, Studies). max_evals counts distinct points (a repeat costs
nothing); step is the first step as a fraction of each bound's width.

Both methods work in coordinates scaled to [0, 1] per key (so beta in 0.7..1 and w in
0..500 weigh alike) and never leave the bounds: Nelder-Mead through
scipy.optimize.minimize(method="Nelder-Mead", bounds=...) (scipy clips the simplex into the
box), CMA-ES through cma with its bounds option (cma's BoundTransform) and the seed.
Every evaluation is a row of the study table (the runner's evaluate_batch); max_evals is
held exactly: the evaluation that would exceed it is not run and the search stops.
CMA-ES evaluates a whole generation at once (popsize 6 for two keys), so it uses the
executor's workers; Nelder-Mead asks one point at a time (two at a shrink). Optuna's TPE,
CMA-ES and NSGA-II are methods too (satmd_tools.study.search). Which is better when,
measured: docs/studies.md, Search.
"""

from __future__ import annotations

import math

import numpy as np

from .vocab import FAILED, INDEX_NAMES, METHODS, OptimiseSpec, OptResult  # noqa: F401
from .vocab import NOVALUE as _NOVALUE
from .vocab import finite as _num

METHOD_ALIASES = {**{m: m for m in METHODS},
                  "neldermead": "nelder-mead", "nelder_mead": "nelder-mead", "nm": "nelder-mead",
                  "cmaes": "cma-es", "cma": "cma-es", "cma_es": "cma-es",
                  "optuna-cmaes": "optuna-cma-es",
                  "nsga2": "nsga-ii", "nsgaii": "nsga-ii", "nsga-2": "nsga-ii"}
DEFAULT_STEP = {**{m: 0.25 for m in METHODS}, "nelder-mead": 0.1}
MULTI_METHODS = ("nsga-ii", "tpe")   # the methods that take a list of objectives


def parse_optimise(ctx, t: dict):
    """[optimise] -> OptimiseSpec (kind_optimise.py calls this; errors through ctx.fail)."""
    from ..params import emu
    raw_method = t.get("method", "nelder-mead")
    method = METHOD_ALIASES.get(str(raw_method).lower()) if isinstance(raw_method, str) else None
    if method is None:
        ctx.fail(("optimise", "method"), raw_method, f"unknown method {raw_method!r}",
                 ", ".join(f'"{m}"' for m in METHODS))
    obj = t.get("objective", "I1")
    weights = {obj: 1.0} if isinstance(obj, str) else obj
    objectives = None
    if isinstance(obj, list):  # true multi-objective: a Pareto front, not a weighted sum
        if method not in MULTI_METHODS:
            ctx.fail(("optimise", "objective"), obj, f"a list of objectives needs a "
                     f"multi-objective method, not {method!r}",
                     'method = "nsga-ii" (or "tpe"), or one index / a table of weights')
        if len(obj) < 2 or len(set(obj)) != len(obj) or not all(isinstance(x, str) for x in obj):
            ctx.fail(("optimise", "objective"), obj, "needs two or more different index names",
                     '["I1", "I2"] or ["I1", "x_rms_m"]')
        objectives = list(obj)
        weights = {ix: 1.0 for ix in obj}
    if not isinstance(weights, dict) or not weights:
        ctx.fail(("optimise", "objective"), obj, "not an index or a table of weights",
                 '"I1" or { I1 = 1.0, I2 = 0.5 }')
    for ix, w in weights.items():
        if ix not in INDEX_NAMES:
            ctx.fail(("optimise", "objective", ix), obj, f"unknown index name '{ix}'",
                     ", ".join(INDEX_NAMES))
        if not _num(w):
            ctx.fail(("optimise", "objective", ix), obj, f"weight of {ix} is not a number",
                     "{ I1 = 1.0, I2 = 0.5 }")
    for name in ("start", "bounds"):
        if not isinstance(t.get(name), dict) or not t[name]:
            ctx.fail(("optimise", name), t.get(name, _NOVALUE), f"missing or empty {name}",
                     '{ "tmd.beta" = 0.852, ... }' if name == "start"
                     else '{ "tmd.beta" = [0.7, 1.0], ... } for every key of start')
    start, bounds = {}, {}
    for k, v in ctx.flatten(t["start"]).items():
        key = ctx.check_key(("optimise", "start"), k, v)
        p = emu.param_table()[key]
        if p["kind"] != "real":
            ctx.fail(("optimise", "start", k), v, f"{key} is {p['kind']}: the optimisers "
                     f"move real keys", "real keys of `./satmd params`")
        if not _num(v) or emu.check_value(key, v):
            ctx.fail(("optimise", "start", k), v, "start value not allowed",
                     emu.describe_range(p))
        start[key] = (k, float(v))
    bkeys = {ctx.check_key(("optimise", "bounds"), k, v): (k, v)
             for k, v in ctx.flatten(t["bounds"]).items()}
    for key, (k, v) in bkeys.items():
        if key not in start:
            ctx.fail(("optimise", "bounds", k), v, f"bounds for {key}, which start does not "
                     f"name", "bounds for exactly the keys of start")
    for key, (k, x0) in start.items():
        if key not in bkeys:
            ctx.fail(("optimise", "bounds"), t["bounds"], f"no bounds for {key}",
                     f'"{key}" = [lo, hi] for every key of start')
        bk, b = bkeys[key]
        if not (isinstance(b, list) and len(b) == 2 and all(_num(x) for x in b) and b[0] < b[1]):
            ctx.fail(("optimise", "bounds", bk), b, "bounds must be [lo, hi] with lo < hi",
                     "[lo, hi]")
        for x in b:
            if emu.check_value(key, x):
                ctx.fail(("optimise", "bounds", bk), b, f"bound {x:g} is outside {key}'s range",
                         emu.describe_range(emu.param_table()[key]))
        if not b[0] <= x0 <= b[1]:
            ctx.fail(("optimise", "start", k), x0, f"start is outside its bounds "
                     f"[{b[0]:g}, {b[1]:g}]", f"{b[0]:g} <= start <= {b[1]:g}")
        bounds[key] = (float(b[0]), float(b[1]))
    max_evals = ctx.int(("optimise", "max_evals"), t.get("max_evals", 80), 1, "an integer >= 1")
    seed = ctx.int(("optimise", "seed"), t.get("seed", 1), 1, "an integer >= 1",
                   " (cma reads 0 as a seed from the clock)")
    step = t.get("step", DEFAULT_STEP[method])
    if not _num(step) or not 0 < step <= 1:
        ctx.fail(("optimise", "step"), step, "must be a fraction of the bounds",
                 "0 < step <= 1")
    population = t.get("population")
    if population is not None:
        ctx.int(("optimise", "population"), population, 2, "an integer >= 2",
                " (NSGA-II's population, TPE's random start trials)")
    return OptimiseSpec(method=method, objective={k: float(w) for k, w in weights.items()},
                        start={k: v for k, (_, v) in start.items()}, bounds=bounds,
                        max_evals=max_evals, seed=seed, step=float(step),
                        objectives=objectives, population=population)


class _Budget(Exception):
    pass


class _Objective:
    """Scaled coordinates -> objective, through evaluate_batch(points) -> values; counts
    distinct points against max_evals and remembers every value."""

    def __init__(self, opt, evaluate_batch):
        self.keys = list(opt.start)
        self.lo = np.array([opt.bounds[k][0] for k in self.keys])
        self.hi = np.array([opt.bounds[k][1] for k in self.keys])
        self.max_evals = opt.max_evals
        self.evaluate_batch = evaluate_batch
        self.cache: dict = {}
        self.history: list = []

    def point(self, u) -> dict:
        x = self.lo + np.clip(np.asarray(u, float), 0.0, 1.0) * (self.hi - self.lo)
        x = np.clip(x, self.lo, self.hi)
        return {k: float(v) for k, v in zip(self.keys, x)}

    def scaled(self, point: dict) -> np.ndarray:
        return (np.array([point[k] for k in self.keys]) - self.lo) / (self.hi - self.lo)

    def many(self, us) -> list:
        """Values of several points; the new ones run as one batch, within the budget."""
        pts = [self.point(u) for u in us]
        keys = [tuple(p.values()) for p in pts]
        new = list({k: p for p, k in zip(pts, keys) if k not in self.cache}.values())  # distinct
        room = self.max_evals - len(self.history)
        run = new[:max(room, 0)]
        if run:
            for p, v in zip(run, self.evaluate_batch(run)):
                v = float(v) if v is not None and math.isfinite(v) else FAILED
                self.cache[tuple(p.values())] = v
                self.history.append((p, v))
        if len(new) > len(run):
            raise _Budget()
        return [self.cache[k] for k in keys]

    def one(self, u) -> float:
        return self.many([u])[0]

    def result(self, message) -> OptResult:
        if not self.history:
            return OptResult({}, math.inf, 0, message, [])
        p, v = min(self.history, key=lambda pv: pv[1])
        return OptResult(dict(p), v, len(self.history), message, list(self.history))


def _nelder_mead(opt, f: _Objective) -> str:
    from scipy.optimize import minimize
    u0 = f.scaled(opt.start)
    simplex = [u0]
    for i in range(len(u0)):
        u = u0.copy()
        u[i] = u[i] + opt.step if u[i] + opt.step <= 1.0 else u[i] - opt.step
        simplex.append(u)
    try:
        r = minimize(f.one, u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(u0),
                     options={"initial_simplex": np.array(simplex), "xatol": 1e-4,
                              "fatol": 1e-5, "maxfev": 10**9, "maxiter": 10**9})
        return f"converged: {r.message}"
    except _Budget:
        return f"stopped at max_evals = {opt.max_evals}"


def _cma_es(opt, f: _Objective) -> str:
    import cma
    u0 = f.scaled(opt.start)
    f.one(u0)  # the start point first, as Nelder-Mead does: the table shows the gain
    es = cma.CMAEvolutionStrategy(list(u0), opt.step, {
        "bounds": [0.0, 1.0], "seed": opt.seed, "verbose": -9, "verb_log": 0,
        "verb_disp": 0, "maxfevals": 10**9, "tolx": 1e-5, "tolfun": 1e-6})
    try:
        while not es.stop():
            xs = es.ask()
            es.tell(xs, f.many(xs))
        return "converged: " + ", ".join(f"{k}={v}" for k, v in es.stop().items())
    except _Budget:
        return f"stopped at max_evals = {opt.max_evals}"


def run_optimiser(opt, evaluate_batch, **optuna_kw) -> OptResult:
    """Minimise opt.objective over opt.start's keys within opt.bounds; evaluate_batch
    (list of points) -> list of objective values (None or nan for a failed run).
    Optuna's methods (tpe, optuna-cma-es, nsga-ii) go to satmd_tools.study.search
    .run_optuna with optuna_kw (rows_batch, storage, study_name, parallel)."""
    if opt.method in ("tpe", "optuna-cma-es", "nsga-ii"):
        from .search import run_optuna
        return run_optuna(opt, evaluate_batch, **optuna_kw)
    f = _Objective(opt, evaluate_batch)
    message = (_nelder_mead if opt.method == "nelder-mead" else _cma_es)(opt, f)
    return f.result(message)
