"""run_study(spec, executor, out_dir) -> pandas DataFrame: one row per run of the study.

The points (a grid's product, Monte Carlo draws, or what an optimiser asks for) go to the
executor as (model, params) tasks for satmd_tools.study.evaluate.evaluate_task; each
finished run becomes a row in the Store (Parquet parts, resumable by row key) and the
progress display. The table is read back from the store in point order, so a resumed study
gives exactly the frame an uninterrupted one does.

Row columns: point, key, study, kind, model, seed; every resolved parameter (rig-emu keys,
the varied ones first: the model with [set] as rig-emu resolves it, then the point's values;
a model value that rig-emu derives from another key, like ref-op's beta = 1/(1+mu), is shown
as resolved for the nominal); the indices and timings evaluate_point returns (I1, I2, r_peak,
x_rms_m, x_peak_m, ..., wall_s, sim_s, total_wall_s); error (None, or rig-emu's message);
version, git_describe, git_commit.
"""

from __future__ import annotations

import functools
import math
import os
import re
import signal
import time

import pandas as pd

from ..params import emu
from . import kinds, store as store_mod
from . import spec as spec_mod
from ..run import multirun
from .evaluate import evaluate_batch_task, evaluate_task, local_evaluate_point
from .executors import make_executor
from .progress import Progress

