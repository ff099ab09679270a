"""Studies: grids, optimisations and Monte Carlo runs over rig-emu parameters.

    from satmd_tools.study import load, run_study
    spec = load("examples/grid_beta_w.toml")      # SpecError names file:line on bad input
    df = run_study(spec, "local", workers=2)      # a pandas DataFrame, one row per run

Each module's docstring says what it holds; the study kinds are one module each (kinds.py).
rig-emu's parameters and models: satmd_tools.params.emu.
"""

from .spec import SpecError, StudySpec, load  # noqa: F401

# the runner's names on first use (PEP 562): the runner imports pandas (~0.3 s of CPU), which
# a study file refused by load() (`./satmd study bad.toml`) or a dask worker's import of
# satmd_tools.study.evaluate never needs
_RUNNER = ("StudyInterrupted", "best_row", "run_study")


def __getattr__(name):
    if name in _RUNNER:
        from . import runner
        return getattr(runner, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["SpecError", "StudyInterrupted", "StudySpec", "best_row", "load", "run_study"]
