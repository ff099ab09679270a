"""make bench: the multi-run fast path (vector lanes in rig-emu serve, satmd_tools.run.multirun)
against the single-run path, in one run: wall, sweeps/s, CPU per sweep of every process
(each bench_* says what it runs). Prints figures and ratios, asserts nothing; the machine
is shared: wall figures move with its load, CPU per sweep much less.
"""

from __future__ import annotations

import os
import subprocess
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .. import binaries
from ..run import fastpath, multirun
from . import Figure
from .bench_study import MODEL, WORKERS, cpu_of_worker, grid_points, run_grid

TARGET_GRID_S = 7.0
TARGET_CPU_PER_SWEEP_S = 0.06
TARGET_SWEEP16_S = 1.0
TARGET_MC_S = 40.0


def _batch(plist):
    res = fastpath.evaluate_batch(MODEL, plist)
    return [(d["I1"], d["I2"]) for d in res]


def _batch_numpy(plist):
    """The lanes with the series over the pipe and numpy's analysis (before the worker's)."""
    items = [{"model": MODEL, "sets": binaries.set_args(p)} for p in plist]
    res = fastpath.worker().request_batch(items, fastpath.NEEDED)
    return [(d["I1"], d["I2"]) for d in (fastpath.summarise(c, m) for m, c in res)]


def _lanes_chunk(plist):
    return cpu_of_worker(_batch, plist)


def _numpy_chunk(plist):
    return cpu_of_worker(_batch_numpy, plist)


def _close(a, b, rel=1e-12):
    return all(abs(x - y) <= rel * abs(y) for x, y in zip(a, b))


def bench_lanes_grid():
    """200-point grid of fw-davbg: lanes + the worker's analysis vs lanes + numpy's."""
    pts = grid_points()
    new, wall = run_grid([pts[a:b] for a, b in multirun.chunks(len(pts), WORKERS)], _lanes_chunk,
                         chunksize=1)
    vals = [v for r, _ in new for v in r]
    py, emu = (sum(c[k] for _, c in new) / len(pts) for k in (0, 1))
    cpu = py + emu
    sample = list(range(0, len(pts), 5))
    spts = [pts[j] for j in sample]
    old, wall_old = run_grid([spts[a:b] for a, b in multirun.chunks(len(spts), WORKERS)],
                             _numpy_chunk, chunksize=1)
    old_vals = [v for r, _ in old for v in r]
    same = all(_close(vals[j], old_vals[n]) for n, j in enumerate(sample))
    cpu_old = sum(sum(c) for _, c in old) / len(sample)
    rate, rate_old = len(pts) / wall, len(sample) / wall_old
    yield Figure("lanes grid: 200 points, 4 lanes, 2 processes", wall, "s",
                 f"target <= {TARGET_GRID_S:g} s: {'met' if wall <= TARGET_GRID_S else 'NOT met'}"
                 f" (ratio {wall / TARGET_GRID_S:.2f})")
    yield Figure("lanes grid: sweeps per second", rate, "1/s",
                 f"target >= 30; lanes + numpy {rate_old:.2f} 1/s ({len(sample)} of the points): "
                 f"x{rate / rate_old:.2f}")
    yield Figure("lanes grid: CPU per sweep, every process", cpu, "s",
                 f"target <= {TARGET_CPU_PER_SWEEP_S:g} (ratio {cpu / TARGET_CPU_PER_SWEEP_S:.2f}); "
                 f"lanes + numpy {cpu_old:.3f} s: x{cpu_old / cpu:.2f} less; rig-emu serve "
                 f"{emu:.4f} s, Python {py:.4f} s")
    yield Figure("lanes grid: 2-core ceiling from CPU per sweep", 2.0 / cpu, "1/s",
                 f"200 points in {len(pts) * cpu / 2:.1f} s on an otherwise idle machine")
    yield Figure("lanes grid: I1, I2 of the worker's analysis = numpy's", str(same), "",
                 f"{len(sample)} common points, to 1e-12 relative")


