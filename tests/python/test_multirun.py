"""Runs side by side (rig-emu serve batches, vector lanes) and the multi-run commands on the
persistent worker: every lane bit-identical to its run alone and to the single-run path,
whichever lanes the CPU has; a lane that diverges fails alone, with the message of its run
alone; ./satmd sweep, run-all and eval give what the single-run path gives."""

import json
import subprocess

import numpy as np
import pytest
from conftest import last_json, run_satmd

from satmd_tools import binaries
from satmd_tools.run import fastpath, multirun
from satmd_tools.analysis import frm, indices, rundata

SHORT = {"excitation.duration_s": 10}
POINTS = {
    "fw-davbg": [{"tmd.beta": b, "controller.w_per_s": w} for b, w in
                 ((0.8, 0), (0.87, 15), (0.9, 60), (0.95, 115), (0.83, 30))],
    "fw-auto": [{"sim.seed": s} for s in (1, 2, 3)],
    "ref-dbg": [{"tmd.beta": 0.9}, {"tmd.beta": 0.965, "damper.f_max": 30.0}],
    "ref-isa": [{}, {"tmd.beta": 0.9}],
    "ref-op": [{}, {"tmd.beta": 0.93}],
}


def same(a: dict, b: dict, rel=1e-12):
    """a and b have the same keys and values; the worker-analysed figures (indices.
    WORKER_KEYS, another FFT and summation order than numpy's) to rel, the rest exactly."""
    assert set(a) == set(b), (set(a) ^ set(b))
    for k in a:
        if k in indices.WORKER_KEYS or k == "x_rms_se_rel":
            assert a[k] == pytest.approx(b[k], rel=rel, abs=0), (k, a[k], b[k])
        elif k != "wall_s":
            assert a[k] == b[k], (k, a[k], b[k])


def _batch(worker, model, plist):
    items = [{"model": model, "sets": binaries.set_args(dict(SHORT, **p))} for p in plist]
    return worker.request_batch(items, rundata.COLUMNS)


def _alone(model, p):
    return fastpath.run_columns(model, dict(SHORT, **p), series=rundata.COLUMNS)


@pytest.mark.parametrize("lanes", ["default", "sse2"])
@pytest.mark.parametrize("model", sorted(POINTS))
def test_lanes_bit_identical_to_each_run_alone(rig_emu, monkeypatch, model, lanes):
    if lanes != "default":
        monkeypatch.setenv("SATMD_EMU_LANES", lanes)
    w = fastpath.Worker(rig_emu)
    try:
        got = _batch(w, model, POINTS[model])
    finally:
        w.close()
    for i, (p, (meta, cols)) in enumerate(zip(POINTS[model], got)):
        # 4 lanes at a time: a fifth point of a shape runs alone
        if i < 4:
            assert meta["lanes"] in (("avx2", "sse2") if lanes == "default" else (lanes,))
        else:
            assert meta["lanes"] == "scalar"
        meta1, cols1 = _alone(model, p)
        assert meta1["lanes"] == "scalar"
        for name in rundata.COLUMNS:
            assert np.array_equal(cols[name], cols1[name]), (model, p, name)
        assert meta["counters"] == meta1["counters"] and meta["params"] == meta1["params"]
        assert meta["sim_s"] == meta1["sim_s"] == 10.0


# lanes whose ADCs clip, read a dead channel, or do not quantise, side by side (the lanes'
# ADC conversion is per lane: sim_batch_impl.hpp LaneAdc)
SENSOR_EDGES = [{"sim.seed": 1, "sensors.accel_range_mps2": 0.3, "sensors.lvdt_table_range_m": 2e-5},
                {"sim.seed": 2, "sensors.accel_dead": "aux", "sensors.accel_dead_at_s": 4,
                 "sensors.accel_dead_reads": "nan"},
                {"sim.seed": 3, "sensors.adc_bits": 0},
                {"sim.seed": 4, "sensors.adc_bits": 8, "sensors.accel_dead": "table",
                 "sensors.accel_dead_at_s": 2}]


