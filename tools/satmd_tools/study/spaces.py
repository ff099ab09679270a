"""The points of a study: grid axes and their N-D product, Monte Carlo draws.

Grid axes (one per key; the forms: axis_values): linspace and logspace include both ends
(logspace's in decades: 10^a .. 10^b); range includes stop when it falls on the step (within
1e-9 of a step). The grid is the product in key order: the first key varies slowest.
Computed values are rounded to 12 significant digits (0.8500000000000001 is 0.85).

Monte Carlo, per key of [montecarlo.vary]:
    tol = 0.2 or "±20 %"      the relative tolerance around the nominal value (the model's
                              value with [set] applied, as rig-emu resolves it); 0 < tol <= 1
    dist = "uniform"          nominal * (1 + U(-tol, tol))           (the default)
           "triangular"       mode at the nominal, zero at nominal * (1 +- tol)
           "loguniform"       log-uniform between nominal * (1 - tol) and nominal * (1 + tol)
           "normal"           mean nominal, sd = tol * |nominal| / 3 (the tolerance is the
                              3-sigma band), truncated to that band
           "seed"             a fresh integer per run (for sim.seed)
    low/high (uniform, triangular, loguniform), sd (normal), nominal, mode: absolute values
    instead of the tolerance form.
Draws are seeded per key: key k's values come from SeedSequence([seed, crc32(k)]), so the
same study gives the same draws, adding a key leaves the other keys' draws alone, and
raising `runs` keeps the first runs as they were (each value comes from its own uniform).
"""

from __future__ import annotations

import itertools
import math
import re
import zlib

import numpy as np

from .vocab import finite as _num

AXIS_FORMS = ("linspace", "logspace", "range", "list")
DISTRIBUTIONS = ("uniform", "normal", "triangular", "loguniform", "seed")
VARY_KEYS = ("tol", "dist", "nominal", "low", "high", "sd", "mode")
MAX_AXIS = 100_000
_ALLOWED_AXIS = ("{ linspace = [a, b, n] }, { logspace = [a, b, n] } (decades), "
                 "{ range = [start, stop, step] }, { list = [...] } or a bare list")


def _clean(x: float) -> float:
    """Without the last-digit noise (see above): a linspace point and the same number in a
    list are then the same run (one row key)."""
    return float(f"{x:.12g}")


def _bad(problem, allowed):
    return ValueError(f"{problem}; allowed: {allowed}")


def _three(form, args, what):
    if not isinstance(args, list) or len(args) != 3 or not all(_num(a) for a in args):
        raise _bad(f"{form} takes three numbers", what)
    return args


def axis_values(v) -> list:
    """The values of one grid axis; ValueError('problem; allowed: ...') if malformed."""
    if isinstance(v, list):
        v = {"list": v}
    if not isinstance(v, dict) or len(v) != 1 or next(iter(v)) not in AXIS_FORMS:
        raise _bad("not an axis", _ALLOWED_AXIS)
    form, args = next(iter(v.items()))
    if form == "list":
        if not isinstance(args, list) or not args:
            raise _bad("list needs at least one value", "{ list = [v1, v2, ...] }")
        for a in args:
            if not (_num(a) or isinstance(a, str)):
                raise _bad(f"list value {a!r} is not a number or a string",
                           "numbers, or strings for enum keys")
        return [float(a) if _num(a) else a for a in args]
    if form in ("linspace", "logspace"):
        what = f"{{ {form} = [a, b, n] }} with an integer n >= 2"
        a, b, n = _three(form, args, what)
        if not float(n).is_integer() or n < 2:
            raise _bad(f"{form} needs n >= 2 points, got {n:g}", what)
        if int(n) > MAX_AXIS:
            raise _bad(f"{form} n = {int(n)} is too many points", f"n <= {MAX_AXIS}")
        if form == "linspace":
            return [_clean(x) for x in np.linspace(a, b, int(n))]
        if not (-300 <= a <= 300 and -300 <= b <= 300) or a == b:
            raise _bad(f"logspace bounds {a:g}, {b:g} are exponents (decades): 10^{a:g} .. "
                       f"10^{b:g}", "two different exponents in -300..300, e.g. { logspace = "
                       "[1, 3, 10] } for 10 .. 1000")
        return [_clean(x) for x in np.logspace(a, b, int(n))]
    start, stop, step = _three(form, args, "{ range = [start, stop, step] }")
    if step == 0 or (stop - start) * step < 0:
        raise _bad(f"range step {step:g} does not go from {start:g} to {stop:g}",
                   "a non-zero step with the sign of stop - start")
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    if n > MAX_AXIS:
        raise _bad(f"range gives {n} points", f"at most {MAX_AXIS}")
    return [_clean(start + i * step) for i in range(n)]


def grid_size(axes: dict) -> int:
    return math.prod(len(v) for v in axes.values())


def expand_grid(axes: dict) -> list:
    """The N-D product as a list of {key: value}; the first key varies slowest."""
    keys = list(axes)
    return [dict(zip(keys, combo)) for combo in itertools.product(*axes.values())]


def parse_tol(v):
    """0.2, "20 %", "±20 %", "+-20%", "+/- 20 %" -> 0.2; None if it is not a tolerance."""
    if _num(v):
        return float(v)
    if isinstance(v, str):
        m = re.fullmatch(r"\s*(?:±|\+-|\+/-)?\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(%?)\s*",
                         v)
        if m:
            x = float(m.group(1))
            return x / 100.0 if m.group(2) else x
    return None