STARTUP_LINES = (["set", "--help"], ["set", "w=115", "--lcm-url", "memq://", "--timeout", "0.01"],
                 ["sweep", "--help"], ["--help"])


def _user_env(extra=None) -> dict:
    """The environment of a user's ./satmd: Python's bytecode cache on (a session with
    PYTHONDONTWRITEBYTECODE set would compile every module at each start, ~0.05-0.1 s)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(extra or {})
    return env


def _timed(cmd, env=None):
    """(wall, CPU of the process and its children) of one command line."""
    import resource  # microseconds (os.times counts 10 ms ticks)

    def used():
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime
    c0, t0 = used(), time.perf_counter()
    subprocess.run(cmd, capture_output=True, env=_user_env(env), timeout=120)
    return time.perf_counter() - t0, used() - c0


def _min_of(cmd, n=5):
    _timed(cmd)  # the bytecode cache written
    runs = [_timed(cmd) for _ in range(n)]
    return min(w for w, _ in runs), min(c for _, c in runs)


def bench_cli_startup():
    """./satmd's start-up per command (min of 5): each command builds only its own parser,
    numpy at its first use; against the interpreter alone and numpy's import alone."""
    import sys
    satmd = os.path.join(binaries.ROOT, "satmd")
    bare_w, bare_c = _min_of([sys.executable, "-c", "pass"])
    np_w, np_c = _min_of([sys.executable, "-c", "import numpy"])
    yield Figure("start-up: python alone / + import numpy", bare_c, "s CPU",
                 f"numpy's import alone {np_c - bare_c:.3f} s CPU (what each command paid before)")
    for argv in STARTUP_LINES:
        w, c = _min_of([satmd, *argv])
        yield Figure(f"start-up: ./satmd {' '.join(argv[:2])}", w, "s wall",
                     f"CPU {c:.3f} s ({c - bare_c:.3f} s over the bare interpreter's; bytecode "
                     f"cached)")


SWEEP_VALUES = ["0", "2", "4", "6", "8", "10", "12", "15", "20", "25", "30", "40", "60", "80",
                "100", "115"]


def _sweep(env):
    cmd = [os.path.join(binaries.ROOT, "satmd"), "sweep", "controller.w_per_s", *SWEEP_VALUES,
           "--model", MODEL, "--json"]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=_user_env(env), timeout=600)
    wall = time.perf_counter() - t0
    cpu = os.times()
    return wall, p.stdout.splitlines()[-1] if p.stdout else p.stderr, cpu


def bench_cli_sweep():
    """./satmd sweep of 16 fw-davbg points (200 s each), process start included."""
    _timed([os.path.join(binaries.ROOT, "satmd"), "sweep", "--help"])  # the bytecode cache
    t0 = os.times()
    wall, out, t1 = _sweep({})
    cpu = t1.children_user + t1.children_system - t0.children_user - t0.children_system
    wall_old, out_old, t2 = _sweep({"SATMD_MULTIRUN": "off"})
    cpu_old = t2.children_user + t2.children_system - t1.children_user - t1.children_system
    import json
    try:
        rows, rows_old = json.loads(out)["rows"], json.loads(out_old)["rows"]
        same = len(rows) == len(rows_old) == len(SWEEP_VALUES) and all(
            a["value"] == b["value"] and _close((a["I1"], a["I2"], a["r_peak"]),
                                                (b["I1"], b["I2"], b["r_peak"]))
            for a, b in zip(rows, rows_old))
    except (ValueError, KeyError, TypeError):
        same = f"no JSON: {out[:80]!r}"
    start = _min_of([os.path.join(binaries.ROOT, "satmd"), "sweep", "--help"], 3)[1]
    idle = start + (cpu - start) / 2
    yield Figure("./satmd sweep, 16 points: worker + lanes", wall, "s",
                 f"target <= {TARGET_SWEEP16_S:g} s on an idle machine; CPU {cpu:.2f} s, every "
                 f"process (2-core floor {cpu / 2:.2f} s)")
    yield Figure("./satmd sweep, 16 points: idle-machine estimate", idle, "s",
                 f"start-up CPU {start:.2f} s, then the rest on 2 cores; target <= "
                 f"{TARGET_SWEEP16_S:g} s: {'met' if idle <= TARGET_SWEEP16_S else 'NOT met'}")
    yield Figure("./satmd sweep, 16 points: single runs (before)", wall_old, "s",
                 f"x{wall_old / wall:.2f}; CPU {cpu_old:.2f} s (x{cpu_old / max(cpu, 1e-9):.2f})")
    yield Figure("./satmd sweep: rows equal (to 1e-12 relative)", str(same), "")


