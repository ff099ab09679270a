"""The scenario suite: the conditions a structure meets, each scored with the criterion that
fits it, side by side for several models (docs/suite.md).

    from satmd_tools import suite
    fams = suite.load_families()                      # examples/suite/*.toml
    res = suite.run_suite(fams, models=["fw-auto"], split="tuning", quick=True,
                          executor="local")           # a SuiteResult
    res.rows                                          # one dict per scenario x metric
    res.summary["fw-auto"]["tuning"]["worst_vs_fw_davbg"]

A family file (one per scenario family, examples/suite/NAME.toml):

    [family]     name, description, criterion = "frm" | "rms" | "failsafe"
    [set]        rig-emu keys every scenario of the family shares
    [[scenario]] name, split = "tuning" | "test", quick (bool), description,
                 criterion (overrides the family's), seeds = [..] (excitation.seed of a
                 random force, or sim.seed: one run each, the figures averaged),
                 set = { "key" = value, ... }

Criteria: frm -> I1, I2 (a sweep: the excitation covers the band); rms -> x_rms_m and
a_rms_mps2 over the steady part (satmd_tools.analysis.indices.response); failsafe -> whether the
controller went to its fail-safe level (a dead sensor channel: the outcome, not a number).
Every figure is also given as a ratio to ref-op (the optimal passive TMD) and to fw-davbg
(the fixed-w product law) on the same scenario, seed by seed.

The runs go to an executor of satmd_tools.study.executors (dask, local, serial) as tasks of
up to four runs (satmd_tools.study.evaluate.evaluate_batch_task: a task's runs of one model
in one satmd_tools.api.evaluate_batch, whose persistent worker of satmd_tools.run.fastpath
integrates the runs of one shape side by side in its vector lanes, each bit-identical to its
run alone); the runs are ordered by model and length first, so that a task's runs share a
shape. Each
finished run is a row of a
satmd_tools.study.store.Store (OUT/parts/*.parquet), keyed by the model, the run's keys and a
hash of the rig-emu binary: a rerun resumes and reruns only what a rebuilt emulator changed.
"""

from __future__ import annotations

import functools
import glob
import hashlib
import json
import math
import os
import re
import time
import tomllib
from dataclasses import dataclass, field

from . import binaries
from .analysis import reference
from .params import emu
from .study import store as store_mod

DEFAULT_MODELS = reference.SUITE_MODELS
REFERENCES = ("ref-op", "fw-davbg")
CRITERIA = {"frm": ("I1", "I2"), "rms": ("x_rms_m", "a_rms_mps2"), "failsafe": ("failsafe",)}
SPLITS = ("tuning", "test")
FAMILY_KEYS = ("name", "description", "criterion")
SCENARIO_KEYS = ("name", "split", "quick", "description", "criterion", "seeds", "set")
SEED_KEYS = ("excitation.seed", "sim.seed")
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


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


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


# ---- scoring ------------------------------------------------------------------------------

def _num(v):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _metric(run: dict, metric: str):
    if metric == "failsafe":
        return _num(run.get("failsafe_steps"))
    return _num(run.get(metric))


