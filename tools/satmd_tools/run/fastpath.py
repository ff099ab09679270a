"""Many sweeps from one Python process: a persistent `rig-emu serve` worker.

    evaluate_indices(model, params, want_series=False) -> dict

runs one closed-loop sweep of `model` with the overrides `params` ({key: value}, any key
`rig-emu params` lists) and returns its indices. The process keeps one `rig-emu serve`
subprocess (started on first use, restarted if it died): no process start, no temporary
files and no .npy/.json per point. A chirp (every sweep), a random force and an
unbalance's run-up or run-down are analysed in the worker itself (rig-emu serve
"analysis": "all-kinds", satmd_emu/sweep_indices.hpp: the same Welch H1, I1/I2, RMS and
peaks, a random force's over its steady part with x_rms_se_rel, as
satmd_tools.analysis.indices.summarise; equal to numpy's to ~1e-13 relative, held to 1e-12
by tests/python/test_multirun.py) and no series cross the pipe; any other run (a tone,
dwells, a force file) sends the series the analysis needs as raw float64 and
indices.summarise runs on the same arrays as the single-run path (`./satmd eval --json`,
runner.run_inproc + frm.analyse), bit-for-bit identical to it. want_series sends every
run's series (bit for bit those of the single-run path) and keeps the worker's indices of
a chirp ("with-series"); the other kinds are then analysed by numpy on those series.

Returned keys (satmd_tools.analysis.indices): I1, I2, r_peak (frm.analyse, default
band 0.5..1.5, at the data's 2 kHz), x_rms_m, x_peak_m (primary displacement: RMS about
its mean, largest |x|), a_rms_mps2, a_peak_mps2 (primary acceleration from the equation of
motion), wall_s, sim_s (the emulator loop's), damper_power_W, on_fraction; with
want_series=True also "series": {column: numpy array} of all eight columns.
`run_columns` gives the run's whole JSON (resolved params, counters, cpu_s) and columns.
"""

from __future__ import annotations

import atexit
import io
import json
import os
import subprocess
import threading

from satmd_tools._lazy import numpy as np

from .. import binaries
from ..analysis import indices, rundata

# what summarise() reads; want_series adds the rest
NEEDED = ("force_N", "x_m", "xd_mps", "xa_m", "xad_mps", "damper_force_N")


class FastpathError(binaries.EmuError):
    """A request the worker refused (bad key, value, model) or a worker that failed."""


# the one index computation (shared with the API and ./satmd eval)
primary_accel = indices.primary_accel
summarise = indices.summarise


