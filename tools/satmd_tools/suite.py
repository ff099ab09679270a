"""The scenario suite: the conditions a structure meets, each scored with the criterion that
fits it, side by side for several models (docs/suite.md).

    from satmd_tools import suite
    fams = suite.load_families()                      # examples/suite/*.toml
    res = suite.run_suite(fams, models=["fw-auto"], split="tuning", quick=True,
                          executor="local")           # a SuiteResult
    res.rows                                          # one dict per scenario x metric
    res.summary["fw-auto"]["tuning"]["worst_vs_fw_davbg"]

The family files (examples/suite/NAME.toml) and the criteria are in docs/suite.md; the
scoring and printing in suite_score. The runs go to an executor of satmd_tools.study.executors
as tasks of up to four runs of one model and length (satmd_tools.study.evaluate.
evaluate_batch_task: one satmd_tools.api.evaluate_batch, integrated side by side in the
worker's vector lanes, each bit-identical to its run alone); each finished run is a row of
a satmd_tools.study.store.Store (OUT/parts/*.parquet), keyed by the model, the run's keys and a
hash of the rig-emu binary: a rerun resumes and reruns only what a rebuilt emulator changed.
"""

from __future__ import annotations

import functools
import glob
import hashlib
import json
import os
import re
import time
import tomllib
from dataclasses import dataclass, field

from . import binaries
from .analysis import reference
from .params import emu
from .study import store as store_mod
from .suite_score import CRITERIA, REFERENCES, SPLITS, format_table, heatmap, score, summarise

DEFAULT_MODELS = reference.SUITE_MODELS
FAMILY_KEYS = ("name", "description", "criterion")
SCENARIO_KEYS = ("name", "split", "quick", "description", "criterion", "seeds", "set")
NAME_RE = re.compile(r"^[a-z0-9][a-z0-9_.+-]*$")


def suite_dir() -> str:
    return os.path.join(binaries.ROOT, "examples", "suite")


class SuiteError(ValueError):
    """A family file is not valid; str() is one line: FILE:LINE: where: what; allowed."""


@dataclass
class Scenario:
    family: str
    name: str
    split: str
    criterion: str
    params: dict
    quick: bool = False
    seeds: list = field(default_factory=list)   # [] = one run with the params as they are
    seed_key: str = "excitation.seed"
    description: str = ""

    @property
    def id(self) -> str:
        return f"{self.family}/{self.name}"

    def runs(self) -> list:
        """[(seed or None, params)] of this scenario."""
        if not self.seeds:
            return [(None, dict(self.params))]
        return [(s, {**self.params, self.seed_key: s}) for s in self.seeds]


@dataclass
class Family:
    name: str
    description: str
    criterion: str
    scenarios: list
    source: str


# ---- the files ----------------------------------------------------------------------------

class _Where:
    """Line numbers of a family file: the n-th [[scenario]] header and keys inside it."""

    def __init__(self, path: str, text: str):
        self.path, self.lines = path, text.splitlines()
        self.heads = [i for i, ln in enumerate(self.lines) if re.match(r"^\s*\[\[\s*scenario\s*\]\]", ln)]

    def line(self, scenario=None, key=None, table=None) -> int | None:
        if scenario is None:
            lo, hi = 0, (self.heads[0] if self.heads else len(self.lines))
            if table is not None:
                for i, ln in enumerate(self.lines[lo:hi]):
                    if re.match(rf"^\s*\[\s*{re.escape(table)}\s*\]", ln):
                        if key is None:
                            return i + 1
                        lo = i
                        break
        else:
            if scenario >= len(self.heads):
                return None
            lo = self.heads[scenario]
            hi = self.heads[scenario + 1] if scenario + 1 < len(self.heads) else len(self.lines)
            if key is None:
                return lo + 1
        if key is None:
            return None
        for k in dict.fromkeys((key, key.split(".")[-1])):  # "a.b" quoted, or b of a bare a.b
            pat = re.compile(rf'(^|[{{,\s.])"?{re.escape(k)}"?\s*=')
            for i in range(lo, hi):
                if pat.search(self.lines[i]):
                    return i + 1
        return None

    def fail(self, what: str, problem: str, allowed: str | None = None, scenario=None, key=None,
             table=None):
        no = self.line(scenario, key, table)
        msg = f"{self.path}:{no}: {what}: {problem}" if no else f"{self.path}: {what}: {problem}"
        raise SuiteError(msg + (f"; allowed: {allowed}" if allowed else ""))