def score(scenarios, models, runs) -> list:
    """One row per scenario x metric: value per model (the mean over seeds), the ratio to
    ref-op and to fw-davbg (the mean of the per-seed ratios, same seed), its standard error
    over seeds (se_vs_fw_davbg), and for failsafe the outcome per model."""
    by = {}
    for r in runs:
        by.setdefault((r["scenario"], r["model"]), []).append(r)
    rows = []
    for sc in scenarios:
        for metric in CRITERIA[sc.criterion]:
            row = {"scenario": sc.id, "family": sc.family, "name": sc.name, "split": sc.split,
                   "criterion": sc.criterion, "metric": metric, "seeds": len(sc.seeds) or 1,
                   "values": {}, "vs_ref_op": {}, "vs_fw_davbg": {}, "se_vs_fw_davbg": {},
                   "errors": {}}
            if sc.criterion == "failsafe":
                row["outcome"] = {}
            refs = {ref: {r["seed"]: _metric(r, metric) for r in by.get((sc.id, ref), [])}
                    for ref in REFERENCES}
            for m in models:
                rs = by.get((sc.id, m), [])
                errs = [r.get("error") for r in rs if isinstance(r.get("error"), str)]
                vals = [_metric(r, metric) for r in rs]
                if errs:
                    row["errors"][m] = errs[0]
                if sc.criterion == "failsafe" and not errs and rs and not any(
                        _num(r.get("accel_dead")) > 0 for r in rs):
                    row["values"][m] = None
                    row["outcome"][m] = "n/a"  # no controller reading the channel
                    continue
                if not vals or any(math.isnan(v) for v in vals):
                    if not errs and sc.criterion == "frm":
                        reason = next((r.get("indices_reason") for r in rs if r.get("indices_reason")), None)
                        row["errors"][m] = f"no {metric}" + (f": {reason}" if reason else "")
                    row["values"][m] = None
                    continue
                if sc.criterion == "failsafe":
                    row["values"][m] = float(sum(vals) / len(vals))
                    if not any(_num(r.get("accel_dead")) > 0 for r in rs):
                        row["outcome"][m] = "n/a"  # it reads no accelerometer (ideal sensing)
                        continue
                    row["outcome"][m] = "failsafe" if all(v > 0 for v in vals) else (
                        "partly" if any(v > 0 for v in vals) else "none")
                    continue
                row["values"][m] = float(sum(vals) / len(vals))
                for ref in REFERENCES:
                    ratios = [v / refs[ref][r["seed"]] for v, r in zip(vals, rs)
                              if refs[ref].get(r["seed"]) not in (None, 0.0)
                              and not math.isnan(refs[ref].get(r["seed"]))]
                    if len(ratios) == len(vals):
                        mean = sum(ratios) / len(ratios)
                        row[f"vs_{ref.replace('-', '_')}"][m] = mean
                        if ref == "fw-davbg" and len(ratios) > 1:
                            var = sum((x - mean) ** 2 for x in ratios) / (len(ratios) - 1)
                            row["se_vs_fw_davbg"][m] = math.sqrt(var / len(ratios))
            rows.append(row)
    return rows


def summarise(rows, models) -> dict:
    """Per model and split (tuning, test, all): the geometric mean and the worst of the
    ratios to fw-davbg and to ref-op over every numeric figure, how many figures are
    more than 1 % worse than fw-davbg, and the fail-safe outcomes."""
    out = {}
    for m in models:
        out[m] = {}
        for split in (*SPLITS, "all"):
            sel = [r for r in rows if split == "all" or r["split"] == split]
            d = {"n": 0}
            for ref in ("fw_davbg", "ref_op"):
                xs = [r[f"vs_{ref}"][m] for r in sel if m in r[f"vs_{ref}"]]
                if xs:
                    d[f"geomean_vs_{ref}"] = math.exp(sum(math.log(x) for x in xs) / len(xs))
                    worst = max(range(len(xs)), key=lambda i: xs[i])
                    d[f"worst_vs_{ref}"] = xs[worst]
                    d[f"worst_vs_{ref}_at"] = [f"{r['scenario']} {r['metric']}" for r in sel
                                               if m in r[f"vs_{ref}"]][worst]
                    d["n"] = len(xs)
            xs = [r["vs_fw_davbg"][m] for r in sel if m in r["vs_fw_davbg"]]
            d["n_worse_than_fw_davbg_1pct"] = sum(1 for x in xs if x > 1.01)
            fs = [r for r in sel if r["criterion"] == "failsafe"
                  and r["outcome"].get(m) not in (None, "n/a")]
            if fs:
                d["failsafe_expected"] = len(fs)
                d["failsafe_seen"] = sum(1 for r in fs if r["outcome"].get(m) == "failsafe")
            d["errors"] = sum(1 for r in sel if m in r["errors"])
            out[m][split] = d
    return out


# ---- printing -----------------------------------------------------------------------------

def _fmt_value(metric, v) -> str:
    if v is None:
        return "-"
    if metric == "x_rms_m":
        return f"{v * 1e6:.3f}um"
    if metric == "a_rms_mps2":
        return f"{v:.4f}"
    if metric == "failsafe":
        return f"{v:.0f}"
    return f"{v:.3f}"


