"""The persistent rig-emu serve worker (satmd_tools.run.fastpath): the same series bit for bit and
the same indices (to 1e-12 where the worker analysed a chirp itself, else bit for bit)
as the single-run path (rig-emu run into files + frm.analyse, and ./satmd eval --json), clear
errors for bad requests, and a worker that keeps serving after them or restarts when it dies."""

import json
import subprocess

import numpy as np
import pytest
from conftest import last_json, run_satmd

from satmd_tools import binaries
from satmd_tools.run import fastpath
from satmd_tools.analysis import rundata

KEYS = ("I1", "I2", "r_peak", "x_rms_m", "x_peak_m", "a_rms_mps2", "a_peak_mps2", "wall_s",
        "sim_s", "damper_power_W", "on_fraction")
CASES = [
    ("fw-davbg", {"excitation.duration_s": 20}),
    ("fw-davbg", {"excitation.duration_s": 20, "tmd.beta": 0.83, "controller.w_per_s": 60}),
    ("ref-dbg", {"excitation.duration_s": 20, "tmd.beta": 0.9, "damper.f_max": 30.0}),
    ("fw-passive", {"excitation.duration_s": 10, "sim.seed": 3}),
]


@pytest.mark.parametrize("model,params", CASES)
def test_fast_equals_single_run_bit_for_bit(rig_emu, model, params):
    """The series bit for bit; the indices the worker computed itself (a chirp) to 1e-12
    relative, every other figure exactly."""
    fast = fastpath.evaluate_indices(model, params, want_series=True)
    single = fastpath.evaluate_indices_single(model, params, want_series=True)
    assert set(fast) == set(single) >= set(KEYS)
    for k in fast:
        if k in fastpath.indices.WORKER_KEYS:
            assert fast[k] == pytest.approx(single[k], rel=1e-12, abs=0), (k, fast[k], single[k])
        elif k not in ("series", "wall_s"):
            assert fast[k] == single[k], (k, fast[k], single[k])  # exact, not approximate
    meta, _ = fastpath.run_columns(model, params, series=())
    for k, v in params.items():
        assert meta["params"][k] == v
    for name in rundata.COLUMNS:
        assert np.array_equal(fast["series"][name], single["series"][name]), name
    assert 1.0 < fast["I1"] < 100.0 and fast["I2"] > 0.1


def test_fast_equals_satmd_eval_full_sweep(rig_emu):
    """The default 200 s fw-davbg sweep with overrides, against the command line."""
    sets = {"tmd.beta": 0.8868421052631579, "controller.w_per_s": 115}
    p = run_satmd("eval", "--model", "fw-davbg", "--json",
                  *[a for k, v in sets.items() for a in ("--set", f"{k}={v}")])
    assert p.returncode == 0, p.stderr
    ev = last_json(p.stdout)
    fast = fastpath.evaluate_indices("fw-davbg", sets)  # analysed in the worker: to 1e-12
    for k in ("I1", "I2", "r_peak"):
        assert fast[k] == pytest.approx(ev[k], rel=1e-12, abs=0), (k, fast[k], ev[k])
    series = fastpath.evaluate_indices("fw-davbg", sets, want_series=True)  # the same
    assert (series["I1"], series["I2"], series["r_peak"]) == (fast["I1"], fast["I2"], fast["r_peak"])
    assert fast["sim_s"] == 200.0 and set(fastpath.NEEDED) <= set(rundata.COLUMNS)


def test_same_as_api_single_run_path(rig_emu):
    """The API's own single-run analysis (satmd_tools.api.indices_of), where present."""
    api = pytest.importorskip("satmd_tools.api")
    model, params = CASES[1]
    run = api._run(model, params, None)
    ref = api.indices_of(run)
    fast = fastpath.evaluate_indices(model, params)
    assert set(ref) <= set(fast)
    for k in ref:  # the worker's own analysis to 1e-12 (test_multirun), the rest exact
        if k in fastpath.indices.WORKER_KEYS:
            assert fast[k] == pytest.approx(ref[k], rel=1e-12, abs=0), (k, fast[k], ref[k])
        elif k != "wall_s":
            assert fast[k] == ref[k], (k, fast[k], ref[k])


