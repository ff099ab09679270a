"""The satmd Python API: one sweep's indices and time series, and whole studies (tools/README.md,
"Python API", documents every call; examples/api_example.py is a runnable tour).

    from satmd_tools import api
    r = api.evaluate("fw-davbg", **{"tmd.beta": 0.87})   # or tmd__beta=0.87
    d = api.evaluate_point("fw-davbg", {"tmd.beta": 0.87}) # indices only (what studies call)
    df = api.study("examples/grid_beta_w.toml")            # a pandas DataFrame, one row per run

The indices are exactly what `./satmd eval --json` prints (the same run and the same
analysis); evaluate_point runs on satmd_tools.run.fastpath at the default band and rate.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass, field

from satmd_tools._lazy import numpy as np

from .study import executors
from .run import fastpath as _fastpath
from . import study as study_pkg
from .analysis import curves as curves_mod
from .analysis import frm, indices, rundata
from .run import runner
from . import binaries
from .binaries import EmuError

# what every evaluate_point result holds (a_* and damper figures when the run gives them)
INDEX_KEYS = ("I1", "I2", "r_peak", "x_rms_m", "x_peak_m", "a_rms_mps2", "a_peak_mps2",
              "wall_s", "sim_s")



@dataclass
class EvalResult:
    """One sweep: `indices` (floats, see INDEX_KEYS), `series` (name -> 1-D numpy array,
    all the same length: t_s, force_N, x_m, xd_mps, xa_m, xad_mps, damper_force_N, cmd_V,
    a_mps2), `meta` (the run's JSON: resolved params, counters, k_Npm, ...) and `frm`, the
    frequency-response curve (satmd_tools.analysis.curves.FrmCurve: r, f_hz, H, coherence; None for
    a stepped sine, which has none)."""

    model: str
    params: dict
    indices: dict
    series: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    frm: curves_mod.FrmCurve | None = None

    def __getitem__(self, key: str):
        return self.indices[key]

    def to_frame(self, band_only: bool = False):
        """The FRM curve as a pandas DataFrame: model, r, f_hz, H, coherence."""
        if self.frm is None:
            raise frm.AnalysisError(f"{self.model}: this run has no FRM curve "
                                    f"(excitation.kind={self.meta.get('params', {}).get('excitation.kind')})")
        return self.frm.to_frame(band_only)


def frames(results, band_only: bool = False):
    """Several EvalResults' curves as one long DataFrame (column 'model' tells them apart;
    a label= given to evaluate replaces the model name)."""
    return curves_mod.frame([r.frm for r in results if r.frm is not None], band_only)


def key_of(name: str) -> str:
    """Keyword-argument name -> rig-emu key: 'tmd__beta' -> 'tmd.beta' (dotted keys pass)."""
    return name.replace("__", ".")


def primary_accel(run: rundata.RunData) -> np.ndarray:
    """Primary acceleration x'' (m/s^2) of a loaded run (satmd_tools.analysis.indices.primary_accel)."""
    try:
        return indices.primary_accel(run.columns, run.meta)
    except KeyError:
        raise rundata.RunDataError(f"{run.source}: no plant constants to derive x''") from None


def indices_of(run: rundata.RunData, band=frm.DEFAULT_BAND, analysis_rate_hz=None) -> dict:
    """The index dict of one loaded run (the same analysis as `./satmd eval`)."""
    return indices.summarise(run.columns, run.meta, band, analysis_rate_hz, run.source)


def _run(model, params, config):
    with tempfile.TemporaryDirectory(prefix="satmd-api-") as tmp:  # the arrays are in memory
        return runner.run_inproc(model, binaries.set_args(params), config, tmp)


def evaluate_point(model: str, params: dict | None = None, *, config: str | None = None,
                   band=frm.DEFAULT_BAND, analysis_rate_hz: float | None = None) -> dict:
    """Indices of one sweep of `model` with `params` ({rig-emu key: value}) overridden:
    {I1, I2, r_peak, x_rms_m, x_peak_m, a_rms_mps2, a_peak_mps2, wall_s, sim_s, ...}.
    Raises EmuError (bad key/value: rig-emu's message) or frm.AnalysisError."""
    params = dict(params or {})
    binaries.set_args(params)  # the same ValueError for a bad value on either path
    t0 = time.perf_counter()
    if config is None and analysis_rate_hz is None and tuple(band) == tuple(frm.DEFAULT_BAND):
        d = dict(_fastpath.evaluate_indices(model, params))
    else:
        d = indices_of(_run(model, params, config), band, analysis_rate_hz)
    d["total_wall_s"] = time.perf_counter() - t0
    return d


def evaluate_item(item) -> dict:
    """evaluate_point(*item) for item = (model, params): a top-level, picklable function for
    executors (satmd_tools.study.executors) to send to worker processes."""
    model, params = item
    return evaluate_point(model, params)


def _params_from(args, kwargs) -> dict:
    params = {}
    for a in args:
        if not isinstance(a, dict):
            raise TypeError(f"evaluate: positional parameters must be a dict, got "
                            f"{type(a).__name__}")
        params.update(a)
    params.update({key_of(k): v for k, v in kwargs.items()})
    return params


def evaluate(model: str, *params_dicts, config: str | None = None, band=frm.DEFAULT_BAND,
             analysis_rate_hz: float | None = None, label: str | None = None,
             **params) -> EvalResult:
    """One sweep with its indices and time series.

    evaluate("fw-davbg", **{"tmd.beta": 0.87}) == evaluate("fw-davbg", tmd__beta=0.87)
    == evaluate("fw-davbg", {"tmd.beta": 0.87}). A double underscore in a keyword stands
    for a dot; config, band, analysis_rate_hz and label (the curve's name in tables and
    legends, default the model) are options, not parameters."""
    p = _params_from(params_dicts, params)
    t0 = time.perf_counter()
    run = _run(model, p, config)
    ind = indices_of(run, band, analysis_rate_hz)
    ind["total_wall_s"] = time.perf_counter() - t0
    series = dict(run.columns)
    try:
        series["a_mps2"] = primary_accel(run)
    except rundata.RunDataError:
        pass
    a = indices.analysis(run.columns, run.meta, band, analysis_rate_hz, run.source)
    curve = None
    if a is not None:
        curve = curves_mod.from_analysis(a, run.f_primary_hz, label or model,
                                         {"params": dict(p)} if p else None)
    return EvalResult(model=model, params=p, indices=ind, series=series, meta=run.meta,
                      frm=curve)


def evaluate_batch(model: str, params_list: list, *, config: str | None = None,
                   band=frm.DEFAULT_BAND, analysis_rate_hz: float | None = None) -> list:
    """evaluate_point for each of params_list, in order; the points run side by side in
    the persistent worker's vector lanes (each bit-identical to its run alone) where
    evaluate_point would take the worker. A point that fails is its exception in the list
    (EmuError, frm.AnalysisError, ValueError), in its place."""
    t0 = time.perf_counter()
    if config is None and analysis_rate_hz is None and tuple(band) == tuple(frm.DEFAULT_BAND):
        out = [r if isinstance(r, Exception) else dict(r)
               for r in _fastpath.evaluate_batch(model, [dict(p or {}) for p in params_list])]
        share = (time.perf_counter() - t0) / max(1, len(out))
        for d in out:
            if isinstance(d, dict):
                d["total_wall_s"] = share
        return out
    out = []
    for p in params_list:
        try:
            out.append(evaluate_point(model, p, config=config, band=band,
                                      analysis_rate_hz=analysis_rate_hz))
        except (EmuError, frm.AnalysisError, ValueError) as e:
            out.append(e)
    return out


# the study runner runs a task's points together through this (study.evaluate)
evaluate_point.batch = evaluate_batch


def study(path_or_dict, executor=None, workers: int | None = None,
          scheduler: str | None = None, out: str | None = None, **kwargs):
    """Run a study (a study TOML file's path, or the same content as a dict) and return
    its table as a pandas DataFrame, one row per run.

    executor: None (the default: "local" on one machine, "dask" with scheduler=), "dask"
    (an embedded LocalCluster on 127.0.0.1, or the existing cluster at
    scheduler="tcp://HOST:PORT"), "local" (a process pool), "serial", or an Executor from
    satmd_tools.study.executors.make_executor (kept open: reuse one cluster for many studies).
    workers: processes (default: the CPU count). out: the result folder (Parquet parts and
    a CSV; a rerun resumes and runs no point twice). Built on satmd_tools.study.runner."""
    spec = study_pkg.load(path_or_dict)
    kw = dict(kwargs, evaluate=kwargs.get("evaluate", evaluate_point))
    if out is not None:
        kw["out"] = out
    if isinstance(executor, executors.Executor):
        return study_pkg.run_study(spec, executor, **kw)
    with executors.make_executor(executor, workers=workers, scheduler=scheduler) as ex:
        return study_pkg.run_study(spec, ex, **kw)


__all__ = ["EvalResult", "EmuError", "INDEX_KEYS", "evaluate", "evaluate_batch", "evaluate_item", "frames",
           "evaluate_point", "indices_of", "key_of", "primary_accel", "study"]