TIMING_COLUMNS = ("wall_s", "total_wall_s")


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: str() is the one line saying what is stored and how to go
    on; .out_dir, .n_stored (runs on disk, without errors), .n_evaluated (run this time)."""

    def __init__(self, out_dir: str, n_stored: int, n_evaluated: int):
        self.out_dir, self.n_stored, self.n_evaluated = out_dir, n_stored, n_evaluated
        super().__init__(f"interrupted: {n_stored} rows stored in {out_dir} "
                         f"({n_evaluated} run now); rerun to resume")


def default_out_dir(spec) -> str:
    slug = re.sub(r"[^a-z0-9]+", "-", spec.name.lower()).strip("-") or "study"
    return os.path.join("out", "study", slug)


def objective_value(row: dict, weights: dict) -> float:
    try:
        v = sum(w * float(row[ix]) for ix, w in weights.items())
    except (KeyError, TypeError, ValueError):
        return math.nan
    return v if math.isfinite(v) else math.nan


class _SigintSeen:
    """SIGINT raises KeyboardInterrupt as Python's own handler does, and is remembered:
    one that lands in a garbage-collector callback (distributed registers one) is printed
    as 'Exception ignored' and dropped by Python, and the study ran on to its end (exit 0
    after a Ctrl-C). The study checks .seen after every stored run. Main thread only."""

    def __init__(self):
        self.seen, self._old = False, None

    def _on(self, _sig, _frame):
        self.seen = True
        raise KeyboardInterrupt

    def __enter__(self):
        self.seen = False
        try:
            self._old = signal.signal(signal.SIGINT, self._on)
        except ValueError:  # not the main thread: Python's handler stays
            self._old = None
        return self

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False


_SIGINT = _SigintSeen()


class _Study:
    """One run of a study: points -> rows, through the store and the executor."""

    def __init__(self, spec, store, executor, progress, task, batch_task=None):
        self.spec, self.store, self.executor, self.progress = spec, store, executor, progress
        self.task = task
        # several points per task (the worker's vector lanes): batch_task(list) -> list
        self.batch_task = batch_task
        self.nominal = emu.resolved_params(spec.model, spec.set)
        self.keys: list = []       # the study's points, in order, as row keys
        self.n_evaluated = 0
        self.n_skipped = 0
        self.best = math.inf
        self.prov = store_mod.provenance()

    def _row_base(self, point: dict):
        explicit = {**self.spec.set, **point}
        resolved = dict(self.nominal)
        for k, v in explicit.items():
            resolved[k] = float(v) if emu.is_number(v) else v
        seed = resolved.get("sim.seed")
        seed = int(seed) if emu.is_number(seed) else None
        key = store_mod.row_key(self.spec.model, resolved, seed)
        return explicit, resolved, seed, key

    def _row(self, index, key, seed, resolved, result) -> dict:
        row = {"point": index, "key": key, "study": self.spec.name,
               "kind": self.spec.kind, "model": self.spec.model, "seed": seed}
        varied = self.spec.varied
        for k in varied + sorted(k for k in resolved if k not in varied):
            row[k] = resolved[k]
        for k, v in result.items():
            if k != "error" and not k.startswith("_"):
                row[k] = float(v) if emu.is_number(v) else v
        row["error"] = result.get("error")
        row.update(self.prov)
        return row

    def evaluate(self, points: list) -> list:
        """Rows of `points` (stored ones reused, the rest run as one batch), in order."""
        todo, seen, keys = [], set(), []
        for n, p in enumerate(points):
            explicit, resolved, seed, key = self._row_base(p)
            keys.append(key)
            if self.store.done(key):
                if key not in seen:
                    self.n_skipped += 1
                    self.progress.skip(1)
            elif key not in seen:
                todo.append((len(self.keys) + n, key, seed, resolved, explicit))
            seen.add(key)
        items = [(self.spec.model, t[-1]) for t in todo]
        for i, result in self._submit(items):
            index, key, seed, resolved, _ = todo[i]
            row = self._row(index, key, seed, resolved, result)
            if result.get("_frm") is not None:
                self._keep_frm(key, result["_frm"])
            self.store.add(row)
            self.n_evaluated += 1
            self._note_best(row)
            self.progress.step(best=self._best_text())
            if _SIGINT.seen:  # a Ctrl-C whose KeyboardInterrupt something swallowed
                raise KeyboardInterrupt
        rows = [self.store.rows[k] for k in keys]
        for r in rows:
            self._note_best(r)
        self.keys.extend(keys)
        return rows

    def _keep_frm(self, key, c):
        """[study] keep = ["frm"]: the run's curve as OUT/frm/<key>.parquet."""
        import pyarrow as pa
        import pyarrow.parquet as pq
        d = os.path.join(self.store.out_dir, "frm")
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, f"{key}.parquet")
        pq.write_table(pa.table({k: c[k] for k in ("r", "f_hz", "H", "coherence")}),
                       path + ".tmp")
        os.replace(path + ".tmp", path)

    def _submit(self, items):
        """(index, result) of every item in completion order: LANES points per task when
        there is a batch task, fewer when that leaves a worker idle."""
        if self.batch_task is None or len(items) < 2:
            yield from self.executor.submit_all(self.task, items)
            return
        workers = max(1, int(getattr(self.executor, "workers", 1) or 1))
        parts = multirun.chunks(len(items), workers)
        for j, results in self.executor.submit_all(self.batch_task,
                                                   [items[a:b] for a, b in parts]):
            for k, r in enumerate(results):
                yield parts[j][0] + k, r

    def _note_best(self, row):
        v = objective_value(row, self.spec.objective)
        if v == v and v < self.best:
            self.best = v

    def _best_text(self):
        if not math.isfinite(self.best):
            return None
        names = "+".join(self.spec.objective)
        return f"{names} {self.best:.4g}"

    def objective_batch(self, points: list) -> list:
        return [objective_value(r, self.spec.objective) for r in self.evaluate(points)]


