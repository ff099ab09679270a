"""Studies: grids, optimisations and Monte Carlo runs over rig-emu parameters.

    from satmd_tools.study import load, run_study
    spec = load("examples/grid_beta_w.toml")      # SpecError names file:line on bad input
    df = run_study(spec, "local", workers=2)      # a pandas DataFrame, one row per run

Modules: tomllines (line numbers of TOML keys), vocab (what a study file may name),
spec (the study file), kinds (the study kinds: kind_grid, kind_optimise, kind_montecarlo,
one module each), spaces (grid axes, Monte Carlo draws), optimize (Nelder-Mead,
CMA-ES), evaluate (one point as an executor task), store (Parquet parts, resume, CSV), progress, runner (run_study),
executors (where points run), report (plots of a study table). rig-emu's parameters and
models: satmd_tools.params.emu.
"""

from .spec import SpecError, StudySpec, load  # noqa: F401
from .runner import StudyInterrupted, best_row, run_study  # noqa: F401

__all__ = ["SpecError", "StudyInterrupted", "StudySpec", "best_row", "load", "run_study"]