@pytest.mark.parametrize("lanes", ["default", "sse2"])
def test_lanes_with_clipped_dead_and_unquantised_sensors_equal_each_run_alone(rig_emu, monkeypatch, lanes):
    if lanes != "default":
        monkeypatch.setenv("SATMD_EMU_LANES", lanes)
    w = fastpath.Worker(rig_emu)
    try:
        got = _batch(w, "fw-auto", SENSOR_EDGES)
    finally:
        w.close()
    clipped = dead = 0
    for p, (meta, cols) in zip(SENSOR_EDGES, got):
        assert meta["lanes"] != "scalar"
        meta1, cols1 = _alone("fw-auto", p)
        for name in rundata.COLUMNS:
            assert np.array_equal(cols[name], cols1[name]), (p, name)
        assert meta["counters"] == meta1["counters"]
        clipped += meta["counters"]["adc_clipped"] > 0
        dead += meta["counters"]["accel_dead"] > 0
    assert clipped == 1 and dead == 2  # the cases are there


def test_lanes_of_sines_with_another_second_tone_equal_each_run_alone(rig_emu):
    """Sines that differ only in the second tone are different forces: no lane takes
    another's grid (sim_batch_impl.hpp same_grid compared only the first tone)."""
    base = {"excitation.kind": "sine", "excitation.freq_hz": 23, "excitation.freq2_hz": 30,
            "excitation.duration_s": 5}
    plist = [dict(base, **{"excitation.amplitude2_n": a}) for a in (0, 50, 50, 0)]
    plist[2]["excitation.freq2_hz"] = 40
    w = fastpath.Worker(rig_emu)
    try:
        got = w.request_batch([{"model": "fw-davbg", "sets": binaries.set_args(p)} for p in plist],
                              rundata.COLUMNS)
    finally:
        w.close()
    for p, (meta, cols) in zip(plist, got):
        assert meta["lanes"] != "scalar"
        _, cols1 = fastpath.run_columns("fw-davbg", p, series=rundata.COLUMNS)
        for name in rundata.COLUMNS:
            assert np.array_equal(cols[name], cols1[name]), (p, name)


def test_mixed_batch_each_shape_in_its_lanes(rig_emu):
    """Models of different shapes in one batch: each answer is its run alone's."""
    items = [("fw-davbg", {"tmd.beta": 0.85}), ("ref-op", {}), ("fw-davbg", {"tmd.beta": 0.9}),
             ("ref-dbg", {}), ("nope", {}), ("fw-davbg", {"tmd.beta": 3.0})]
    got = fastpath.worker().request_batch(
        [{"model": m, "sets": binaries.set_args(dict(SHORT, **p))} for m, p in items],
        rundata.COLUMNS)
    assert "unknown model" in str(got[4]) and "out of range [0.5, 1.5]" in str(got[5])
    for (m, p), r in list(zip(items, got))[:4]:
        meta, cols = r
        _, cols1 = _alone(m, p)
        assert all(np.array_equal(cols[c], cols1[c]) for c in rundata.COLUMNS), m
    assert got[0][0]["lanes"] != "scalar" and got[1][0]["lanes"] == "scalar"


def test_a_diverging_lane_fails_alone(rig_emu):
    """ref-isa at zeta_on 100 and 2 kHz diverges; its neighbours in the lanes do not."""
    base = {"sim.rate_hz": 2000, "sim.analysis_rate_hz": 2000, "excitation.duration_s": 5}
    plist = [{"damper.zeta_on": 2}, {"damper.zeta_on": 100}, {"damper.zeta_on": 1}]
    got = fastpath.worker().request_batch(
        [{"model": "ref-isa", "sets": binaries.set_args(dict(base, **p))} for p in plist],
        rundata.COLUMNS)
    with pytest.raises(fastpath.FastpathError) as alone:
        fastpath.run_columns("ref-isa", dict(base, **plist[1]))
    assert isinstance(got[1], fastpath.FastpathError) and str(got[1]) == str(alone.value)
    assert "diverged at t = " in str(got[1])
    for i in (0, 2):
        _, cols1 = fastpath.run_columns("ref-isa", dict(base, **plist[i]), series=rundata.COLUMNS)
        assert all(np.array_equal(got[i][1][c], cols1[c]) for c in rundata.COLUMNS)


def test_evaluate_batch_equals_single_run_path(rig_emu):
    plist = POINTS["fw-davbg"][:4]
    fast = fastpath.evaluate_batch("fw-davbg", [dict(SHORT, **p) for p in plist])
    for p, d in zip(plist, fast):
        single = fastpath.evaluate_indices_single("fw-davbg", dict(SHORT, **p))
        same(d, single)
    # with the series: the same indices (the worker's), the series bit for bit
    series = fastpath.evaluate_batch("fw-davbg", [dict(SHORT, **p) for p in plist], want_series=True)
    for p, d, ds in zip(plist, fast, series):
        single = fastpath.evaluate_indices_single("fw-davbg", dict(SHORT, **p), want_series=True)
        assert {k: v for k, v in ds.items() if k not in ("wall_s", "series")} == \
            {k: v for k, v in d.items() if k != "wall_s"}
        assert all(np.array_equal(ds["series"][c], single["series"][c]) for c in rundata.COLUMNS)