def format_table(res: SuiteResult) -> str:
    """The table: one line per scenario x metric; per model its value, the ratio to ref-op
    (/op) and to fw-davbg (/dv)."""
    models = res.models
    name_w = max(24, *(len(r["scenario"]) for r in res.rows)) if res.rows else 24
    cw = 26
    head = f"{'scenario':<{name_w}} {'split':<6} {'metric':<10}" + "".join(
        f"{m + '  (/op /dv)':>{cw}}" for m in models)
    lines = [head, "-" * len(head)]
    for r in res.rows:
        cells = []
        for m in models:
            v = r["values"].get(m)
            if r["criterion"] == "failsafe":
                oc = r.get("outcome", {}).get(m)
                cell = {None: "-", "failsafe": "fail-safe", "none": "NO fail-safe",
                        "partly": "partly", "n/a": "n/a (no accel)"}[oc]
            elif v is None:
                cell = "error" if m in r["errors"] else "-"
            else:
                op, dv = r["vs_ref_op"].get(m), r["vs_fw_davbg"].get(m)
                cell = (f"{_fmt_value(r['metric'], v)} {'-' if op is None else f'{op:.3f}'}"
                        f" {'-' if dv is None else f'{dv:.3f}'}")
            cells.append(f"{cell:>{cw}}")
        lines.append(f"{r['scenario']:<{name_w}} {r['split']:<6} {r['metric']:<10}" + "".join(cells))
    lines.append("")
    both = len({r["split"] for r in res.rows}) > 1
    for m in models:
        for split in (*SPLITS, "all"):
            d = res.summary[m][split]
            if not d.get("n") and not d.get("failsafe_expected"):
                continue
            if split == "all" and not both:
                continue  # the same as the one split shown
            parts = []
            if "geomean_vs_fw_davbg" in d:
                parts.append(f"vs fw-davbg geo-mean {d['geomean_vs_fw_davbg']:.3f}, worst "
                             f"{d['worst_vs_fw_davbg']:.3f} ({d['worst_vs_fw_davbg_at']}), "
                             f"{d['n_worse_than_fw_davbg_1pct']}/{d['n']} > +1 %")
            if "geomean_vs_ref_op" in d:
                parts.append(f"vs ref-op geo-mean {d['geomean_vs_ref_op']:.3f}")
            if "failsafe_expected" in d:
                parts.append(f"fail-safe {d['failsafe_seen']}/{d['failsafe_expected']}")
            if d.get("errors"):
                parts.append(f"{d['errors']} errors")
            lines.append(f"{m:<9} {split:<6}: " + "; ".join(parts))
    for r in res.rows:
        for m, e in r["errors"].items():
            lines.append(f"error: {r['scenario']} {r['metric']} {m}: {e}")
    return "\n".join(lines)


def heatmap(res: SuiteResult, path: str) -> str:
    """Two heat maps side by side: each figure as a ratio to fw-davbg and to ref-op (log
    colour scale centred on 1, green better, red worse), the value written in each cell."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import TwoSlopeNorm
    rows = [r for r in res.rows if r["criterion"] != "failsafe"]
    labels = [f"{r['scenario']} {r['metric']} [{r['split'][:2]}]" for r in rows]
    models = res.models
    fig, axes = plt.subplots(1, 2, figsize=(4 + 2.2 * len(models), 1.2 + 0.22 * len(rows)),
                             constrained_layout=True)
    for ax, ref in zip(axes, ("fw_davbg", "ref_op")):
        a = np.full((len(rows), len(models)), np.nan)
        for i, r in enumerate(rows):
            for j, m in enumerate(models):
                v = r[f"vs_{ref}"].get(m)
                if v:
                    a[i, j] = math.log2(v)
        lim = max(0.05, float(np.nanmax(np.abs(a)))) if np.isfinite(a).any() else 1.0
        im = ax.imshow(a, cmap="RdYlGn_r", norm=TwoSlopeNorm(0.0, -lim, lim), aspect="auto")
        for i in range(len(rows)):
            for j in range(len(models)):
                if np.isfinite(a[i, j]):
                    ax.text(j, i, f"{2 ** a[i, j]:.2f}", ha="center", va="center", fontsize=6)
        ax.set_xticks(range(len(models)), models, fontsize=7)
        ax.set_yticks(range(len(rows)), labels if ref == "fw_davbg" else [""] * len(rows),
                      fontsize=6)
        ax.set_title(f"ratio to {ref.replace('_', '-')}", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.5, label="log2 ratio")
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["DEFAULT_MODELS", "Family", "Scenario", "SuiteError", "SuiteResult", "format_table",
           "heatmap", "load_families", "load_family", "run_suite", "score", "select",
           "summarise"]
