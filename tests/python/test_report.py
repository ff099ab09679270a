"""satmd_tools.study.report: the Pareto helper finds exactly the non-dominated points; every
kind of study writes its PNGs (a synthetic table, no emulator)."""

import os
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from satmd_tools.study import report


def test_pareto_mask_known_set():
    # (I1, I2): front is a=(1,5), b=(2,3), c=(4,1); d dominated by b; e duplicate of b;
    # f dominated by c (same I2, larger I1); g NaN never on the front
    a = [1, 2, 4, 3, 2, 5, np.nan]
    b = [5, 3, 1, 4, 3, 1, 0]
    assert report.pareto_mask(a, b).tolist() == [True, True, True, False, True, False,
                                                 False]


def test_pareto_matches_brute_force():
    rng = np.random.default_rng(3)
    a, b = rng.random(300), rng.random(300)
    brute = [not any((a[j] <= a[i] and b[j] <= b[i]) and (a[j] < a[i] or b[j] < b[i])
                     for j in range(300)) for i in range(300)]
    assert report.pareto_mask(a, b).tolist() == brute
    df = pd.DataFrame({"I1": a, "I2": b})
    front = report.pareto_front(df)
    assert len(front) == sum(brute) and front["I1"].is_monotonic_increasing
    assert front["I2"].is_monotonic_decreasing


def _grid_df():
    beta = np.linspace(0.8, 0.95, 7)
    w = np.array([0, 10, 20, 40, 80])
    B, W = np.meshgrid(beta, w, indexing="ij")
    i1 = 5 + 40 * (B - 0.87) ** 2 + 0.0004 * (W - 15) ** 2
    i2 = 2 + 10 * (B - 0.9) ** 2 + 0.0002 * (W - 40) ** 2
    return pd.DataFrame({"tmd.beta": B.ravel(), "controller.w_per_s": W.ravel(),
                         "I1": i1.ravel(), "I2": i2.ravel(), "model": "fw-davbg",
                         "seed": 1, "wall_s": 0.1})


def _names(paths):
    for p in paths:
        assert os.path.getsize(p) > 5000, p  # a real picture, not an empty canvas
    return sorted(os.path.basename(p) for p in paths)


def test_grid_report(tmp_path):
    spec = SimpleNamespace(kind="grid", varied=["tmd.beta", "controller.w_per_s"],
                           indices=["I1", "I2"], name="beta-w grid", model="fw-davbg")
    got = _names(report.make_report(_grid_df(), spec, str(tmp_path), fmt="png"))
    assert got == ["importance_I1.png", "line_controller.w_per_s.png", "line_tmd.beta.png",
                   "map_I1_tmd.beta_controller.w_per_s.png",
                   "map_I2_tmd.beta_controller.w_per_s.png", "parallel_I1.png",
                   "pareto_I1_I2.png"]


def test_report_is_vector_by_default(tmp_path):
    spec = SimpleNamespace(kind="grid", varied=["tmd.beta", "controller.w_per_s"],
                           indices=["I1", "I2"], name="beta-w grid", model="fw-davbg")
    paths = report.make_report(_grid_df(), spec, str(tmp_path))
    assert len(paths) == 7 and all(p.endswith(".pdf") for p in paths)
    for p in paths:
        with open(p, "rb") as fh:
            assert fh.read(4) == b"%PDF"
    df = _grid_df()
    df = df[df["tmd.beta"] == df["tmd.beta"].min()].drop(columns="tmd.beta")
    svg = report.make_report(df, None, str(tmp_path / "svg"), fmt="svg")
    text = open([p for p in svg if "line_" in p][0]).read()
    assert "DaVBG displacement weight w [1/s]" in text  # the axis label from the table


def test_one_key_report_without_spec(tmp_path):
    df = _grid_df()
    df = df[df["controller.w_per_s"] == 10].drop(columns="controller.w_per_s")
    got = _names(report.make_report(df, None, str(tmp_path), fmt="png"))
    assert got == ["line_tmd.beta.png", "pareto_I1_I2.png"]


def test_montecarlo_report_and_stats(tmp_path):
    rng = np.random.default_rng(7)
    df = pd.DataFrame({"damper.f_max": rng.uniform(104, 156, 100),
                       "primary.zeta": rng.uniform(0.005, 0.015, 100),
                       "sim.seed": np.arange(100)})
    df["I1"] = 6 + (df["damper.f_max"] - 130) ** 2 / 500 + rng.normal(0, 0.1, 100)
    df["I2"] = 2.5 + 20 * df["primary.zeta"]
    spec = SimpleNamespace(kind="montecarlo", varied=["damper.f_max", "primary.zeta",
                                                      "sim.seed"], indices=["I1"],
                           name="mc", model="ref-dbg")
    got = _names(report.make_report(df, spec, str(tmp_path), fmt="png"))
    assert got == ["hist_I1.png", "hist_I2.png", "mc_scatter.png", "pareto_I1_I2.png"]
    st = report.mc_stats(df["I1"])
    assert st["n"] == 100 and st["mean"] == pytest.approx(df["I1"].mean())
    assert st["p5"] < st["p50"] < st["p95"]


def test_optimise_history(tmp_path):
    f = [9.0, 7.0, 8.0, 6.5, 6.6, 6.4]
    df = pd.DataFrame({"eval": range(6), "tmd.beta": np.linspace(0.8, 0.9, 6),
                       "controller.w_per_s": np.linspace(10, 20, 6), "I1": f,
                       "I2": [3.0] * 6})
    spec = SimpleNamespace(kind="optimise", varied=["tmd.beta", "controller.w_per_s"],
                           indices=["I1"], name="opt", model="fw-davbg",
                           objective={"I1": 1.0})
    got = _names(report.make_report(df, spec, str(tmp_path), fmt="png"))
    assert got == ["history.png", "pareto_I1_I2.png", "path_tmd.beta_controller.w_per_s.png"]