ANALYSED = [("fw-davbg", {"tmd.beta": 0.87, "controller.w_per_s": 15}),
            ("fw-davbg", {"tmd.beta": 0.95, "controller.w_per_s": 115}),
            ("fw-auto", {"sim.seed": 2}), ("ref-dbg", {"damper.f_max": 30.0}),
            ("ref-isa", {}), ("fw-passive", {"sim.seed": 3}),
            ("fw-davbg", {"primary.detune": 0.05, "excitation.f_start": 5})]


@pytest.mark.parametrize("model,p", ANALYSED)
def test_worker_analysis_equals_numpy_on_the_same_run(rig_emu, model, p):
    """rig-emu serve's own analysis of a chirp (satmd_emu/sweep_indices.hpp) against
    indices.summarise on the series of the same run: every figure to 1e-12 relative, and no
    series sent."""
    w = fastpath.worker()
    sets = binaries.set_args(dict({"excitation.duration_s": 20}, **p))
    meta, cols = w.request(model, sets, rundata.COLUMNS)
    meta_a, cols_a = w.request(model, sets, rundata.COLUMNS, analysis=True)
    assert cols_a == {} and indices.worker_analysed(meta_a)
    assert meta_a["analysis"]["n_segments"] == 1 + (40000 - 8192) // 2048
    ref = indices.summarise(cols, meta)
    got = indices.summarise_worker(meta_a)
    same(got, ref)
    assert set(indices.WORKER_KEYS) <= set(got) and got["I1"] > 1.0


def test_worker_analysis_of_a_batch_equals_each_run_alone_exactly(rig_emu):
    """The worker analyses a force it has seen once (the sweeps of a batch share their
    excitation; sweep_indices.cpp keeps its spectra): every figure of every run of a batch,
    the same force or not, the same band bins or not, is bit for bit the one of that run
    analysed alone in a fresh worker."""
    base = {"excitation.duration_s": 20}
    plist = [{"controller.w_per_s": 0}, {"controller.w_per_s": 115}, {"tmd.beta": 0.9},
             {"primary.detune": 0.05}, {"excitation.amplitude_n": 30.0}, {"controller.w_per_s": 60},
             {"tmd.beta": 0.9}]
    items = [{"model": "fw-davbg", "sets": binaries.set_args(dict(base, **p))} for p in plist]
    w = fastpath.Worker()
    try:
        batch = [m["analysis"] for m, _ in w.request_batch(items, (), analysis=True)]
        again = [m["analysis"] for m, _ in w.request_batch(items[::-1], (), analysis=True)][::-1]
    finally:
        w.close()
    for it, a, b in zip(items, batch, again):
        alone = fastpath.Worker()
        try:
            ref = alone.request("fw-davbg", it["sets"], (), analysis=True)[0]["analysis"]
        finally:
            alone.close()
        assert "I1" in ref and a == ref and b == ref, (it["sets"], a, ref)


def test_worker_analysis_falls_back_to_the_series(rig_emu):
    """Where the worker does not analyse (a sine, a run shorter than a segment) it says why
    and sends the series: the same dict, or the same error, as the single-run path."""
    w = fastpath.worker()
    sine = {"excitation.kind": "sine", "excitation.freq_hz": 23, "excitation.duration_s": 20}
    meta, cols = w.request("fw-davbg", binaries.set_args(sine), fastpath.NEEDED, analysis=True)
    assert meta["analysis"] == {"why": "not a chirp"} and set(cols) == set(fastpath.NEEDED)
    d = fastpath.evaluate_batch("fw-davbg", [sine])[0]
    same(d, fastpath.evaluate_indices_single("fw-davbg", sine), rel=0)
    assert "indices_reason" in d and "I1" not in d
    short = {"excitation.duration_s": 3}  # 6000 rows < 8192
    meta, cols = w.request("ref-dbg", binaries.set_args(short), fastpath.NEEDED, analysis=True)
    assert meta["analysis"] == {"why": "series shorter than a segment"} and len(cols["x_m"]) == 6000
    got = fastpath.evaluate_batch("ref-dbg", [short])[0]
    with pytest.raises(frm.AnalysisError) as single:
        fastpath.evaluate_indices_single("ref-dbg", short)
    assert isinstance(got, frm.AnalysisError) and str(got) == str(single.value)