def vary_entry(ctx, path, key, raw, nominal: dict) -> dict:
    """One [montecarlo.vary] entry -> {"dist", and low/high/mode/mean/sd}; errors via ctx;
    `nominal` the resolved parameters the tolerances are relative to."""
    from ..params import emu
    shown = raw
    if isinstance(raw, (str, int, float)) and not isinstance(raw, bool):
        raw = {"tol": raw}
    if not isinstance(raw, dict):
        ctx.fail(path, shown, "not a distribution",
                 '{ tol = 0.2, dist = "uniform" }, "±20 %" or { dist = "seed" }')
    ctx.known(path, raw, VARY_KEYS)
    dist = raw.get("dist", "uniform")
    if dist not in DISTRIBUTIONS:
        ctx.fail((*path, "dist"), dist, f"unknown distribution '{dist}'",
                 ", ".join(f'"{d}"' for d in DISTRIBUTIONS))
    p = emu.param_table()[key]
    if dist == "seed":
        if p["kind"] != "integer":
            ctx.fail((*path, "dist"), dist, f"dist = \"seed\" needs an integer key, {key} is "
                     f"{p['kind']}", "an integer key such as sim.seed")
        if len(raw) > 1:
            ctx.fail(path, shown, 'dist = "seed" takes no other keys', '{ dist = "seed" }')
        return {"dist": "seed", "low": int(p.get("min") or 0),
                "high": int(p.get("max") if p.get("max") is not None else 2**32 - 1)}
    if p["kind"] != "real":
        ctx.fail(path, shown, f"{key} is {p['kind']}: distributions vary real keys",
                 'a real key, or dist = "seed" for an integer seed')
    nom = raw.get("nominal", nominal.get(key))
    out = {"dist": dist}
    if "tol" in raw:
        tol = parse_tol(raw["tol"])
        if tol is None or not 0 < tol <= 1:
            ctx.fail((*path, "tol"), raw["tol"], "tolerance outside 0..1",
                     'a fraction 0 < tol <= 1 (0.2) or a percentage ("±20 %")')
        if not _num(nom) or nom == 0:
            ctx.fail(path, shown, f"nominal {key} = {nom!r}: a relative tolerance of it "
                     f"varies nothing", "{ low = a, high = b } or { nominal = x, tol = t }")
        lo, hi = sorted((nom * (1 - tol), nom * (1 + tol)))
        out.update(low=lo, high=hi, mode=nom, mean=nom, sd=tol * abs(nom) / 3.0)
    elif dist == "normal" and "sd" in raw:
        if not _num(nom) or not _num(raw["sd"]) or raw["sd"] <= 0:
            ctx.fail(path, shown, "normal needs a mean (nominal) and sd > 0",
                     "{ dist = \"normal\", sd = s } or { tol = t, dist = \"normal\" }")
        out.update(mean=nom, sd=float(raw["sd"]), low=nom - 3 * raw["sd"],
                   high=nom + 3 * raw["sd"])
    elif "low" in raw and "high" in raw and dist != "normal":
        lo, hi = raw["low"], raw["high"]
        if not (_num(lo) and _num(hi) and lo < hi):
            ctx.fail(path, shown, "low must be a number below high", "{ low = a, high = b }")
        mode = raw.get("mode", nom if _num(nom) and lo <= nom <= hi else 0.5 * (lo + hi))
        out.update(low=float(lo), high=float(hi), mode=float(mode))
    else:
        ctx.fail(path, shown, "no tolerance or bounds", '{ tol = 0.2, dist = "uniform" } or '
                 '{ low = a, high = b } (normal: { tol = t } or { sd = s })')
    if dist == "loguniform" and out["low"] <= 0:
        ctx.fail(path, shown, f"loguniform needs a positive lower bound, got {out['low']:g}",
                 "0 < low < high (tol < 1 of a positive nominal)")
    if dist == "normal":   # the band, clipped to the key's range
        if p.get("min") is not None:
            out["low"] = max(out["low"], p["min"])
        if p.get("max") is not None:
            out["high"] = min(out["high"], p["max"])
    else:
        for x in (out["low"], out["high"]):
            if emu.check_value(key, x):
                ctx.fail(path, shown, f"the interval {out['low']:g} .. {out['high']:g} leaves "
                         f"{key}'s range", emu.describe_range(p))
    return out


def draw_key(d: dict, runs: int, seed: int, key: str) -> list:
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(key.encode())]))
    u = rng.random(runs)
    lo, hi = d["low"], d["high"]
    if d["dist"] == "seed":
        return [int(lo + math.floor(x * (hi - lo + 1))) for x in u]
    if d["dist"] == "uniform":
        x = lo + (hi - lo) * u
    elif d["dist"] == "loguniform":
        x = np.exp(math.log(lo) + (math.log(hi) - math.log(lo)) * u)
    elif d["dist"] == "triangular":
        c = (d["mode"] - lo) / (hi - lo)
        x = np.where(u < c, lo + np.sqrt(u * (hi - lo) * (d["mode"] - lo)),
                     hi - np.sqrt((1 - u) * (hi - lo) * (hi - d["mode"])))
    else:  # normal, truncated to [lo, hi] by the inverse CDF
        # scipy here, not at the top: every `./satmd study` and study worker imports this
        # module and only the normal draw needs it (scipy.special: ~0.15 s of CPU per start)
        from scipy.special import ndtr, ndtri
        a, b = ndtr((lo - d["mean"]) / d["sd"]), ndtr((hi - d["mean"]) / d["sd"])
        x = np.clip(d["mean"] + d["sd"] * ndtri(a + (b - a) * u), lo, hi)
    return [float(v) for v in x]


def draw_montecarlo(vary: dict, runs: int, seed: int) -> list:
    """`runs` points {key: value}, in run order; the same arguments give the same draws."""
    cols = {k: draw_key(d, runs, seed, k) for k, d in vary.items()}
    return [{k: cols[k][i] for k in vary} for i in range(runs)]
