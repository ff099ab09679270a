"""One point of a study, as a task an executor runs: evaluate_task((model, params)) -> dict;
several points as one task: evaluate_batch_task([(model, params), ...]) -> [dict, ...].

The evaluation is the callable run_study hands in (satmd_tools.api.study passes
api.evaluate_point); by default the persistent worker of satmd_tools.run.fastpath, whose
indices are bit-identical to `./satmd eval`. A failed run (rig-emu refusing a value, an analysis error) is a row too: its
"error" holds the one-line message.
"""

from __future__ import annotations

import time

from ..run import fastpath, runner
from ..analysis import frm


def local_evaluate_point(model: str, params: dict) -> dict:
    """The default evaluation: the persistent worker's indices (satmd_tools.run.fastpath,
    bit-identical to `./satmd eval`), without the series."""
    return dict(fastpath.evaluate_indices(model, params))


def local_evaluate_with_frm(model: str, params: dict) -> dict:
    """local_evaluate_point's indices plus "_frm": the run's FRM curve (r, f_hz, H,
    coherence as numpy arrays) for a study with [study] keep = ["frm"]."""
    from ..analysis import indices, rundata
    meta, cols = fastpath.run_columns(model, params)
    d = dict(indices.summarise(cols, meta))
    a = indices.analysis(cols, meta)
    if a is not None:
        f1 = rundata._primary_freq(meta.get("params", {}), "rig-emu", meta)
        d["_frm"] = {"r": a.r, "f_hz": a.r * float(f1), "H": a.H, "coherence": a.coherence}
    return d


# an evaluation with a .batch (model, [params]) -> [dict | exception] runs a task's points
# together (here the worker's vector lanes); any other one by one (evaluate_batch_task)
local_evaluate_point.batch = fastpath.evaluate_batch


def _error_row(e: BaseException) -> dict:
    return {"error": str(e).splitlines()[0] if str(e) else type(e).__name__}


def evaluate_batch_task(items, fn=local_evaluate_point) -> list:
    """[(model, params), ...] -> [evaluate_task's dict, ...] in order: through fn.batch
    per model when fn has one (total_wall_s: the batch's time shared by its points),
    else evaluate_task for each."""
    batch = getattr(fn, "batch", None)
    if batch is None:
        return [evaluate_task(it, fn) for it in items]
    out = [None] * len(items)
    by_model: dict = {}
    for i, (model, _) in enumerate(items):
        by_model.setdefault(model, []).append(i)
    for model, idx in by_model.items():
        t0 = time.perf_counter()
        try:
            res = batch(model, [dict(items[i][1]) for i in idx])
        except (runner.EmuError, frm.AnalysisError, ValueError, OSError) as e:
            res = [e] * len(idx)
        share = (time.perf_counter() - t0) / len(idx)
        for i, r in zip(idx, res):
            if isinstance(r, BaseException):
                if not isinstance(r, (runner.EmuError, frm.AnalysisError, ValueError, OSError)):
                    raise r
                d = _error_row(r)
            else:
                d = dict(r)
            d.pop("series", None)
            d.pop("params", None)
            d["total_wall_s"] = share
            out[i] = d
    return out


def evaluate_task(item, fn=local_evaluate_point, keep=()) -> dict:
    """(model, params) -> the indices (floats) and total_wall_s, or {"error": message}.
    fn: the evaluation (model, params) -> dict, e.g. satmd_tools.api.evaluate_point (the
    caller passes it: this package does not import api, which imports it); default the
    local equivalent. Executors get functools.partial(evaluate_task, fn=...)."""
    model, params = item
    t0 = time.perf_counter()
    if "frm" in keep:  # the curve too: the fast path's evaluation, which has it
        fn = local_evaluate_with_frm
    try:
        d = dict(fn(model, dict(params)))
    except (runner.EmuError, frm.AnalysisError, ValueError, OSError) as e:
        d = _error_row(e)
    d.pop("series", None)
    d.pop("params", None)
    d["total_wall_s"] = time.perf_counter() - t0
    return d
