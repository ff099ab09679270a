"""kind = "grid": [grid] has one axis per rig-emu key; the study runs their N-D product in
key order (the first key varies slowest). Axis forms: satmd_tools.study.spaces.axis_values."""

from __future__ import annotations

from .spaces import axis_values, expand_grid, grid_size
from .vocab import NOVALUE

NAME, ORDER, ALIASES = "grid", 1, {}
TABLE, TABLE_ALIASES, KEYS = "grid", (), None
SET_MAY_OVERLAP = False
MAX_POINTS = 1_000_000


def parse(ctx, d, spec) -> None:
    raw = d.get("grid")
    if not isinstance(raw, dict) or not raw:
        ctx.fail(("grid",), NOVALUE, 'kind = "grid" needs a [grid] table with at least one key',
                 '"key" = { linspace = [a, b, n] } | { logspace = [a, b, n] } | '
                 '{ range = [start, stop, step] } | { list = [...] }')
    axes = {}
    for k, v in ctx.flatten(raw).items():
        key = ctx.check_key("grid", k, v)
        try:
            values = axis_values(v)
        except ValueError as e:
            problem, _, allowed = str(e).partition("; allowed: ")
            ctx.fail(("grid", k), v, problem, allowed or None)
        for x in values:
            ctx.check_value(("grid", k), key, x, shown=v)
        axes[key] = values
    n = grid_size(axes)
    if n > MAX_POINTS:
        ctx.fail(("grid",), NOVALUE, f"{n} points in the product", f"at most {MAX_POINTS}")
    spec.grid = axes


def varied(spec) -> list:
    return list(spec.grid)


def total(spec) -> int:
    return grid_size(spec.grid)


def run(spec, study, out_dir, workers) -> dict:
    study.evaluate(expand_grid(spec.grid))
    return {}


def summary(s) -> None:
    s.inert()
    s.ranked()


def report(r, df, keys, indices, out_dir, spec) -> list:
    written = r.map_plots(df, keys[0], keys[1], indices, out_dir, spec) if len(keys) >= 2 else []
    written += r.line_plots(df, keys, indices, out_dir, spec)   # one per key
    return written + r.pareto_plot(df, out_dir, spec) + \
        r.optuna_plots(df, keys, indices, out_dir, spec)