def test_accel_is_the_equation_of_motion(rig_emu):
    """a_rms from the equation of motion agrees with d(x')/dt of the written velocity."""
    d = fastpath.evaluate_indices("ref-dbg", {"excitation.duration_s": 20}, want_series=True)
    meta, cols = fastpath.run_columns("ref-dbg", {"excitation.duration_s": 20},
                                      series=rundata.COLUMNS)
    acc = fastpath.primary_accel(cols, meta)
    num = np.gradient(cols["xd_mps"], 1.0 / meta["analysis_rate_hz"])
    assert abs(np.std(acc) / np.std(num) - 1.0) < 0.01
    assert d["a_rms_mps2"] > 0 and d["a_peak_mps2"] >= d["a_rms_mps2"]


def test_bad_key_and_value_clear_error_worker_keeps_serving(rig_emu):
    w = fastpath.worker()
    fastpath.evaluate_indices("ref-dbg", {"excitation.duration_s": 5})
    pid = w.proc.pid
    with pytest.raises(fastpath.FastpathError, match=r"tmd\.nope.*unknown key"):
        fastpath.evaluate_indices("ref-dbg", {"tmd.nope": 1})
    with pytest.raises(fastpath.FastpathError, match=r"tmd\.beta=3\.0: out of range \[0\.5, 1\.5\]"):
        fastpath.evaluate_indices("ref-dbg", {"tmd.beta": 3.0})
    with pytest.raises(fastpath.FastpathError, match=r"--model nope: unknown model"):
        fastpath.evaluate_indices("nope", {})
    with pytest.raises(binaries.SetValueError, match=r"tmd\.beta=True"):
        fastpath.evaluate_indices("ref-dbg", {"tmd.beta": True})
    d = fastpath.evaluate_indices("ref-dbg", {"excitation.duration_s": 5})
    assert w.proc.pid == pid and d["sim_s"] == 5.0


def test_dead_worker_is_restarted(rig_emu):
    w = fastpath.worker()
    fastpath.evaluate_indices("ref-dbg", {"excitation.duration_s": 5})
    starts = w.starts
    w.proc.kill()
    w.proc.wait()
    d = fastpath.evaluate_indices("ref-dbg", {"excitation.duration_s": 5})
    assert w.starts == starts + 1 and d["sim_s"] == 5.0


def test_serve_protocol_raw(rig_emu):
    """The wire format itself: header line, then 8 * rows bytes per requested series."""
    reqs = [{"id": "a", "model": "ref-dbg", "set": {"excitation.duration_s": "1"},
             "series": ["t_s", "x_m"]},
            {"id": "b", "model": "ref-dbg", "set": {"tmd.beta": "3"}},
            {"id": "c", "model": "ref-dbg", "series": ["nope"]}]
    p = subprocess.run([rig_emu, "serve"], input=b"".join(json.dumps(r).encode() + b"\n"
                                                         for r in reqs) + b"not json\n",
                       capture_output=True, timeout=60)
    assert p.returncode == 0
    out = p.stdout
    i = out.index(b"\n")
    head = json.loads(out[:i])
    assert head["ok"] and head["id"] == "a" and head["rows"] == 2000
    assert head["bytes"] == 2 * 2000 * 8 and head["series"] == ["t_s", "x_m"]
    t = np.frombuffer(out[i + 1:i + 1 + 16000], dtype="<f8")
    assert t[0] == 0.0 and abs(t[1] - 5e-4) < 1e-15
    rest = [json.loads(ln) for ln in out[i + 1 + head["bytes"]:].splitlines()]
    assert rest[0] == {"id": "b", "ok": False, "error": "--set tmd.beta=3: out of range [0.5, 1.5]"}
    assert rest[1]["id"] == "c" and "unknown column" in rest[1]["error"]
    assert rest[2]["ok"] is False and "not valid JSON" in rest[2]["error"]
