"""make bench: where one sweep's time goes, and the throughput of a 200-point study grid
(single-run path, satmd_tools.run.fastpath, api.study on local and dask; target dask <=
1.2 x local). Prints figures, asserts nothing (bench/__init__.py discovers this module).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .. import binaries
from ..run import fastpath, runner
from ..analysis import frm, rundata
from . import Figure

MODEL = "fw-davbg"
BETAS = [float(b) for b in np.linspace(0.80, 0.95, 20)]
WS = [0, 5, 10, 15, 20, 30, 40, 60, 80, 115]
TARGET_SWEEPS_PER_S = 8.0
WORKERS = 2


def grid_points():
    return [{"tmd.beta": b, "controller.w_per_s": w} for b in BETAS for w in WS]


def _proc_cpu_s(pid) -> float:
    """user + system CPU of a live process (Linux /proc, clock ticks)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            f = fh.read().rsplit(")", 1)[1].split()
        return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def cpu_of_worker(fn, arg):
    """fn(arg) and the CPU it took: (in this process, in its rig-emu serve)."""
    w = fastpath.worker()
    w.start()
    c0, e0 = time.process_time(), _proc_cpu_s(w.proc.pid)
    r = fn(arg)
    return r, (time.process_time() - c0, _proc_cpu_s(w.proc.pid) - e0)


def _fast_run(params):
    meta, cols = fastpath.run_columns(MODEL, params)
    return fastpath.summarise(cols, meta), meta


def _fast_point(params):
    """(I1, I2, emulator loop cpu_s, CPU of every process for this point)"""
    (d, meta), cpu = cpu_of_worker(_fast_run, params)
    return d["I1"], d["I2"], meta["cpu_s"], sum(cpu)


def _single_point(params):
    t0 = os.times()
    with tempfile.TemporaryDirectory(prefix="satmd-bench-") as tmp:
        run = runner.run_inproc(MODEL, binaries.set_args(params), None, tmp)
    d = fastpath.summarise(run.columns, run.meta)
    t1 = os.times()
    return (d["I1"], d["I2"], run.meta["cpu_s"], t1.user + t1.system - t0.user - t0.system
            + t1.children_user + t1.children_system - t0.children_user - t0.children_system)


def _single_point_before(params):
    """the path before the persistent worker and the 10 kHz step: one rig-emu run per
    point into files, at 20 kHz"""
    return _single_point(dict(params, **{"sim.rate_hz": 20000}))


def run_grid(points, fn=_fast_point, workers=WORKERS, chunksize=4):
    """[(I1, I2, emulator cpu_s, CPU s of all processes)] in point order and the wall time (worker start included)."""
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as ex:
        out = list(ex.map(fn, points, chunksize=chunksize))
    return out, time.perf_counter() - t0


def bench_sweep_breakdown():
    """One 200 s fw-davbg sweep: process start, emulator loop, .npy/.json I/O, load, FRM."""
    exe = binaries.rig_emu_path()
    with tempfile.TemporaryDirectory(prefix="satmd-bench-") as tmp:
        prefix = os.path.join(tmp, MODEL)
        t0 = time.perf_counter()
        subprocess.run([exe, "run", "--model", MODEL, "--set", "excitation.duration_s=0.001",
                        "--out", prefix, "--quiet"], capture_output=True, check=True)
        t_start = time.perf_counter() - t0
        t0 = time.perf_counter()
        p = binaries.rig_emu(["run", "--model", MODEL, "--out", prefix, "--quiet"])
        t_proc = time.perf_counter() - t0
        meta = json.loads(p.stdout.splitlines()[-1])
        t0 = time.perf_counter()
        run = rundata.load_npy_pair(prefix)
        t_load = time.perf_counter() - t0
        size = os.path.getsize(prefix + ".npy")
    t0 = time.perf_counter()
    a = frm.analyse(run["force_N"], run["x_m"], run.rate_hz, run.k_Npm, run.f_primary_hz)
    t_frm = time.perf_counter() - t0
    t0 = time.perf_counter()
    fastpath.summarise(run.columns, run.meta)
    t_sum = time.perf_counter() - t0
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import satmd_tools.cli"], check=True,
                   cwd=os.path.join(binaries.ROOT, "tools"))
    t_py = time.perf_counter() - t0
    yield Figure("sweep: rig-emu process start + exit (no steps)", t_start, "s")
    yield Figure("sweep: emulator loop, wall_s (reported)", meta["wall_s"], "s")
    yield Figure("sweep: emulator loop, cpu_s (reported)", meta["cpu_s"], "s")
    yield Figure("sweep: rig-emu process, whole", t_proc, "s",
                 f"beyond the loop (start, params, {size / 1e6:.0f} MB .npy write): "
                 f"{t_proc - meta['wall_s']:.3f} s")
    yield Figure("sweep: np.load of .npy + .json", t_load, "s")
    yield Figure("sweep: frm.analyse (Welch H1 + I1/I2)", t_frm, "s", f"I1 {a.indices.I1:.3f}")
    yield Figure("sweep: all indices (fastpath.summarise)", t_sum, "s")
    yield Figure("sweep: python start + import satmd_tools.cli", t_py, "s",
                 "paid per point by ./satmd eval")
    fastpath.evaluate_indices(MODEL, {})  # worker started, not timed
    t0 = time.perf_counter()
    meta2, _ = fastpath.run_columns(MODEL, {})
    t_srv = time.perf_counter() - t0
    yield Figure("fastpath: rig-emu serve run + 6 series over the pipe", t_srv, "s",
                 f"beyond the loop: {t_srv - meta2['wall_s']:.3f} s")