def _fmt(v) -> str:
    return json.dumps(v) if isinstance(v, (str, bool)) or v is None else f"{v!r}"


def _check_params(w: _Where, d, what: str, scenario=None, table=None) -> dict:
    if not isinstance(d, dict):
        w.fail(what, "must be a table of rig-emu keys", '{ "excitation.kind" = "sine", ... }',
               scenario, None, table)
    out = {}
    flat = {}
    for k, v in d.items():  # a bare dotted key (excitation.kind = ...) parses as a sub-table
        if isinstance(v, dict):
            for k2, v2 in v.items():
                flat[f"{k}.{k2}"] = v2
        else:
            flat[k] = v
    table_ = emu.param_table()
    for k, v in flat.items():
        if k not in table_:
            import difflib
            near = difflib.get_close_matches(k, list(table_), n=3)
            w.fail(f"{what} {k} = {_fmt(v)}", "unknown rig-emu key" +
                   (f" (did you mean {', '.join(near)}?)" if near else ""),
                   "a key of `./satmd params`", scenario, k, table)
        err = emu.check_value(k, v)
        if err:
            w.fail(f"{what} {k} = {_fmt(v)}", err, emu.describe_range(table_[k]), scenario,
                   k, table)
        out[emu.canonical(k)] = v
    return out


