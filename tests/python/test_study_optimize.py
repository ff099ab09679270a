"""The optimisers: they stay in the bounds, never run more than max_evals points, record
every evaluation, and improve on the start point (on a known function, then on the
emulator with short sweeps)."""

import pytest

from satmd_tools.study import optimize, run_study
from satmd_tools.study.spec import OptimiseSpec


def _spec(method, max_evals=40, start=(0.95, 450.0), seed=3):
    return OptimiseSpec(method=method, objective={"I1": 1.0},
                        start={"tmd.beta": start[0], "controller.w_per_s": start[1]},
                        bounds={"tmd.beta": (0.7, 1.0), "controller.w_per_s": (0.0, 500.0)},
                        max_evals=max_evals, seed=seed,
                        step=optimize.DEFAULT_STEP[method])


def _bowl(calls):
    """A smooth valley with its minimum 1.0 at beta 0.86, w 40 (inside the bounds)."""
    def batch(points):
        calls.append(list(points))
        return [1.0 + ((p["tmd.beta"] - 0.86) / 0.3) ** 2 * 20
                + ((p["controller.w_per_s"] - 40.0) / 500.0) ** 2 * 20 for p in points]
    return batch


@pytest.mark.parametrize("method", ["nelder-mead", "cma-es"])
def test_bounds_budget_and_progress(method):
    calls = []
    opt = _spec(method, max_evals=40)
    r = optimize.run_optimiser(opt, _bowl(calls))
    pts = [p for batch in calls for p in batch]
    assert len(pts) == r.n_evals == len(r.history) <= 40      # max_evals held exactly
    assert len({tuple(p.values()) for p in pts}) == len(pts)    # no point run twice
    for p in pts:
        assert 0.7 <= p["tmd.beta"] <= 1.0 and 0.0 <= p["controller.w_per_s"] <= 500.0
    assert pts[0] == opt.start                                  # the start point comes first
    start_value = r.history[0][1]
    assert r.best_value < start_value - 1.0                     # a real improvement
    assert r.best_value < 1.3
    if method == "cma-es":
        assert max(len(b) for b in calls) >= 6                  # a generation per batch


@pytest.mark.parametrize("method", ["nelder-mead", "cma-es"])
def test_a_minimum_on_the_bound_is_reached_from_inside(method):
    # minimum at beta = 0.7 (the lower bound): the search must press against it, not leave
    def batch(points):
        return [p["tmd.beta"] + (p["controller.w_per_s"] / 500.0 - 0.5) ** 2 for p in points]
    r = optimize.run_optimiser(_spec(method, max_evals=60, start=(0.9, 100.0)), batch)
    assert all(0.7 <= p["tmd.beta"] for p, _ in r.history)
    assert r.best["tmd.beta"] == pytest.approx(0.7, abs=0.02)


def test_cma_es_is_seeded():
    a = optimize.run_optimiser(_spec("cma-es", max_evals=20, seed=5), _bowl([]))
    b = optimize.run_optimiser(_spec("cma-es", max_evals=20, seed=5), _bowl([]))
    c = optimize.run_optimiser(_spec("cma-es", max_evals=20, seed=6), _bowl([]))
    assert [p for p, _ in a.history] == [p for p, _ in b.history]
    assert [p for p, _ in a.history] != [p for p, _ in c.history]


def test_failed_runs_do_not_stop_the_search():
    def batch(points):  # the emulator refuses w > 300 here: the row has an error, no index
        return [None if p["controller.w_per_s"] > 300 else p["tmd.beta"] for p in points]
    r = optimize.run_optimiser(_spec("nelder-mead", max_evals=15, start=(0.9, 280.0)), batch)
    assert r.best_value < 0.9 and r.n_evals == 15


STUDY = '''[study]
name = "opt"
model = "fw-davbg"
kind = "optimise"
[set]
"excitation.duration_s" = 20
[optimise]
method = "{method}"
start = {{ "tmd.beta" = 0.95, "controller.w_per_s" = 115 }}
bounds = {{ "tmd.beta" = [0.8, 1.0], "controller.w_per_s" = [0, 500] }}
max_evals = 7
'''


@pytest.mark.parametrize("method", ["nelder-mead", "cma-es"])
def test_an_optimisation_study_on_the_emulator(rig_emu, tmp_path, method):
    from satmd_tools.study import spec as S
    spec = S.parse_text(STUDY.format(method=method), "opt.toml")
    df = run_study(spec, "serial", tmp_path, progress=False)
    assert len(df) == 7 and df.attrs["n_evaluated"] == 7        # every evaluation is a row
    assert df["error"].isna().all()
    assert df.loc[0, "tmd.beta"] == 0.95 and df.loc[0, "controller.w_per_s"] == 115.0
    assert df["tmd.beta"].between(0.8, 1.0).all()
    assert df["I1"].min() < df.loc[0, "I1"]                     # better than the start
    # a rerun asks the same points and finds them all in the store
    again = run_study(spec, "serial", tmp_path, progress=False)
    assert again.attrs["n_evaluated"] == 0 and again.attrs["n_skipped"] == 7
    assert again["I1"].tolist() == df["I1"].tolist()
