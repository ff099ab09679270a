"""Many closed-loop runs through the persistent workers: ./satmd sweep, run-all and eval.

    run_points(points, analyse, jobs=2, lanes=4) -> [analyse(run) or {"error": msg}, ...]

points are dicts {"model", "sets": [KEY=VALUE, ...], "config"?, "out"?}. They go in
batches of up to `lanes` to `rig-emu serve` workers (satmd_tools.run.fastpath), one per job
process: no process start and no files per point (unless "out" asks for PREFIX.npy/.json,
the files of `rig-emu run --out`), the runs of one shape integrated side by side in vector
lanes, each bit-identical to its run alone. Each run becomes the RunData the single-run
path loads from its files (the same columns, meta and checks), and `analyse(run)` (a
top-level function) runs in the process that holds it: only its result comes back, the
series never cross a process boundary. jobs > 1 forks that many processes.

    run_points(points, analyse, pre=fn)

also asks the worker to analyse each chirp itself (rig-emu serve "analysis": true,
satmd_emu/sweep_indices.hpp: Welch H1, I1/I2, RMS, equal to numpy's to ~1e-13 relative):
such a run's series are not sent and `pre(meta)` (a top-level function) makes its row from
meta["analysis"]; the runs the worker does not analyse (not a chirp, data the analysis
refuses) come with their series to `analyse(run)` as without it.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor

from satmd_tools._lazy import numpy as np

from . import fastpath
from ..analysis import indices, logcheck, rundata

LANES = 4


def run_data(meta: dict, cols: dict, source: str | None = None) -> rundata.RunData:
    """The RunData of one worker answer: what rundata.load_npy_pair makes of the same run's
    PREFIX.npy/.json (same checks, same columns as float arrays)."""
    src = source or meta.get("npy") or f"{meta.get('model', '?')} (rig-emu serve)"
    logcheck.npy_meta(f"'{src}'", meta)
    cols = {name: np.array(cols[name], dtype=float) for name in rundata.COLUMNS}
    logcheck.columns(f"'{src}'", cols, np.ones(len(cols["t_s"]), dtype=bool))
    params = meta.get("params", {})
    return rundata.RunData(model=str(meta.get("model", "?")), columns=cols,
                           rate_hz=float(meta["analysis_rate_hz"]),
                           k_Npm=rundata._stiffness(meta, params, src),
                           f_primary_hz=rundata._primary_freq(params, src, meta), meta=meta,
                           source=src)


def _run_chunk(job, worker=None):
    """(points, analyse, pre) in this process's worker (or `worker`): one batch, then
    analyse each run."""
    points, analyse, pre = job
    out = []
    answers = (worker or fastpath.worker()).request_batch(points, rundata.COLUMNS,
                                                          analysis=pre is not None)
    for pt, r in zip(points, answers):
        if isinstance(r, Exception):
            out.append({"model": pt["model"], "error": str(r)})
            continue
        try:
            if pre is not None and indices.worker_analysed(r[0]):
                out.append(pre(r[0]))
                continue
            out.append(analyse(run_data(*r)))
        except Exception as e:  # noqa: BLE001 - a point's failure is its row, as before
            out.append({"model": pt["model"], "error": str(e)})
    return out


def chunks(n: int, jobs: int, lanes: int = LANES) -> list:
    """Index ranges: `lanes` at a time, or split evenly over the jobs when that is fewer."""
    if n <= 0:
        return []
    size = lanes if n > lanes * jobs else max(1, -(-n // max(1, jobs)))
    size = min(size, lanes)
    return [(i, min(n, i + size)) for i in range(0, n, size)]


def run_points(points: list, analyse, jobs: int = 2, lanes: int = LANES, pre=None) -> list:
    """analyse(run) (or pre(meta)) per point, in order (see the module doc)."""
    jobs = max(1, int(jobs))
    ranges = chunks(len(points), jobs, lanes)
    if pre is not None and jobs > 1 and len(ranges) > 1:
        return _run_threads(points, analyse, pre, ranges, jobs)
    parts = [(points[a:b], analyse, pre) for a, b in ranges]
    if jobs == 1 or len(parts) <= 1:
        res = [_run_chunk(p) for p in parts]
    else:
        import multiprocessing
        ctx = multiprocessing.get_context("fork" if os.name == "posix" else "spawn")
        with ProcessPoolExecutor(max_workers=min(jobs, len(parts)), mp_context=ctx) as ex:
            res = list(ex.map(_run_chunk, parts))
    return [d for part in res for d in part]


def _run_threads(points: list, analyse, pre, ranges: list, jobs: int) -> list:
    """run_points where the workers analyse (pre): this process drives `jobs` rig-emu serve
    workers from as many threads, each one batch of its share of the lane groups (ranges
    j, j + jobs, ...), so the sweep costs no forked Python process and no numpy here (only
    a run the worker could not analyse is analysed in this process)."""
    from concurrent.futures import ThreadPoolExecutor
    n = min(jobs, len(ranges))
    shares = [[i for a, b in ranges[j::n] for i in range(a, b)] for j in range(n)]
    workers = [fastpath.Worker() for _ in range(n)]
    try:
        for w in workers:
            w.start()  # all of them before the first request
        with ThreadPoolExecutor(max_workers=n) as ex:
            res = list(ex.map(lambda j: _run_chunk(([points[i] for i in shares[j]], analyse, pre),
                                                   workers[j]), range(n)))
    finally:
        for w in workers:
            w.close()
    out = [None] * len(points)
    for share, part in zip(shares, res):
        for i, d in zip(share, part):
            out[i] = d
    return out