def bench_grid_fastpath():
    """200-point beta x w grid of fw-davbg (200 s sweeps, I1 and I2) on 2 processes."""
    pts = grid_points()
    res, wall = run_grid(pts)
    rate = len(pts) / wall
    cpu = float(np.mean([r[2] for r in res]))
    yield Figure("grid: 200 points, fastpath, 2 processes", wall, "s",
                 f"target <= {len(pts) / TARGET_SWEEPS_PER_S:.0f} s: "
                 f"ratio {wall / (len(pts) / TARGET_SWEEPS_PER_S):.2f}")
    yield Figure("grid: sweeps per second", rate, "1/s", f"target >= {TARGET_SWEEPS_PER_S:g}")
    tot = float(np.mean([r[3] for r in res]))
    yield Figure("grid: mean emulator loop cpu_s per sweep", cpu, "s")
    yield Figure("grid: mean CPU per sweep, all processes", tot, "s",
                 f"beyond the loop: {tot - cpu:.3f} s (request, pipe, analysis)")
    yield Figure("grid: 2-core ceiling from CPU per sweep", 2.0 / tot, "1/s",
                 "what an otherwise idle machine allows (wall is inflated by other load)")
    i = int(np.argmin([r[0] for r in res]))
    yield Figure("grid: best I1", res[i][0], "", f"at {pts[i]}")
    # the single-run path (rig-emu run into files, load, analyse) on 20 points of the
    # same grid, 2 in parallel, extrapolated; the same points must give the same numbers
    sample = list(range(0, len(pts), len(pts) // 20))[:20]
    old, wall_old = run_grid([pts[j] for j in sample], _single_point, chunksize=1)
    # the fast path's chirps are analysed in rig-emu serve: equal to numpy's to 1e-12
    same = all(abs(a - b) <= 1e-12 * abs(a) for n, j in enumerate(sample)
               for a, b in zip(old[n][:2], res[j][:2]))
    per_s_old = len(sample) / wall_old
    yield Figure("grid: single-run path, sweeps per second", per_s_old, "1/s",
                 f"{len(sample)} points, 2 processes; 200 points would take "
                 f"{len(pts) / per_s_old:.1f} s")
    tot_old = float(np.mean([r[3] for r in old]))
    cpu_old = float(np.mean([r[2] for r in old]))
    yield Figure("grid: single-run path, CPU per sweep, all processes", tot_old, "s",
                 f"beyond the loop: {tot_old - cpu_old:.3f} s (process, files, load, analysis); "
                 f"2-core ceiling {2.0 / tot_old:.2f} 1/s")
    yield Figure("grid: speed-up over the single-run path", rate / per_s_old, "x",
                 f"indices equal (1e-12) on the {len(sample)} common points: {same}")
    before, wall_before = run_grid([pts[j] for j in sample], _single_point_before, chunksize=1)
    per_s_before = len(sample) / wall_before
    dev = max(abs(before[n][k] / res[j][k] - 1) for n, j in enumerate(sample) for k in (0, 1))
    yield Figure("grid: path before (single runs at 20 kHz), sweeps per second", per_s_before,
                 "1/s", f"200 points would take {len(pts) / per_s_before:.1f} s; speed-up "
                 f"{rate / per_s_before:.2f} x; largest I1/I2 difference {dev:.2%}")


TARGET_DASK_OVER_LOCAL = 1.2


def _study_table(executor: str, out: str):
    """(table read back from results.parquet, wall time of api.study: cluster start and
    stop included) of examples/grid_beta_w.toml on WORKERS workers of `executor`."""
    import pandas as pd

    from .. import api
    path = os.path.join(binaries.ROOT, "examples", "grid_beta_w.toml")
    t0 = time.perf_counter()
    df = api.study(path, executor=executor, workers=WORKERS, out=out, progress=False)
    wall = time.perf_counter() - t0
    return pd.read_parquet(df.attrs["paths"]["parquet"]), wall


def bench_study_executors():
    """200-point grid study (api.study): executor local vs dask, 2 workers, fresh out dirs."""
    from ..study.runner import TIMING_COLUMNS
    with tempfile.TemporaryDirectory(prefix="satmd-bench-study-") as tmp:
        local, t_local = _study_table("local", os.path.join(tmp, "local"))
        dask, t_dask = _study_table("dask", os.path.join(tmp, "dask"))
    drop = [c for c in TIMING_COLUMNS if c in local]
    same = (list(local.columns) == list(dask.columns)
            and local.drop(columns=drop).equals(dask.drop(columns=drop)))
    per = {"local": t_local / len(local), "dask": t_dask / len(dask)}
    yield Figure("study: 200 points, executor local, 2 workers", t_local, "s",
                 f"{per['local']:.3f} s per point")
    yield Figure("study: 200 points, executor dask, 2 workers", t_dask, "s",
                 f"{per['dask']:.3f} s per point (embedded LocalCluster start included)")
    ratio = t_dask / t_local
    yield Figure("study: dask / local wall time", ratio, "x",
                 f"target <= {TARGET_DASK_OVER_LOCAL:g}: "
                 f"{'met' if ratio <= TARGET_DASK_OVER_LOCAL else 'NOT met'}")
    yield Figure("study: tables identical (all but wall_s, total_wall_s)", str(same), "",
                 f"{len(local)} and {len(dask)} rows")
