"""One point of a study, as a task an executor runs: evaluate_task((model, params)) -> dict.

The evaluation is the callable run_study hands in: `satmd_tools.api.evaluate_point(model,
params) -> dict` of indices when the checkout has it; without one, the same thing done here
the way `./satmd eval` does it (runner.run_inproc into a temporary folder, then
frm.analyse), so a study runs on any checkout. A failed run (rig-emu refusing a value, an analysis error) is a row too: its
"error" holds the one-line message.
"""

from __future__ import annotations

import tempfile
import time

import numpy as np

from .. import frm, runner
from . import emu


def local_evaluate_point(model: str, params: dict) -> dict:
    sets = [emu.set_arg(k, v) for k, v in params.items()]
    with tempfile.TemporaryDirectory(prefix="satmd-study-") as tmp:
        run = runner.run_inproc(model, sets, None, tmp)
    a = frm.analyse(run["force_N"], run["x_m"], run.rate_hz, run.k_Npm, run.f_primary_hz)
    x = run["x_m"]
    d = {"I1": a.indices.I1, "I2": a.indices.I2, "r_peak": a.indices.r_peak,
         "x_rms_m": frm.rms(x), "x_peak_m": float(np.max(np.abs(x)))}
    for k in ("wall_s", "sim_s"):
        if k in run.meta:
            d[k] = float(run.meta[k])
    c = run.meta.get("counters", {})
    for k in ("damper_power_W", "on_fraction"):
        if isinstance(c.get(k), (int, float)):
            d[k] = float(c[k])
    return d


def evaluate_task(item, fn=None) -> dict:
    """(model, params) -> the indices (floats) and total_wall_s, or {"error": message}.
    fn: the evaluation (model, params) -> dict, e.g. satmd_tools.api.evaluate_point (the
    caller passes it: this package does not import api, which imports it); default the
    local equivalent. Executors get functools.partial(evaluate_task, fn=...)."""
    model, params = item
    t0 = time.perf_counter()
    try:
        d = dict((fn or local_evaluate_point)(model, dict(params)))
    except (runner.EmuError, frm.AnalysisError, ValueError, OSError) as e:
        d = {"error": str(e).splitlines()[0] if str(e) else type(e).__name__}
    d.pop("series", None)
    d.pop("params", None)
    d["total_wall_s"] = time.perf_counter() - t0
    return d
