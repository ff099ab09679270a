"""Reproduction of the thesis's simulation results (docs/physics.md, reference results)
through the user-facing command `./satmd eval --model M --json`: full 200 s sweeps,
analysed at the emulator's default 2 kHz analysis rate, band 0.5 <= r <= 1.5.

The one check of the thesis table: the values come from satmd_tools.analysis.reference (the only
copy in code); rig-emu's own CTest suite does not repeat it."""

import pytest

from satmd_tools.analysis import reference

I2_TOL = 0.03   # relative
I1_TOL = 0.06


@pytest.mark.parametrize("model", reference.REFERENCE_MODELS)
def test_reference_model_reproduces_thesis(reference_results, model):
    d = reference_results[model]
    ref = reference.THESIS[model]
    assert d["analysis_rate_hz"] == 2000.0 and d["band"] == [0.5, 1.5]
    assert d["I2"] == pytest.approx(ref.I2, rel=I2_TOL), f"{model} I2 {d['I2']:.3f} vs {ref.I2}"
    assert d["I1"] == pytest.approx(ref.I1, rel=I1_TOL), f"{model} I1 {d['I1']:.3f} vs {ref.I1}"
    assert d["thesis"] == {"I1": ref.I1, "I2": ref.I2}


def test_thesis_ordering_of_I1(reference_results):
    # ref-isa < davbg < ref-dbg < ref-op < ref-vbg
    holds, got, want = reference.ordering_holds(reference_results, "I1")
    assert holds, f"measured {got}, thesis {want}"


def test_fw_davbg_beats_optimal_passive(reference_results):
    # clearly: by 20 % on I1 and 10 % on I2 (measured 4.24 / 2.558 against 7.26 / 3.196)
    fw, op = reference_results["fw-davbg"], reference_results["ref-op"]
    assert fw["I1"] < 0.8 * op["I1"], (fw["I1"], op["I1"])
    assert fw["I2"] < 0.9 * op["I2"], (fw["I2"], op["I2"])


def test_bare_primary(reference_results):
    # Analytic: I1 = 1/(2 zeta) = 50, I2 = 4.64. The 8192-point estimate at 2 kHz has
    # 0.24 Hz bins against a 0.46 Hz half-power bandwidth: the peak is smeared to ~39
    # (the same as the synthetic single-DOF case in test_frm.py); I2 is robust.
    d = reference_results["bare"]
    assert d["I2"] == pytest.approx(4.64, rel=0.03)
    assert 0.75 * 50 < d["I1"] < 0.85 * 50