def run_study(spec, executor=None, out_dir: str | None = None, *, out: str | None = None,
              workers: int | None = None, scheduler: str | None = None,
              progress: bool | Progress = True, csv: bool = False,
              batch: int | None = None, evaluate=None) -> pd.DataFrame:
    """Run (or resume) a study and return its table.

    spec: a StudySpec, a study file's path or a dict of its content. executor: an object
    with submit_all(fn, items) (satmd_tools.study.executors), or "dask" | "local" | "serial"
    (made here with workers / scheduler, and closed at the end), or None for the default.
    evaluate: (model, params) -> dict of indices, a top-level function (it is pickled by
    name to the workers); default study.evaluate.local_evaluate_point (the persistent
    worker of satmd_tools.run.fastpath).
    out_dir (or out): the result folder, default out/study/<name>. The frame's attrs hold
    n_points, n_evaluated, n_skipped, wall_s, out_dir, paths and, for an optimisation,
    the optimiser's message."""
    spec = spec_mod.load(spec)
    out_dir = out_dir or out or default_out_dir(spec)
    t0 = time.perf_counter()
    own = executor is None or isinstance(executor, str)
    ex = make_executor(executor, workers=workers, scheduler=scheduler) if own else executor
    n_workers = getattr(ex, "workers", None) or workers or os.cpu_count() or 1
    # a part per 64 rows by default (each part costs ~10 ms of Arrow, most of it per column:
    # ~140 columns); the store still writes one at least every flush_s (5 s), so a killed
    # study loses at most the last few seconds of runs
    st = store_mod.Store(out_dir, batch=batch or spec.batch or max(64, 4 * int(n_workers)))
    if spec.text:
        with open(os.path.join(out_dir, "study.toml"), "w", encoding="utf-8") as fh:
            fh.write(spec.text)
    prog = progress if isinstance(progress, Progress) else Progress(
        kinds.of(spec).total(spec), label=spec.name, enabled=bool(progress))
    evaluate = evaluate or local_evaluate_point
    task = functools.partial(evaluate_task, fn=evaluate, keep=tuple(spec.keep))
    # an evaluation that can run several points together (.batch: the worker's lanes) gets
    # them LANES at a time; any other one point per task, as before. [study] keep = ["frm"]
    # needs each run's curve, which only the one-point path returns
    batch_task = (functools.partial(evaluate_batch_task, fn=evaluate)
                  if getattr(evaluate, "batch", None) and not spec.keep else None)
    run = _Study(spec, st, ex, prog, task, batch_task)
    attrs = {}
    interrupted = False
    try:
        with _SIGINT:
            attrs.update(kinds.of(spec).run(spec, run, out_dir, n_workers))
            interrupted = _SIGINT.seen
    except KeyboardInterrupt:
        interrupted = True
    finally:
        try:
            st.flush()
        except KeyboardInterrupt:  # the Ctrl-C landed in the flush itself: flush again
            interrupted = True
            st.flush()
        prog.close()
        if own:
            _close_quietly(ex)
    if interrupted:
        raise StudyInterrupted(out_dir, sum(st.done(k) for k in st.rows), run.n_evaluated)
    try:
        df = store_mod.table(st, run.keys, ["point", "key", "study", "kind", "model", "seed"])
        paths = store_mod.write_table(df, out_dir, csv=csv)
    except KeyboardInterrupt:  # every run is stored; the table was not written yet
        raise StudyInterrupted(out_dir, sum(st.done(k) for k in st.rows),
                               run.n_evaluated) from None
    attrs.update(n_points=len(run.keys), n_evaluated=run.n_evaluated, n_skipped=run.n_skipped,
                 wall_s=time.perf_counter() - t0, out_dir=out_dir, paths=paths,
                 objective=dict(spec.objective),
                 evaluate=f"{evaluate.__module__}.{evaluate.__name__}")
    df.attrs.update(attrs)
    return df


def _close_quietly(ex):
    """Close the executor; a second Ctrl-C while it winds down is not a traceback."""
    try:
        ex.close()
    except KeyboardInterrupt:
        pass


def best_row(df: pd.DataFrame, weights: dict):
    """The row with the lowest objective (weights: index -> weight), or None."""
    if df.empty:
        return None
    ok = df[df["error"].isna()] if "error" in df else df
    if ok.empty or any(ix not in ok for ix in weights):
        return None
    obj = sum(w * ok[ix] for ix, w in weights.items())
    return ok.loc[obj.idxmin()]