class Worker:
    """One `rig-emu serve` subprocess; request() is serialised by a lock."""

    def __init__(self, exe: str | None = None):
        self.exe = exe or binaries.rig_emu_path()
        self.proc = None
        self.lock = threading.Lock()
        self.next_id = 0
        self.starts = 0

    def _start(self):
        if not os.access(self.exe, os.X_OK):
            raise FastpathError(f"rig-emu not found at '{self.exe}' (run `make build`, "
                                f"or set SATMD_RIG_EMU)", 2)
        self.proc = subprocess.Popen([self.exe, "serve"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, bufsize=0)
        # requests unbuffered (each goes out whole at once); answers read through a buffer:
        # readline on the raw pipe took one read(2) per byte, ~4 500 for an answer's head
        # (5 ms of CPU per run)
        self.out = io.BufferedReader(self.proc.stdout, 1 << 16)
        self.starts += 1

    def start(self):
        """Start the rig-emu serve process now (else at the first request)."""
        if not self.alive():
            self._start()

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def close(self):
        p, self.proc = self.proc, None
        if p is not None and p.poll() is None:
            try:
                p.stdin.close()
                p.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                p.kill()
                p.wait()
        if p is not None:
            self.out.close()  # and the pipe under it

    def _read_exact(self, n: int) -> bytearray:
        buf = bytearray(n)
        view, got = memoryview(buf), 0
        while got < n:
            k = self.out.readinto(view[got:])
            if not k:
                raise EOFError(f"rig-emu serve ended after {got} of {n} bytes")
            got += k
        return buf

    def _answer(self):
        """(head, raw series bytes or None for a refusal) of the worker's next answer."""
        line = self.out.readline()
        if not line:
            raise EOFError("rig-emu serve ended without an answer")
        head = json.loads(line)
        if not head.get("ok"):
            return head, None
        return head, self._read_exact(int(head["bytes"]))

    def request(self, model: str, sets: list, series, config: str | None = None,
                analysis=False):
        """(meta, {name: array}) of one run; FastpathError on a refused request. analysis
        True: the worker analyses a chirp itself (meta "analysis") and then sends no series;
        "with-series": it analyses and sends the series too. A batch of one: rig-emu serve
        runs it alone, as the same request sent on its own."""
        r = self.request_batch([{"model": model, "sets": sets, "config": config}], series,
                               analysis)[0]
        if isinstance(r, Exception):
            raise r
        return r

    def request_batch(self, items: list, series=NEEDED, analysis=False) -> list:
        """One batch request (rig-emu serve: runs of one shape side by side in vector lanes,
        each bit-identical to its run alone). items: [{"model", "sets": [KEY=VALUE, ...],
        "config"?, "out"?}]; returns per item (meta, {name: array}) or a FastpathError.
        analysis: each chirp is analysed in the worker (meta "analysis", indices.
        summarise_worker) and its series are not sent (with "with-series" they are); the
        other runs' series are."""
        reqs = []
        for it in items:
            r = {"model": it["model"], "set": dict(s.split("=", 1) for s in it.get("sets", ()))}
            for k in ("config", "out"):
                if it.get(k):
                    r[k] = it[k]
            reqs.append(r)
        with self.lock:
            for r in reqs:
                self.next_id += 1
                r["id"] = self.next_id
            line = {"batch": reqs, "series": list(series)}
            if analysis:
                line["analysis"] = analysis
            for attempt in (1, 2):  # a dead worker is restarted once
                if not self.alive():
                    self._start()
                try:
                    self.proc.stdin.write((json.dumps(line) + "\n").encode())
                    answers = [self._answer() for _ in reqs]
                    break
                except (OSError, EOFError, ValueError) as e:
                    self.close()
                    if attempt == 2:
                        raise FastpathError(f"rig-emu serve failed: {e}", 1) from None
        out = []
        for head, raw in answers:
            if not head.get("ok"):
                out.append(FastpathError(f"rig-emu: error: {head.get('error', 'request refused')}", 2))
                continue
            out.append((head["meta"], _columns(head, raw)))
        return out


def _columns(head: dict, raw) -> dict:
    """{name: float64 array} of an answer's series (none for a chirp the worker analysed:
    numpy is not needed then)."""
    if not head["series"]:
        return {}
    data = np.frombuffer(raw, dtype="<f8").reshape(len(head["series"]), int(head["rows"]))
    return {name: data[i] for i, name in enumerate(head["series"])}


_worker: Worker | None = None
_worker_pid = None


def worker() -> Worker:
    """This process's worker (a forked child gets its own)."""
    global _worker, _worker_pid
    if _worker is None or _worker_pid != os.getpid():
        forked = _worker is not None or _in_pool_process()
        _worker, _worker_pid = Worker(), os.getpid()
        if forked:
            # a multiprocessing worker ends with os._exit (no atexit): its finalizers run,
            # so its rig-emu serve is closed and waited for (no orphan left running, and its
            # CPU counts in the parent's children's times)
            import multiprocessing.util
            multiprocessing.util.Finalize(_worker, _worker.close, exitpriority=10)
    return _worker


def _in_pool_process() -> bool:
    import sys
    mp = sys.modules.get("multiprocessing")
    return mp is not None and mp.parent_process() is not None


@atexit.register
def _close():
    if _worker is not None and _worker_pid == os.getpid():
        _worker.close()


def run_columns(model: str, params: dict | None = None, series=NEEDED, config=None):
    """(meta, {column: array}) of one run through this process's worker."""
    return worker().request(model, binaries.set_args(params), series, config)


def summarise_answer(meta: dict, cols: dict) -> dict:
    """summarise's dict of one worker answer: the worker's own analysis of a chirp when it
    made one (indices.summarise_worker, equal to numpy's to ~1e-13), else summarise."""
    if indices.worker_analysed(meta):
        return indices.summarise_worker(meta)
    return summarise(cols, meta)


def evaluate_indices(model: str, params: dict | None = None, want_series: bool = False,
                     config: str | None = None) -> dict:
    """Indices of one sweep (see the module doc); a chirp's analysed in the worker
    (summarise_answer), with or without want_series: the same numbers either way (a random
    force's or a run-up's: the worker's without the series, numpy's with them, equal to
    ~1e-13)."""
    r = evaluate_batch(model, [params or {}], want_series, config)[0]
    if isinstance(r, Exception):
        raise r
    return r


def evaluate_batch(model: str, params_list: list, want_series: bool = False,
                   config: str | None = None) -> list:
    """evaluate_indices for each of params_list in one batch request (vector lanes in the
    worker); each dict identical to evaluate_indices'. A point that fails (a bad value,
    a refused request, an analysis error) is its exception in the list, in its place."""
    from ..analysis import frm
    series = rundata.COLUMNS if want_series else NEEDED
    out, items, where = [], [], []
    for p in params_list:
        try:
            items.append({"model": model, "sets": binaries.set_args(p), "config": config})
            where.append(len(out))
            out.append(None)
        except ValueError as e:
            out.append(e)
    # without the series: every kind the worker analyses (a chirp, a random force, an
    # unbalance's run-up or run-down) crosses the pipe as figures only
    answers = (worker().request_batch(items, series, "with-series" if want_series else "all-kinds")
               if items else [])
    for i, r in zip(where, answers):
        if isinstance(r, Exception):
            out[i] = r
            continue
        meta, cols = r
        try:
            d = summarise_answer(meta, cols)
        except frm.AnalysisError as e:
            out[i] = e
            continue
        if want_series:
            d["series"] = cols
        out[i] = d
    return out


def evaluate_indices_single(model: str, params: dict | None = None, tmp_dir: str | None = None,
                            want_series: bool = False) -> dict:
    """The same dict through the single-run path (rig-emu run into files, then load):
    the reference the fast path is checked against, and the old path `make bench` times."""
    import tempfile

    from . import runner
    with tempfile.TemporaryDirectory(prefix="satmd-single-", dir=tmp_dir) as tmp:
        run = runner.run_inproc(model, binaries.set_args(params), None, tmp)
    d = summarise(run.columns, run.meta)
    if want_series:
        d["series"] = run.columns
    return d

