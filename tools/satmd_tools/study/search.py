"""Optuna as a study's search engine: TPE and CMA-ES for one objective, NSGA-II (or
multi-objective TPE) for several, with the Optuna study stored beside the Parquet results
([optimise] method = "tpe", "optuna-cma-es" or "nsga-ii"; tools/README.md, Studies).

The start point is the first trial (the table shows the gain, as with Nelder-Mead). Trials
are asked in batches of the executor's worker count (TPE with the constant liar, so a
batch spreads out; NSGA-II a generation at a time in chunks), each batch one call of the
runner's evaluation, so every trial is a row of the study table. max_evals counts trials.

Storage: OUT/optuna.journal (Optuna's JournalStorage in a file, beside results.parquet).
A rerun loads it: the finished trials are replayed from the Parquet store (no sweep runs
again), a trial the interrupted run had asked but not told is told from its stored row if
it has one, and the search continues up to max_evals. (The samplers' random state is not
stored: a resumed search is valid but not the same sequence as an uninterrupted one.)

Result: the best trial (one objective), or for several the Pareto front (OptResult.pareto:
the non-dominated trials' params and values, sorted by the first objective).
Which method when, measured: docs/studies.md, Search.
"""

from __future__ import annotations

import math
import os
import warnings

from .vocab import FAILED, OptResult

JOURNAL = "optuna.journal"


def _optuna():
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


def sampler_for(opt, parallel: int):
    s = _optuna().samplers
    if opt.method == "nsga-ii":
        return s.NSGAIISampler(population_size=opt.population or max(8, 2 * parallel),
                               seed=opt.seed)
    if opt.method == "optuna-cma-es":
        return s.CmaEsSampler(x0=dict(opt.start), seed=opt.seed, n_startup_trials=0,
                              sigma0=None, restart_strategy=None, warn_independent_sampling=False)
    return s.TPESampler(seed=opt.seed, n_startup_trials=opt.population or 10, multivariate=True,
                        constant_liar=parallel > 1, group=False)


def _storage(path: str | None):
    optuna = _optuna()
    if path is None:
        return optuna.storages.InMemoryStorage()
    from optuna.storages.journal import JournalFileBackend, JournalFileOpenLock
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    return optuna.storages.JournalStorage(JournalFileBackend(path,
                                                             lock_obj=JournalFileOpenLock(path)))


def _values(row: dict, names: list) -> list:
    out = []
    for ix in names:
        try:
            v = float(row.get(ix))
        except (TypeError, ValueError):
            v = math.nan
        out.append(v if math.isfinite(v) and not row_failed(row) else FAILED)
    return out


def row_failed(row: dict) -> bool:
    e = row.get("error")
    return e is not None and not (isinstance(e, float) and e != e)


def run_optuna(opt, evaluate_batch=None, *, rows_batch=None, storage: str | None = None,
               study_name: str = "satmd", parallel: int = 1) -> OptResult:
    """Run (or resume) the search. rows_batch(points) -> rows (dicts with the indices) is
    what the runner hands in; evaluate_batch(points) -> weighted objective values is the
    fallback for one objective. storage: the journal file (None: in memory)."""
    optuna = _optuna()
    names = list(opt.objectives or opt.objective)
    multi = opt.objectives is not None
    weights = dict(opt.objective)

    def batch(points):
        if rows_batch is not None:
            rows = rows_batch(points)
            if multi:
                return [_values(r, names) for r in rows]
            return [[sum(w * v for w, v in zip(weights.values(), _values(r, list(weights))))]
                    if not row_failed(r) else [FAILED] for r in rows]
        return [[float(v) if v is not None and math.isfinite(v) else FAILED]
                for v in evaluate_batch(points)]

    dists = {k: optuna.distributions.FloatDistribution(lo, hi)
             for k, (lo, hi) in opt.bounds.items()}
    study = optuna.create_study(
        study_name=study_name, storage=_storage(storage), load_if_exists=True,
        directions=["minimize"] * (len(names) if multi else 1),
        sampler=sampler_for(opt, parallel))
    TS = optuna.trial.TrialState
    old = study.get_trials(deepcopy=False)
    history = []
    # resume: the finished trials' rows from the store (no sweep runs), then the asked
    # but untold ones (an interrupted batch) told from their rows
    for state in (TS.COMPLETE, TS.RUNNING):
        again = [t for t in old if t.state == state]
        for t, v in zip(again, batch([dict(t.params) for t in again]) if again else []):
            if state == TS.RUNNING:
                study.tell(t.number, v if multi else v[0])
            history.append((dict(t.params), v))
    if not old:
        study.enqueue_trial(dict(opt.start))
    n_done = len([t for t in study.get_trials(deepcopy=False) if t.state == TS.COMPLETE])
    step = max(1, int(parallel))
    while n_done < opt.max_evals:
        n = min(step, opt.max_evals - n_done)
        trials = [study.ask(dists) for _ in range(n)]
        for t, v in zip(trials, batch([dict(t.params) for t in trials])):
            study.tell(t, v if multi else v[0])
            history.append((dict(t.params), v))
        n_done += n
    res_msg = f"{opt.method}: {n_done} trials (Optuna {optuna.__version__}" + (
        f", stored in {storage})" if storage else ")")
    if multi:
        ranked = sorted(study.best_trials, key=lambda t: tuple(t.values))
        front = [t for i, t in enumerate(ranked)   # a point NSGA-II proposed twice: once
                 if i == 0 or t.values != ranked[i - 1].values]
        pareto = [{**t.params, **dict(zip(names, t.values)), "trial": t.number} for t in front]
        first = front[0] if front else None
        return OptResult(dict(first.params) if first else {},
                         first.values[0] if first else math.inf, n_done,
                         res_msg + f"; Pareto front of {len(front)} trials over "
                         f"{' and '.join(names)}", history, pareto)
    bt = study.best_trial
    return OptResult(dict(bt.params), float(bt.value), n_done, res_msg,
                     [(p, v[0]) for p, v in history])


__all__ = ["JOURNAL", "run_optuna", "sampler_for"]
