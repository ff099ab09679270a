"""Optuna as the search engine: TPE and CMA-ES stay in the bounds and hold max_evals; NSGA-II
returns a Pareto front that is non-dominated; the journal beside the Parquet results resumes
a study without rerunning a sweep; inert keys are named and their duplicates collapsed;
[study] keep = ["frm"] stores each run's curve. Emulator runs are 20 s sweeps."""

import io
import os

import numpy as np
import pytest

from satmd_tools.analysis import curves
from satmd_tools.cli.cli_study import summarise
from satmd_tools.study.report import pareto_mask
from satmd_tools.study import insight, load, optimize, run_study
from satmd_tools.study.spec import OptimiseSpec, SpecError

SHORT = {"excitation.duration_s": 20}
BOUNDS = {"tmd.beta": [0.7, 1.0], "controller.w_per_s": [0, 500]}


def _bowl(points):
    return [1.0 + ((p["tmd.beta"] - 0.86) / 0.3) ** 2 * 20
            + ((p["controller.w_per_s"] - 40.0) / 500.0) ** 2 * 20 for p in points]


@pytest.mark.parametrize("method", ["tpe", "optuna-cma-es"])
def test_single_objective_samplers_bounds_budget(method):
    seen = []

    def batch(points):
        seen.extend(points)
        return _bowl(points)
    opt = OptimiseSpec(method=method, objective={"I1": 1.0},
                       start={"tmd.beta": 0.95, "controller.w_per_s": 450.0},
                       bounds={k: tuple(v) for k, v in BOUNDS.items()}, max_evals=30, seed=2)
    r = optimize.run_optimiser(opt, batch)
    assert len(seen) == r.n_evals == 30
    assert seen[0] == opt.start  # the start is the first trial
    for p in seen:
        assert 0.7 <= p["tmd.beta"] <= 1.0 and 0 <= p["controller.w_per_s"] <= 500
    assert r.best_value < _bowl([opt.start])[0] - 1.0


def _nsga(tmp_path, max_evals=12):
    return load({"study": {"name": "pareto", "model": "fw-davbg", "kind": "optimise",
                           "indices": ["I1", "I2"]},
                 "set": SHORT,
                 "optimise": {"method": "nsga-ii", "objective": ["I1", "I2"],
                              "start": {"tmd.beta": 0.852, "controller.w_per_s": 115},
                              "bounds": BOUNDS, "max_evals": max_evals, "population": 6,
                              "seed": 1}})


def test_nsga_ii_front_and_resume(rig_emu, tmp_path):
    out = str(tmp_path / "s")
    df = run_study(_nsga(tmp_path), "local", out=out, workers=2, progress=False)
    assert len(df) == 12 and df["error"].isna().all()
    front = df.attrs["pareto"]
    assert front and os.path.exists(os.path.join(out, "optuna.journal"))
    # the front is exactly the table's non-dominated rows
    mask = pareto_mask(df["I1"], df["I2"])
    assert sorted(round(p["I1"], 12) for p in front) == \
        sorted(round(v, 12) for v in df.loc[mask, "I1"].drop_duplicates())
    text = io.StringIO()
    summarise(df, _nsga(tmp_path), out=text)
    assert "Pareto front over I1 and I2" in text.getvalue()
    # a rerun with a larger budget replays the 12 from the store and runs only the new 6
    # trials (fewer sweeps when NSGA-II proposes a point it has already run)
    df2 = run_study(_nsga(tmp_path, 18), "local", out=out, workers=2, progress=False)
    assert len(df2) == 18
    assert (df2["key"].iloc[:12].to_numpy() == df["key"].to_numpy()).all()
    assert df2.attrs["n_evaluated"] == len(set(df2["key"].iloc[12:]) - set(df["key"])) >= 1


def test_list_objective_needs_a_multi_objective_method():
    with pytest.raises(SpecError, match="a list of objectives needs a multi-objective"):
        load({"study": {"name": "x", "model": "fw-davbg", "kind": "optimise"},
              "optimise": {"method": "nelder-mead", "objective": ["I1", "I2"],
                           "start": {"tmd.beta": 0.85}, "bounds": {"tmd.beta": [0.7, 1]}}})


def test_inert_key_is_named_and_duplicates_collapsed(rig_emu, tmp_path):
    spec = load({"study": {"name": "inert", "model": "ref-dbg", "kind": "grid",
                           "keep": ["frm"]},
                 "set": SHORT,
                 "grid": {"tmd.beta": {"list": [0.9, 0.95]},
                          "controller.w_per_s": {"list": [0, 50, 100]}}})
    out = str(tmp_path / "g")
    df = run_study(spec, "serial", out=out, progress=False)
    assert insight.inert(df, spec.varied, ["I1", "I2"]) .keys() == {"controller.w_per_s"}
    text = io.StringIO()
    summarise(df, spec, out=text)
    t = text.getvalue()
    assert "inert: controller.w_per_s" in t
    assert "(4 rows with the same indices as a better-listed one collapsed)" in t
    # keep = ["frm"]: each run's curve beside the table, its peak in the band is the row's I1
    for _, row in df.iterrows():
        c = curves.read(os.path.join(out, "frm", f"{row['key']}.parquet"))
        band = c[(c.r >= 0.5) & (c.r <= 1.5)]
        assert band.H.max() == row["I1"]
    assert "_frm" not in df.columns
    from satmd_tools.study import report
    paths = report.make_report(df, spec, out, fmt="svg")
    best = [p for p in paths if p.endswith("frm_best.svg")]
    assert best and "point 3: β 0.95" in open(best[0]).read()  # the best run, labelled


def test_importance_separates_a_key_that_matters():
    rng = np.random.default_rng(1)
    import pandas as pd
    d = pd.DataFrame({"a": rng.uniform(size=200), "b": rng.uniform(size=200)})
    d["I1"] = 3 * d.a + 0.01 * rng.normal(size=200)
    imp = insight.importances(d, ["a", "b"], "I1")
    assert imp["a"] > 0.9 and imp["b"] < 0.02