RANDOM = {"excitation.kind": "random", "excitation.duration_s": 40, "excitation.rms_n": 113.1}
OTHER_KINDS = [
    ("fw-davbg", dict(RANDOM, **{"excitation.band_lo_hz": 11, "excitation.band_hi_hz": 35})),
    # a band narrower than the index band: no I1/I2, indices_reason (excited.judge)
    ("fw-auto", dict(RANDOM, **{"excitation.band_lo_hz": 20, "excitation.band_hi_hz": 26,
                                "sim.seed": 3})),
    ("ref-op", dict(RANDOM, **{"excitation.band_lo_hz": 5, "excitation.band_hi_hz": 50,
                               "excitation.ramp_s": 12, "excitation.duration_s": 30})),
    ("fw-davbg", {"excitation.kind": "unbalance", "excitation.speed_profile": "up",
                  "excitation.duration_s": 40}),
    ("ref-isa", {"excitation.kind": "unbalance", "excitation.speed_profile": "down",
                 "excitation.duration_s": 40}),
]


@pytest.mark.parametrize("model,p", OTHER_KINDS)
def test_worker_analysis_of_a_random_force_and_a_run_up_equals_the_single_run_path(rig_emu, model, p):
    """"analysis": "all-kinds" (what evaluate_batch asks without the series): a random force
    (its figures over the steady part, x_rms_se_rel, I1/I2 only where its band covers the
    index band) and an unbalance's run-up or run-down are analysed in the worker, no series
    sent, and give the single-run path's dict: the same keys in the same order, the figures
    to 1e-12 relative, the rest exactly."""
    meta, cols = fastpath.worker().request(model, binaries.set_args(p), fastpath.NEEDED,
                                           analysis="all-kinds")
    assert cols == {} and meta["analysis"]["kind"] == p["excitation.kind"], meta.get("analysis")
    got = fastpath.evaluate_batch(model, [p])[0]
    ref = fastpath.evaluate_indices_single(model, p)
    assert list(got) == list(ref)
    same(got, ref)
    if p["excitation.kind"] == "random":
        assert ref["steady_from_s"] > 0 and ref["x_rms_se_rel"] > 0
        assert ("I1" in ref) == (p["excitation.band_hi_hz"] - p["excitation.band_lo_hz"] > 20), ref


def test_worker_analysis_of_every_kind_falls_back_for_a_sine(rig_emu):
    """"all-kinds" still leaves a tone to the series (no FRM: the steady RMS in Python)."""
    sine = {"excitation.kind": "sine", "excitation.freq_hz": 23, "excitation.duration_s": 20}
    meta, cols = fastpath.worker().request("fw-davbg", binaries.set_args(sine), fastpath.NEEDED,
                                           analysis="all-kinds")
    assert meta["analysis"] == {"why": "not a chirp, a random force or an unbalance run-up or "
                                       "run-down"} and set(cols) == set(fastpath.NEEDED)


def test_batch_writes_the_files_of_rig_emu_run(rig_emu, tmp_path):
    sets = binaries.set_args(SHORT)
    subprocess.run([rig_emu, "run", "--model", "fw-davbg", *[a for s in sets for a in ("--set", s)],
                    "--out", str(tmp_path / "a"), "--quiet"], check=True, capture_output=True)
    got = fastpath.worker().request_batch(
        [{"model": "fw-davbg", "sets": sets, "out": str(tmp_path / "b")},
         {"model": "fw-davbg", "sets": sets + ["tmd.beta=0.9"], "out": str(tmp_path / "c")}])
    assert (tmp_path / "a.npy").read_bytes() == (tmp_path / "b.npy").read_bytes()
    ja, jb = (json.loads((tmp_path / f).read_text()) for f in ("a.json", "b.json"))
    for j in (ja, jb):
        for k in ("wall_s", "cpu_s", "steps_per_s", "npy"):
            j.pop(k)
    assert ja == jb and got[0][0]["npy"] == str(tmp_path / "b.npy")