MC_RUNS = 1000


def mc_spec(runs=MC_RUNS):
    return {"study": {"name": "product monte carlo", "model": "fw-auto", "kind": "montecarlo",
                      "indices": ["I1", "I2"]},
            "montecarlo": {"runs": runs, "seed": 7,
                           "vary": {"damper.f_max": {"tol": 0.2}, "damper.sigma0": {"tol": 0.5},
                                    "primary.zeta": {"tol": 0.5}, "sim.seed": {"dist": "seed"}}}}


def _single(params):
    d = fastpath.evaluate_indices_single("fw-auto", params)
    return d["I1"], d["I2"]


def bench_montecarlo():
    """1000 runs of fw-auto under tolerances through api.study, vs the single-run path."""
    import tempfile

    from .. import api
    with tempfile.TemporaryDirectory(prefix="satmd-bench-mc-") as tmp:
        t0 = time.perf_counter()
        c0 = os.times()
        df = api.study(mc_spec(), executor="local", workers=WORKERS, out=tmp, progress=False)
        wall = time.perf_counter() - t0
        c1 = os.times()
    cpu = (c1.user + c1.system + c1.children_user + c1.children_system
           - c0.user - c0.system - c0.children_user - c0.children_system)
    keys = [k for k in ("damper.f_max", "damper.sigma0", "primary.zeta", "sim.seed")]
    sample = list(range(0, len(df), max(1, len(df) // 40)))[:40]
    pts = [{k: (int(df[k].iloc[i]) if k == "sim.seed" else float(df[k].iloc[i])) for k in keys}
           for i in sample]
    with ProcessPoolExecutor(max_workers=WORKERS) as ex:
        t1 = time.perf_counter()
        single = list(ex.map(_single, pts))
        wall_single = time.perf_counter() - t1
    same = all(_close((df["I1"].iloc[i], df["I2"].iloc[i]), single[n]) for n, i in enumerate(sample))
    i1 = df["I1"].to_numpy(float)
    yield Figure(f"monte carlo: {len(df)} runs of fw-auto, lanes, 2 workers", wall, "s",
                 f"target <= {TARGET_MC_S:g} s: {'met' if wall <= TARGET_MC_S else 'NOT met'}; "
                 f"CPU of this process, its pool and their rig-emu workers {cpu:.1f} s "
                 f"({cpu / max(1, len(df)):.3f} s per run, 2-core floor {cpu / 2:.1f} s)")
    yield Figure(f"monte carlo: single-run path, {len(sample)} of the runs", wall_single, "s",
                 f"1000 would take {wall_single * len(df) / len(sample):.0f} s: "
                 f"x{wall_single * len(df) / len(sample) / wall:.2f}")
    yield Figure(f"monte carlo: those {len(sample)} runs equal on both paths (1e-12)", str(same), "",
                 f"I1 mean {np.mean(i1):.4f}, sd {np.std(i1):.4f}, 5-95 % "
                 f"{np.percentile(i1, 5):.3f}-{np.percentile(i1, 95):.3f}; "
                 f"errors {int(df['error'].notna().sum())}")
