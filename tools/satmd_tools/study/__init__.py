"""Studies: grids, optimisations and Monte Carlo runs over rig-emu parameters.

    from satmd_tools.study import load, run_study
    spec = load("examples/grid_beta_w.toml")      # SpecError names file:line on bad input
    df = run_study(spec, "local", workers=2)      # a pandas DataFrame, one row per run

Each module's docstring says what it holds; the study kinds are one module each (kinds.py).
rig-emu's parameters and models: satmd_tools.params.emu.
"""

from .spec import SpecError, StudySpec, load  # noqa: F401
from .runner import StudyInterrupted, best_row, run_study  # noqa: F401

__all__ = ["SpecError", "StudyInterrupted", "StudySpec", "best_row", "load", "run_study"]