def test_sweep_equals_single_run_path(rig_emu):
    values = ["0", "15", "60", "115", "30"]
    p = run_satmd("sweep", "controller.w_per_s", *values, "--model", "fw-davbg", "--json",
                  "--set", "excitation.duration_s=10")
    assert p.returncode == 0, p.stderr
    rows = last_json(p.stdout)["rows"]
    assert [r["value"] for r in rows] == values
    for r in rows:
        single = fastpath.evaluate_indices_single(
            "fw-davbg", {"excitation.duration_s": 10, "controller.w_per_s": float(r["value"])})
        for k in ("I1", "I2", "r_peak"):  # the worker's own analysis: to 1e-12
            assert r[k] == pytest.approx(single[k], rel=1e-12, abs=0), (k, r, single)


def test_sweep_bad_value_is_its_row(rig_emu):
    p = run_satmd("sweep", "tmd.beta", "0.9", "3", "--model", "fw-davbg",
                  "--set", "excitation.duration_s=10")
    assert p.returncode == 1
    assert "FAILED: rig-emu: error: --set tmd.beta=3: out of range [0.5, 1.5]" in p.stdout


def test_eval_on_worker_equals_keep_files(rig_emu, tmp_path):
    """eval --keep DIR writes the run's files from the worker; the JSON equals eval's."""
    a = run_satmd("eval", "--model", "ref-dbg", "--json", "--set", "excitation.duration_s=10")
    b = run_satmd("eval", "--model", "ref-dbg", "--json", "--set", "excitation.duration_s=10",
                  "--keep", str(tmp_path))
    assert a.returncode == b.returncode == 0, a.stderr + b.stderr
    da, db = last_json(a.stdout), last_json(b.stdout)
    assert (da["I1"], da["I2"], da["x_rms_m"]) == (db["I1"], db["I2"], db["x_rms_m"])
    run = rundata.load_npy_pair(str(tmp_path / "ref-dbg"))
    assert db["source"] == str(tmp_path / "ref-dbg.npy") and run.n == 20000


def test_chunks_fill_lanes_and_jobs():
    assert multirun.chunks(16, 2) == [(0, 4), (4, 8), (8, 12), (12, 16)]
    assert multirun.chunks(7, 2) == [(0, 4), (4, 7)]
    assert multirun.chunks(3, 2) == [(0, 2), (2, 3)]
    assert multirun.chunks(1, 2) == [(0, 1)] and multirun.chunks(0, 2) == []


def _one_by_one(model, params):
    """api.evaluate_point without its .batch: the study runs it one point per task."""
    from satmd_tools import api
    return api.evaluate_point(model, params)


def test_study_in_lanes_equals_one_point_at_a_time(rig_emu, tmp_path):
    from satmd_tools import api
    from satmd_tools.study import run_study
    spec = {"study": {"name": "lanes", "model": "fw-davbg", "kind": "grid"},
            "set": {"excitation.duration_s": 10},
            "grid": {"tmd.beta": [0.84, 0.87, 0.9], "controller.w_per_s": [0, 60]}}
    a = run_study(spec, "serial", str(tmp_path / "a"), progress=False, evaluate=api.evaluate_point)
    b = run_study(spec, "serial", str(tmp_path / "b"), progress=False, evaluate=_one_by_one)
    drop = ["wall_s", "total_wall_s"]
    assert len(a) == 6 and a["error"].isna().all()
    assert a.drop(columns=drop).equals(b.drop(columns=drop))


def test_a_damper_without_a_lane_form_runs_alone_and_right(rig_emu):
    """The MR damper (Bouc-Wen) has no lane form: a batch of MR runs and a batch mixing the
    new excitation kinds (unbalance, two tones) and a dead channel are each their run alone,
    bit for bit (the lanes must not integrate an MR run as if it had no damper)."""
    cases = {
        "mr-davbg": [{"controller.w_per_s": w} for w in (300, 470, 600)],
        "fw-davbg": [{"excitation.kind": "unbalance", "excitation.speed_profile": "down"},
                     {"excitation.kind": "sine", "excitation.freq_hz": 20.0,
                      "excitation.freq2_hz": 26.0, "excitation.amplitude2_n": 80.0},
                     {"sensors.accel_dead": "table", "sensors.accel_dead_at_s": 2.0,
                      "sensors.accel_dead_reads": "zero"}],
    }
    w = fastpath.Worker(rig_emu)
    try:
        for model, plist in cases.items():
            got = _batch(w, model, plist)
            for p, (meta, cols) in zip(plist, got):
                if model == "mr-davbg":
                    assert meta["lanes"] == "scalar", p
                meta1, cols1 = _alone(model, p)
                for name in rundata.COLUMNS:
                    assert np.array_equal(cols[name], cols1[name]), (model, p, name)
                assert meta["counters"] == meta1["counters"], (model, p)
    finally:
        w.close()
