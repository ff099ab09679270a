"""Curves as data and figures for papers: examples/frm_curves.py gets two models' FRM as a
DataFrame and a PDF; EvalResult.frm / to_frame; `eval --frm` and `analyze --frm` write the
same curve; `plot --title --label --format`; one-line errors for a bad file type."""

import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from satmd_tools import api
from satmd_tools.analysis import curves, figures

from conftest import ROOT, last_json, run_satmd

SHORT = ["--set", "excitation.duration_s=20"]


def test_example_script_writes_two_curves_and_a_pdf(rig_emu, tmp_path):
    script = os.path.join(ROOT, "examples", "frm_curves.py")
    with open(script) as fh:
        assert len(fh.read().splitlines()) <= 10  # the issue: a ten-line script
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)  # the script finds the checkout's package by itself
    p = subprocess.run([sys.executable, script, str(tmp_path)], capture_output=True,
                       text=True, timeout=300, cwd=ROOT, env=env)
    assert p.returncode == 0, p.stderr
    df = pd.read_csv(tmp_path / "frm_curves.csv")
    assert list(df.columns) == list(curves.COLUMNS)
    assert df["model"].nunique() == 2
    assert len(df) == 2 * 4097  # every bin of the 8192-point estimate, per model
    band = df[df.r.between(0.5, 1.5)]
    # the curve's peak in the band is I1: ref-op's is the thesis's 7.15 within 2 %
    i1 = band.groupby("model").H.max()
    assert abs(i1["ref-op"] - 7.15) / 7.15 < 0.02
    assert i1["fw-davbg, β 0.87"] < i1["ref-op"]
    pdf = (tmp_path / "frm_curves.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and len(pdf) > 5000


def test_evalresult_frm_matches_the_indices(rig_emu):
    r = api.evaluate("ref-dbg", excitation__duration_s=20.0)
    c = r.frm
    assert c.r.shape == c.H.shape == c.f_hz.shape == c.coherence.shape
    inside = (c.r >= 0.5) & (c.r <= 1.5)
    assert c.H[inside].max() == r.indices["I1"]  # the same analysis, to the bit
    assert c.I2 == r.indices["I2"]
    np.testing.assert_allclose(c.f_hz, c.r * 23.0, rtol=1e-12)
    df = r.to_frame(band_only=True)
    assert df["r"].between(0.5, 1.5).all() and df.attrs["I1"] == r.indices["I1"]
    # a chirp's coherence is close to 1 near the resonance (a noiseless emulator)
    assert df.loc[df.H.idxmax(), "coherence"] > 0.95


def test_eval_frm_csv_equals_analyze_frm_parquet(rig_emu, tmp_path):
    csv, pq, keep = tmp_path / "e.csv", tmp_path / "a.parquet", tmp_path / "run"
    p = run_satmd("eval", "--model", "ref-op", *SHORT, "--keep", str(keep), "--frm", str(csv),
                  "--json")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    assert d["frm"] == str(csv)
    p = run_satmd("analyze", str(keep / "ref-op.npy"), "--plot", "none", "--frm", str(pq))
    assert p.returncode == 0, p.stderr
    a, b = curves.read(str(csv)), curves.read(str(pq))
    assert (a["H"].to_numpy() == b["H"].to_numpy()).all()
    band = a[a.r.between(0.5, 1.5)]
    assert band.H.max() == d["I1"]
    with open(csv) as fh:
        assert fh.readline().startswith("# model ref-op: I1 ")


def test_bad_frm_file_type_is_one_line(rig_emu, tmp_path):
    p = run_satmd("eval", "--model", "ref-op", *SHORT, "--frm", str(tmp_path / "x.txt"))
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [
        f"satmd: error: --frm '{tmp_path / 'x.txt'}': unknown file type '.txt'; "
        f"allowed: .csv, .parquet"]


def test_plot_title_labels_and_vector_format(rig_emu, tmp_path):
    keep = tmp_path / "run"
    for m in ("ref-op", "ref-isa"):
        assert run_satmd("eval", "--model", m, *SHORT, "--keep", str(keep)).returncode == 0
    svg = tmp_path / "cmp.svg"
    p = run_satmd("plot", str(keep / "ref-op.npy"), str(keep / "ref-isa.npy"), "--out",
                  str(svg), "--title", "Passive against ideal", "--label", "optimal passive",
                  "--label", "ideal semi-active")
    assert p.returncode == 0, p.stderr
    text = svg.read_text()
    assert "Passive against ideal" in text  # SVG keeps text as text (svg.fonttype none)
    assert "optimal passive: I1" in text and "ideal semi-active: I1" in text
    assert "frequency ratio r" in text
    p = run_satmd("plot", str(keep / "ref-op.npy"), "--out", str(tmp_path / "x.jpg"))
    assert p.returncode == 2 and "allowed: pdf, svg, png" in p.stderr
    p = run_satmd("plot", str(keep / "ref-op.npy"), "--out", str(tmp_path / "y.pdf"),
                  "--label", "a", "--label", "b")
    assert p.returncode == 2 and "at most one per run" in p.stderr


@pytest.mark.parametrize("key,want", [("tmd.beta", "β"), ("controller.w_per_s", "w [1/s]"),
                                      ("damper.f_max", "F_max [N]")])
def test_axis_labels_from_the_parameter_table(rig_emu, key, want):
    label = figures.param_label(key)
    assert label.endswith(want), label
    assert label != key
