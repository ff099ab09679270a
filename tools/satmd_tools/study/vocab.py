"""What the study layers share, so that none of them imports another in a circle: what a
study file may name (spec.py and the kind parsers under it, optimize.py: the optimisers,
the indices, the [optimise] result, the "no value" marker of an error) and what an
optimiser returns (optimize.py, search.py: OptResult, the objective of a failed run). A
leaf: it imports nothing of the study package."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

METHODS = ("nelder-mead", "cma-es", "tpe", "optuna-cma-es", "nsga-ii")
# what evaluate_point returns that an objective or `indices` may name
INDEX_NAMES = ("I1", "I2", "r_peak", "x_rms_m", "x_peak_m", "a_rms_mps2", "a_peak_mps2",
               "damper_power_W", "on_fraction")
NOVALUE = object()   # an error about a missing table or key: no "= value" in the message
FAILED = 1e30        # the objective of a run that failed: worse than anything


def finite(v) -> bool:
    """v is a finite int or float (not a bool)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


@dataclass
class OptimiseSpec:
    method: str
    objective: dict            # index -> weight
    start: dict                # key -> float
    bounds: dict               # key -> (lo, hi)
    max_evals: int = 80
    seed: int = 1
    step: float | None = None  # initial simplex step / CMA sigma0, as a fraction of the bounds
    objectives: list | None = None   # nsga-ii / tpe: minimise these together (Pareto front)
    population: int | None = None    # nsga-ii population / tpe random start trials


@dataclass
class OptResult:
    best: dict                 # key -> value
    best_value: float
    n_evals: int
    message: str
    history: list = field(default_factory=list)   # (point, value) in evaluation order
    pareto: list | None = None  # several objectives: the non-dominated trials (search.py)
