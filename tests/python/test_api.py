"""satmd_tools.api: evaluate_point gives what `./satmd eval --json` prints (I1, I2, r_peak to
1e-12 relative: rig-emu serve analyses a chirp itself; the rest to the last digit); evaluate returns the series; keyword forms; bad input is a clear error.
Sweeps are short (excitation.duration_s 20 s, ~0.1 s each)."""

import math

import numpy as np
import pytest

from satmd_tools import api, study
from satmd_tools.analysis import frm, indices
from satmd_tools.binaries import EmuError

from conftest import last_json, run_satmd

SHORT = {"excitation.duration_s": 20.0}
NON_TIMING = ("I1", "I2", "r_peak", "x_rms_m", "x_peak_m", "a_rms_mps2", "a_peak_mps2",
              "sim_s", "damper_power_W", "on_fraction")


def test_evaluate_point_equals_satmd_eval(rig_emu):
    params = {**SHORT, "damper.f_max": 110.0, "tmd.beta": 0.95}
    p = run_satmd("eval", "--model", "ref-dbg", "--json",
                  *[a for k, v in params.items() for a in ("--set", f"{k}={v!r}")])
    assert p.returncode == 0, p.stderr
    want = last_json(p.stdout)
    got = api.evaluate_point("ref-dbg", params)
    for k in ("I1", "I2", "r_peak"):  # rig-emu serve's own analysis of a chirp: to 1e-12
        assert got[k] == pytest.approx(want[k], rel=1e-12, abs=0), k
    assert got["sim_s"] == 20.0
    for k in api.INDEX_KEYS:
        assert k in got and math.isfinite(got[k]), k
    # a real damper: ~0.5-10 for I1 at these settings, not the bare primary's 50
    assert 1.0 < got["I1"] < 20.0


def test_keyword_forms_agree(rig_emu):
    a = api.evaluate("fw-davbg", **{"tmd.beta": 0.88, "excitation.duration_s": 20})
    b = api.evaluate("fw-davbg", tmd__beta=0.88, excitation__duration_s=20)
    c = api.evaluate("fw-davbg", {"tmd.beta": 0.88}, excitation__duration_s=20)
    for r in (b, c):
        assert r.params == {"tmd.beta": 0.88, "excitation.duration_s": 20}
        for k in NON_TIMING:
            assert r.indices[k] == a.indices[k], k
    assert a.meta["params"]["tmd.beta"] == 0.88
    assert api.key_of("controller__w_per_s") == "controller.w_per_s"


def test_series_are_numpy_and_consistent(rig_emu):
    r = api.evaluate("ref-dbg", SHORT)
    t = r.series["t_s"]
    assert isinstance(t, np.ndarray) and t.dtype == np.float64
    n = len(t)
    assert n == 40000  # 20 s at the 2 kHz written rate
    for name in ("force_N", "x_m", "xd_mps", "xa_m", "xad_mps", "damper_force_N", "cmd_V",
                 "a_mps2"):
        assert len(r.series[name]) == n, name
    assert np.allclose(np.diff(t), 1 / 2000.0)
    assert r.indices["x_rms_m"] == pytest.approx(frm.rms(r.series["x_m"]), rel=1e-12)
    assert r.indices["x_peak_m"] == np.max(np.abs(r.series["x_m"]))
    # x'' from the equation of motion agrees with the derivative of the written x'
    g = np.gradient(r.series["xd_mps"], t)
    assert r.indices["a_rms_mps2"] == pytest.approx(frm.rms(g), rel=0.01)
    assert r["I1"] == r.indices["I1"]
    # and evaluate_point gives the same indices as evaluate (its analysis of a chirp is
    # rig-emu serve's own, satmd_emu/sweep_indices.hpp: those figures to 1e-12)
    d = api.evaluate_point("ref-dbg", SHORT)
    for k in NON_TIMING:
        if k in indices.WORKER_KEYS:
            assert d[k] == pytest.approx(r.indices[k], rel=1e-12, abs=0), k
        else:
            assert d[k] == r.indices[k], k


def test_bad_key_names_it(rig_emu):
    with pytest.raises(EmuError, match="tmd.betax"):
        api.evaluate_point("ref-dbg", {"tmd.betax": 0.9, **SHORT})


def test_out_of_range_names_value_and_range(rig_emu):
    with pytest.raises(EmuError, match=r"tmd.beta.*3.*\[0.5, 1.5\]"):
        api.evaluate_point("ref-dbg", {"tmd.beta": 3.0, **SHORT})


@pytest.mark.parametrize("value", [float("nan"), True, [1, 2], None])
def test_bad_value_type(value):
    with pytest.raises(ValueError, match="tmd.beta"):
        api.evaluate_point("ref-dbg", {"tmd.beta": value})


def test_positional_must_be_dict():
    with pytest.raises(TypeError, match="dict"):
        api.evaluate("ref-dbg", 0.9)


# ---- examples/thesis: one key each, around REF-DBG, the nominal value included ----

THESIS = {"max_friction": ("damper.f_max", 130), "min_friction": ("damper.f_min_rel", 0.05),
          "interface_stiffness": ("damper.sigma0", 6e5),
          "actuator_bandwidth": ("damper.bandwidth_hz", 115), "tmd_damping": ("tmd.zeta", 0.01),
          "off_tuning": ("tmd.beta", 0.965), "primary_damping": ("primary.zeta", 0.01)}


@pytest.mark.parametrize("name", sorted(THESIS))
def test_thesis_study_files(name):
    import os
    import tomllib
    path = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "thesis",
                        name + ".toml")
    with open(path, "rb") as fh:
        d = tomllib.load(fh)
    key, nominal = THESIS[name]
    assert d["study"]["model"] == "ref-dbg" and d["study"]["kind"] == "grid"
    assert list(d["grid"]) == [key]
    assert d["set"]["excitation.duration_s"] == 200  # the reference sweep
    values = d["grid"][key]["list"]
    assert nominal in values and values == sorted(values) and len(values) >= 8
    s = study.load(path)  # the study parser accepts it too
    assert s.varied == [key] and len(s.grid[key]) == len(values)