def load_family(path: str) -> Family:
    """One family file -> Family; SuiteError names file:line, the key, value and what is
    allowed."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except OSError as e:
        raise SuiteError(f"{path}: cannot read: {e.strerror}") from None
    text = raw.decode("utf-8", errors="replace")
    w = _Where(path, text)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SuiteError(f"{path}: not valid TOML: {e}") from None
    for k in doc:
        if k not in ("family", "set", "scenario"):
            w.fail(f"[{k}]", "unknown table", "[family], [set], [[scenario]]", key=k)
    fam = doc.get("family")
    if not isinstance(fam, dict):
        w.fail("[family]", "missing", '[family] with name and criterion = "frm" | "rms" | "failsafe"')
    for k in fam:
        if k not in FAMILY_KEYS:
            w.fail(f"[family] {k}", "unknown key", ", ".join(FAMILY_KEYS), key=k, table="family")
    name = fam.get("name")
    if not isinstance(name, str) or not NAME_RE.match(name):
        w.fail(f"[family] name = {_fmt(name)}", "missing or not a name",
               "lower-case letters, digits, - _ . +", key="name", table="family")
    crit = fam.get("criterion", "frm")
    if crit not in CRITERIA:
        w.fail(f"[family] criterion = {_fmt(crit)}", "unknown criterion", ", ".join(CRITERIA),
               key="criterion", table="family")
    common = _check_params(w, doc.get("set", {}), "[set]", table="set")
    scs = doc.get("scenario")
    if not isinstance(scs, list) or not scs:
        w.fail("[[scenario]]", "none given", "one [[scenario]] table per scenario")
    out, seen = [], set()
    for i, s in enumerate(scs):
        where = f"[[scenario]] #{i + 1}"
        for k in s:
            if k not in SCENARIO_KEYS:
                w.fail(f"{where} {k}", "unknown key", ", ".join(SCENARIO_KEYS), i, k)
        sname = s.get("name")
        if not isinstance(sname, str) or not NAME_RE.match(sname):
            w.fail(f"{where} name = {_fmt(sname)}", "missing or not a name",
                   "lower-case letters, digits, - _ . +", i, "name" if sname is not None else None)
        where = f"[[scenario]] {sname}"
        if sname in seen:
            w.fail(f"{where}", "a second scenario of this name", "unique names", i, "name")
        seen.add(sname)
        split = s.get("split")
        if split not in SPLITS:
            w.fail(f"{where} split = {_fmt(split)}", "missing or unknown split", " or ".join(
                f'"{x}"' for x in SPLITS) + " (constants are fitted on tuning only)",
                i, "split" if split is not None else None)
        quick = s.get("quick", False)
        if not isinstance(quick, bool):
            w.fail(f"{where} quick = {_fmt(quick)}", "not a boolean", "true, false", i, "quick")
        sc = s.get("criterion", crit)
        if sc not in CRITERIA:
            w.fail(f"{where} criterion = {_fmt(sc)}", "unknown criterion", ", ".join(CRITERIA),
                   i, "criterion")
        params = {**common, **_check_params(w, s.get("set", {}), f"{where} set", i)}
        seeds = s.get("seeds", [])
        if not isinstance(seeds, list) or any(isinstance(x, bool) or not isinstance(x, int)
                                              or x < 0 for x in seeds) or len(set(seeds)) != len(seeds):
            w.fail(f"{where} seeds = {_fmt(seeds)}", "not a list of distinct integers >= 0",
                   "e.g. [1, 2, 3, 4]", i, "seeds")
        seed_key = "excitation.seed" if params.get("excitation.kind") == "random" else "sim.seed"
        if seeds and seed_key in params:
            w.fail(f"{where} seeds", f"{seed_key} is set too", f"seeds or {seed_key}, not both",
                   i, "seeds")
        if sc == "frm" and params.get("excitation.kind") in ("sine", "steps"):
            w.fail(f"{where} criterion = \"frm\"", f"excitation.kind={params['excitation.kind']}"
                   " gives no I1/I2", 'criterion = "rms"', i, "criterion")
        out.append(Scenario(family=name, name=sname, split=split, criterion=sc, params=params,
                            quick=quick, seeds=list(seeds), seed_key=seed_key,
                            description=str(s.get("description", ""))))
    return Family(name=name, description=str(fam.get("description", "")), criterion=crit,
                  scenarios=out, source=path)


def load_families(paths=None) -> list:
    """The family files (default examples/suite/*.toml, in name order)."""
    if paths is None:
        paths = sorted(glob.glob(os.path.join(suite_dir(), "*.toml")))
        if not paths:
            raise SuiteError(f"{suite_dir()}: no family files (*.toml)")
    fams = [load_family(p) for p in paths]
    names = [f.name for f in fams]
    for n in names:
        if names.count(n) > 1:
            raise SuiteError(f"family '{n}' defined twice: "
                             + ", ".join(f.source for f in fams if f.name == n))
    return fams


def select(families, split: str = "all", quick: bool = False, only=None) -> list:
    """The scenarios of `split` (tuning | test | all), only the quick ones with quick, only
    those whose id or family matches one of `only` (fnmatch patterns) when given."""
    import fnmatch
    if split not in (*SPLITS, "all"):
        raise SuiteError(f"split '{split}': allowed tuning, test, all")
    out = []
    for f in families:
        for s in f.scenarios:
            if split != "all" and s.split != split:
                continue
            if quick and not s.quick:
                continue
            if only and not any(fnmatch.fnmatch(s.id, p) or fnmatch.fnmatch(s.family, p)
                                for p in only):
                continue
            out.append(s)
    return out


# ---- running ------------------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _emu_hash(path: str, mtime: float, size: int) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()[:16]


def emu_fingerprint() -> str:
    """A hash of the rig-emu binary (the laws are in it): a rebuilt emulator is new runs."""
    p = binaries.rig_emu_path()
    st = os.stat(p)
    return _emu_hash(p, st.st_mtime, st.st_size)


def _evaluate(model, params):
    from . import api  # the API imports the study package; import late
    return api.evaluate_point(model, params)


def _evaluate_batch(model, params_list):
    from . import api
    return api.evaluate_batch(model, params_list)


# evaluate_batch_task runs a task's runs of one model through this, together
_evaluate.batch = _evaluate_batch


def _batch_order(todo) -> list:
    """todo's indices by model, then the run's length (what a shape of the worker's vector
    lanes needs alike, with the damper and the rates the model fixes), then as listed."""
    def length(p):
        v = p.get("excitation.duration_s")
        return (0, "") if v is None else (1, str(v))
    return sorted(range(len(todo)), key=lambda i: (todo[i][1], length(todo[i][4]), i))


@dataclass
class SuiteResult:
    rows: list          # one dict per scenario x metric (see run_suite)
    summary: dict       # model -> split -> figures
    models: list
    scenarios: list
    runs: list          # one dict per run: scenario, model, seed, key, error and the indices
    attrs: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"suite": "satmd", "models": self.models, **self.attrs,
                "rows": self.rows, "summary": self.summary}


def run_suite(families=None, models=DEFAULT_MODELS, split: str = "all", quick: bool = False,
              only=None, overrides: dict | None = None, executor="local", workers=None,
              scheduler=None, out_dir: str | None = None, progress: bool = True,
              reuse=()) -> SuiteResult:
    """Run (or resume) the suite and score it.

    families: load_families()'s list (default: examples/suite). models: the models to
    compare; ref-op and fw-davbg are always run (the ratios need them). overrides:
    {model: {key: value}} applied to that model's runs only (e.g. a law's constants under
    tuning). executor: "dask" | "local" | "serial" or an Executor. out_dir: the store
    (default out/suite). reuse: models whose stored runs are taken whatever rig-emu binary
    made them (their key leaves out the binary's hash: the references while only another
    law's code changes)."""
    from .run import multirun
    from .study.executors import Executor, make_executor
    from .study.evaluate import evaluate_batch_task
    from .study.progress import Progress
    families = load_families() if families is None else families
    scenarios = select(families, split, quick, only)
    if not scenarios:
        raise SuiteError(f"no scenario in split '{split}'" + (" with quick" if quick else "")
                         + (f" matching {' '.join(only)}" if only else ""))
    names = emu.model_names()
    models = list(dict.fromkeys(models))
    for m in models:
        if m not in names:
            raise SuiteError(f"model '{m}': unknown; allowed: {', '.join(names)}")
    overrides = {m: dict(v) for m, v in (overrides or {}).items()}
    for m in reuse:
        if m not in names:
            raise SuiteError(f"reuse: model '{m}': unknown; allowed: {', '.join(names)}")
    for m, kv in overrides.items():
        if m not in names:
            raise SuiteError(f"override for model '{m}': unknown model; allowed: {', '.join(names)}")
        for k, v in kv.items():
            if k not in emu.param_table():
                raise SuiteError(f"override {m}:{k}={v}: unknown rig-emu key")
            err = emu.check_value(k, v)
            if err:
                raise SuiteError(f"override {m}:{k}={v}: {err}; allowed: "
                                 f"{emu.describe_range(emu.param_table()[k])}")
    run_models = models + [r for r in REFERENCES if r not in models]
    out_dir = out_dir or os.path.join("out", "suite")
    fp = emu_fingerprint()
    st = store_mod.Store(out_dir, batch=16)
    jobs, todo = [], []
    for sc in scenarios:
        for m in run_models:
            for seed, params in sc.runs():
                p = {**params, **overrides.get(m, {})}
                key = store_mod.row_key(m, p if m in reuse else {**p, "_rig_emu": fp}, seed)
                jobs.append((sc, m, seed, key))
                if not st.done(key) and key not in {t[3] for t in todo}:
                    todo.append((sc, m, seed, key, p))
    t0 = time.perf_counter()
    prog = Progress(len(todo), label="suite", enabled=progress)
    own = not isinstance(executor, Executor)
    ex = make_executor(executor, workers=workers, scheduler=scheduler) if own else executor
    prov = store_mod.provenance()
    try:
        task = functools.partial(evaluate_batch_task, fn=_evaluate)
        order = _batch_order(todo)
        workers = max(1, int(getattr(ex, "workers", 1) or 1))
        parts = [order[a:b] for a, b in multirun.chunks(len(order), workers)]
        done = ((i, res) for j, results in
                ex.submit_all(task, [[(todo[i][1], todo[i][4]) for i in part] for part in parts])
                for i, res in zip(parts[j], results))
        for i, res in done:
            sc, m, seed, key, p = todo[i]
            row = {"key": key, "scenario": sc.id, "family": sc.family, "split": sc.split,
                   "model": m, "seed": seed, "rig_emu": fp,
                   "params": json.dumps(p, sort_keys=True)}
            for k, v in res.items():
                if k != "error":
                    row[k] = float(v) if emu.is_number(v) else v
            row["error"] = res.get("error")
            row.update(prov)
            st.add(row)
            prog.step()
    finally:
        st.flush()
        prog.close()
        if own:
            ex.close()
    runs = []
    for sc, m, seed, key in jobs:
        r = dict(st.rows.get(key) or {"error": "not run"})
        r.update(scenario=sc.id, model=m, seed=seed, key=key)
        runs.append(r)
    rows = score(scenarios, models, runs)
    summary = summarise(rows, models)
    attrs = {"split": split, "quick": quick, "n_scenarios": len(scenarios),
             "n_runs": len(jobs), "n_run_now": len(todo), "wall_s": time.perf_counter() - t0,
             "out_dir": out_dir, "rig_emu": fp, "overrides": overrides}
    return SuiteResult(rows=rows, summary=summary, models=models, scenarios=scenarios,
                       runs=runs, attrs=attrs)


__all__ = ["DEFAULT_MODELS", "Family", "Scenario", "SuiteError", "SuiteResult", "format_table",
           "heatmap", "load_families", "load_family", "run_suite", "score", "select",
           "summarise"]
