"""make bench: prints figures and ratios, asserts nothing.

    python -m satmd_tools.bench [--only SUBSTRING] [--list]

A benchmark is a function `bench_*()` returning (or yielding) `Figure`s: this module's own
below, then those of every module bench/bench_<x>.py (tools/README.md, Adding a benchmark).
One that raises is reported as FAILED and the others still run.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import os
import pkgutil
import socket
import sys
import tempfile
import time
from dataclasses import dataclass

import numpy as np

from .. import binaries
from ..analysis import frm, lcmlog
from ..run import runner

TARGET_SWEEP_WALL_S = 0.5   # target wall time of one 200 s reference sweep, in process


@dataclass
class Figure:
    name: str
    value: float
    unit: str = ""
    note: str = ""

    def line(self) -> str:
        v = f"{self.value:.4g}" if isinstance(self.value, float) else str(self.value)
        return f"  {self.name:<44} {v:>10} {self.unit:<8} {self.note}"


def _sweep(model: str):
    with tempfile.TemporaryDirectory(prefix="satmd-bench-") as tmp:
        t0 = time.perf_counter()
        run = runner.run_inproc(model, (), None, tmp)
        t_run = time.perf_counter() - t0
        a = frm.analyse(run["force_N"], run["x_m"], run.rate_hz, run.k_Npm, run.f_primary_hz)
        t_total = time.perf_counter() - t0
    wall = float(run.meta.get("wall_s", t_run))
    sim = float(run.meta.get("sim_s", run["t_s"][-1]))
    yield Figure(f"{model}: simulated time", sim, "s")
    yield Figure(f"{model}: emulator wall_s (reported)", wall, "s",
                 f"ratio to {TARGET_SWEEP_WALL_S} s target: {wall / TARGET_SWEEP_WALL_S:.2f}")
    yield Figure(f"{model}: simulated s per wall s", sim / wall, "s/s")
    if "cpu_s" in run.meta:  # CPU time of the loop: less sensitive to a busy machine
        cpu = float(run.meta["cpu_s"])
        yield Figure(f"{model}: emulator cpu_s (reported)", cpu, "s",
                     f"ratio to {TARGET_SWEEP_WALL_S} s target: {cpu / TARGET_SWEEP_WALL_S:.2f}")
    yield Figure(f"{model}: rig-emu process incl. start + I/O", t_run, "s")
    yield Figure(f"{model}: total incl. analysis", t_total, "s",
                 f"ratio to target: {t_total / TARGET_SWEEP_WALL_S:.2f}; "
                 f"I1 {a.indices.I1:.2f} I2 {a.indices.I2:.3f}")


def bench_sweep_ref_dbg():
    """One full reference sweep of ref-dbg through rig-emu in process."""
    yield from _sweep("ref-dbg")


def bench_sweep_fw_davbg():
    """One full reference sweep of fw-davbg (firmware core at 500 Hz) in process."""
    yield from _sweep("fw-davbg")


def bench_log_read():
    """Reading a 200 s run's LCM log (rig-emu --lcm-log: run_info + 100k rig_truth batches)."""
    with tempfile.TemporaryDirectory(prefix="satmd-bench-") as tmp:
        prefix = os.path.join(tmp, "ref-dbg")
        binaries.rig_emu(["run", "--model", "ref-dbg", "--out", prefix, "--quiet",
                          "--lcm-log", prefix + ".lcm"])
        size = os.path.getsize(prefix + ".lcm")
        t0 = time.perf_counter()
        run = lcmlog.load(prefix + ".lcm")
        dt = time.perf_counter() - t0
    ev = run.meta["log"]["events"]
    yield Figure("log read: 200 s ref-dbg log", dt, "s", f"{size / 1e6:.0f} MB, {ev} events")
    yield Figure("log read: events per second", ev / dt, "1/s")


def bench_analysis_only():
    """The FRM analysis of a 200 s, 2 kHz series alone."""
    n = 400_000
    rng = np.random.default_rng(0)
    f = rng.normal(size=n)
    x = np.convolve(f, np.exp(-np.arange(200) / 40.0), mode="same")
    t0 = time.perf_counter()
    frm.analyse(f, x, 2000.0, 1.0, 23.0)
    yield Figure("analysis: Welch H1 + indices, 400k samples", time.perf_counter() - t0, "s")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on (now)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _benches(mod, prefix: str) -> list:
    """[(prefix.name, function)] of mod's own bench_* functions, in source order."""
    fns = [(n, fn) for n, fn in inspect.getmembers(mod, inspect.isfunction)
           if n.startswith("bench_") and fn.__module__ == mod.__name__]
    fns.sort(key=lambda p: inspect.getsourcelines(p[1])[1])
    return [(f"{prefix}.{n}", fn) for n, fn in fns]


def discover():
    """[(qualified name, function)] of this module's and satmd_tools.bench_* benchmarks."""
    found = _benches(sys.modules[__name__], "bench")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if not info.name.startswith("bench_"):
            continue
        try:
            mod = importlib.import_module(f"{__package__}.{info.name}")
        except Exception as e:  # a broken plug-in must not hide the others
            found.append((info.name, _import_failed(info.name, e)))
            continue
        found += _benches(mod, info.name)
    return found


def _import_failed(name, err):
    def bench_import():
        raise RuntimeError(f"import of {name} failed: {err}")
    return bench_import


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m satmd_tools.bench")
    ap.add_argument("--only", default="", help="run benchmarks whose name contains this")
    ap.add_argument("--list", action="store_true")
    args = ap.parse_args(argv)
    for n, fn in discover():
        if args.only not in n:
            continue
        print(f"{n}: {(fn.__doc__ or '').strip()}", flush=True)
        if args.list:
            continue
        t0 = time.perf_counter()
        try:
            for fig in fn() or ():
                print(fig.line(), flush=True)
        except Exception as e:
            print(f"  FAILED: {e}", flush=True)
        print(f"  ({time.perf_counter() - t0:.2f} s)", flush=True)
    return 0
