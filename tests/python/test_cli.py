"""./satmd from the outside: bad input gives one clear line and exit 2; good input gives
the documented output. Sweeps here are short (excitation.duration_s 20-40 s) to stay fast."""

import json
import os

import numpy as np
import pytest

from satmd_tools.analysis import reference

from conftest import last_json, run_satmd
from test_frm import FN_HZ, M_KG, sdof_sweep

SHORT = ["--set", "excitation.duration_s=30"]


def one_error_line(p, *needles):
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, p.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


# ---- bad input relayed from rig-emu ----

def test_eval_unknown_key(rig_emu):
    one_error_line(run_satmd("eval", "--set", "primary.massx=950"), "primary.massx")


def test_eval_bad_model(rig_emu):
    line = one_error_line(run_satmd("eval", "--model", "ref-nope"), "ref-nope")
    assert "ref-dbg" in line  # names the allowed models


def test_eval_out_of_range(rig_emu):
    one_error_line(run_satmd("eval", "--model", "ref-dbg", "--set", "primary.zeta=5"),
                   "primary.zeta", "5", "[0, 1]")


def test_eval_nan_value(rig_emu):
    one_error_line(run_satmd("eval", "--set", "damper.f_max=nan"), "damper.f_max", "nan")


def test_eval_bad_config_content(rig_emu, tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[primary]\nmass = -3.0\n")
    one_error_line(run_satmd("eval", "--model", "ref-dbg", "--config", str(cfg)),
                   "primary.mass", "-3")


# ---- bad input caught by satmd itself ----

def test_eval_missing_config_file(tmp_path):
    missing = str(tmp_path / "nope.toml")
    one_error_line(run_satmd("eval", "--config", missing), missing, "no such file")


def test_eval_malformed_set():
    one_error_line(run_satmd("eval", "--set", "controller.w_per_s"), "controller.w_per_s", "KEY=VALUE")


def test_eval_bad_band():
    one_error_line(run_satmd("eval", "--band", "1.4", "0.6"), "--band 1.4 0.6")


def test_unknown_subcommand_and_option():
    one_error_line(run_satmd("evaluate"), "evaluate")
    one_error_line(run_satmd("eval", "--modle", "x"), "--modle")


def test_analyze_missing_file(tmp_path):
    missing = str(tmp_path / "run.npy")
    one_error_line(run_satmd("analyze", missing), missing)


def test_analyze_malformed_npy(tmp_path):
    np.save(tmp_path / "run.npy", np.zeros((100, 3)))
    (tmp_path / "run.json").write_text(json.dumps({"model": "x", "params": {"primary.freq_hz": 23}}))
    one_error_line(run_satmd("analyze", str(tmp_path / "run.npy")), "shape (100, 3)")


# ---- good input ----

def _synthetic_pair(tmp_path, zeta=0.05):
    f, x, k = sdof_sweep(zeta)
    n = f.size
    arr = np.zeros((n, 8))
    arr[:, 0] = np.arange(n) / 2000.0
    arr[:, 1] = f
    arr[:, 2] = x
    np.save(tmp_path / "sdof.npy", arr)
    meta = {"model": "sdof", "params": {"primary.mass": M_KG, "primary.freq_hz": FN_HZ},
            "k_Npm": k, "analysis_rate_hz": 2000.0}
    (tmp_path / "sdof.json").write_text(json.dumps(meta))
    return str(tmp_path / "sdof")


def test_analyze_npy_pair_json_and_plot(tmp_path):
    prefix = _synthetic_pair(tmp_path)
    p = run_satmd("analyze", prefix + ".npy", "--json")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    assert d["model"] == "sdof"
    assert d["I1"] == pytest.approx(10.0, rel=0.02)
    assert d["I2"] == pytest.approx(3.03, rel=0.01)
    assert d["analysis_rate_hz"] == 2000.0
    assert d["thesis"] is None
    png = d["plot"]
    assert os.path.getsize(png) > 10_000 and open(png, "rb").read(4) == b"\x89PNG"


def test_analyze_rig_band_and_rate(tmp_path):
    prefix = _synthetic_pair(tmp_path)
    p = run_satmd("analyze", prefix + ".json", "--json", "--band", "0.6", "1.4",
                  "--analysis-rate", "1000", "--plot", "none")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    assert d["band"] == [0.6, 1.4] and d["analysis_rate_hz"] == 1000.0
    assert "plot" not in d


def test_params_and_models_listing(rig_emu):
    p = run_satmd("params", "--json")
    assert p.returncode == 0, p.stderr
    keys = json.dumps(json.loads(p.stdout))
    for k in ("primary.mass", "tmd.beta", "damper.f_max", "controller.w_per_s", "excitation.duration_s"):
        assert k in keys
    p = run_satmd("models", "--json")
    assert p.returncode == 0, p.stderr
    names = json.dumps(json.loads(p.stdout))
    for m in ("ref-op", "ref-isa", "ref-dbg", "ref-vbg", "davbg", "fw-davbg"):
        assert f'"{m}"' in names


def test_eval_human_and_json(rig_emu):
    p = run_satmd("eval", "--model", "ref-dbg", *SHORT)
    assert p.returncode == 0, p.stderr
    assert "I1" in p.stdout and "I2" in p.stdout and "thesis" in p.stdout
    p = run_satmd("eval", "--model", "ref-dbg", *SHORT, "--json")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    assert d["model"] == "ref-dbg"
    ref = reference.THESIS["ref-dbg"]
    assert d["thesis"] == {"I1": ref.I1, "I2": ref.I2}
    assert d["analysis_rate_hz"] == 2000.0
    assert d["params"]["excitation.duration_s"] == 30
    for k in ("I1", "I2", "wall_s", "total_wall_s", "deviation_pct"):
        assert k in d
    assert 1.0 < d["I1"] < 20.0 and 0.5 < d["I2"] < 5.0


def test_eval_default_model_is_fw_davbg(rig_emu):
    p = run_satmd("eval", *SHORT, "--json")
    assert p.returncode == 0, p.stderr
    assert last_json(p.stdout)["model"] == "fw-davbg"


def test_run_all_short(rig_emu, tmp_path):
    out = tmp_path / "out"
    p = run_satmd("run-all", "--out", str(out), "--models", "ref-op", "ref-dbg", "fw-davbg",
                  *SHORT)
    assert p.returncode == 0, p.stdout + p.stderr
    for m in ("ref-op", "ref-dbg", "fw-davbg"):
        assert m in p.stdout
        assert (out / f"{m}.npy").exists()
    assert "thesis ordering of I1" in p.stdout
    assert "fw-davbg vs ref-op" in p.stdout
    assert (out / "frm.png").stat().st_size > 10_000
    doc = json.loads((out / "indices.json").read_text())
    assert [d["model"] for d in doc["models"]] == ["ref-op", "ref-dbg", "fw-davbg"]


def test_run_all_bad_transport():
    one_error_line(run_satmd("run-all", "--out", "/tmp/x", "--transport", "carrier-pigeon"),
                   "carrier-pigeon")


def test_analyze_and_plot_several_runs(tmp_path):
    a = _synthetic_pair(tmp_path)
    sub = tmp_path / "b"
    sub.mkdir()
    b = _synthetic_pair(sub, zeta=0.1)
    p = run_satmd("analyze", a, b + ".json", "--json", "--plot", str(tmp_path / "ab.png"))
    assert p.returncode == 0, p.stderr
    runs = last_json(p.stdout)["runs"]
    assert [round(d["I1"]) for d in runs] == [10, 5]       # 1/(2 zeta): 10 and 5
    assert (tmp_path / "ab.png").stat().st_size > 10_000
    p = run_satmd("plot", a, b, "--out", str(tmp_path / "p.png"))
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "p.png").stat().st_size > 10_000


def test_sweep_values_and_errors(rig_emu):
    p = run_satmd("sweep", "controller.w_per_s", "0", "115", "--model", "fw-davbg", *SHORT, "--json")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    assert [r["value"] for r in d["rows"]] == ["0", "115"]
    assert d["best_I1"]["I1"] == min(r["I1"] for r in d["rows"])
    one_error_line(run_satmd("sweep", "controller.wx", "1", "2", *SHORT), "controller.wx")
    one_error_line(run_satmd("sweep", "controller.w_per_s=3", "1"), "must be a key")


def test_old_controller_key_is_an_alias(rig_emu):
    # scripts written against the old emulator names keep working: same run, same indices
    got = []
    for key in ("controller.w", "controller.w_per_s"):
        p = run_satmd("eval", "--model", "fw-davbg", *SHORT, "--set", f"{key}=60", "--json")
        assert p.returncode == 0, p.stderr
        got.append(last_json(p.stdout))
    assert (got[0]["I1"], got[0]["I2"]) == (got[1]["I1"], got[1]["I2"])
    assert got[0]["params"]["controller.w_per_s"] == 60
