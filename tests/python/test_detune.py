"""primary.detune: the structure's frequency moves to f0 (1 + d), the TMD stays, and the
indices are normalised with the detuned k and r = f / f0' (docs/physics.md, off-tuning)."""

import numpy as np
import pytest

from satmd_tools.run import fastpath
from satmd_tools.analysis import frm
import log_writer

F0_HZ = 23.0


def _peak_r(r, H):
    """The resonance in r, the largest bin refined by a parabola through log H."""
    i = int(np.argmax(H))
    y = np.log(H[i - 1:i + 2])
    return r[i] + 0.5 * (y[0] - y[2]) / (y[0] - 2 * y[1] + y[2]) * (r[1] - r[0])


@pytest.mark.parametrize("d", [-0.08, 0.04])
def test_measured_resonance_moves_to_detuned_frequency(rig_emu, d):
    res = fastpath.evaluate_indices("bare", {"primary.detune": d}, want_series=True)
    s = res["series"]
    meta, _ = fastpath.run_columns("bare", {"primary.detune": d, "excitation.duration_s": 0.01},
                                   series=())
    assert meta["f_primary_hz"] == pytest.approx(F0_HZ * (1 + d), rel=1e-12)
    # 1 kHz: 0.12 Hz bins, the bare primary's 0.46 Hz wide peak spans several
    a = frm.analyse(s["force_N"], s["x_m"], 2000.0, meta["k_Npm"], F0_HZ, analysis_rate_hz=1000)
    f_peak = _peak_r(a.r, a.H) * F0_HZ
    assert abs(f_peak / (F0_HZ * (1 + d)) - 1) < 0.005
    # the indices' own r is f / f0': the peak sits at r = 1 within a 2 kHz bin (1.1 %)
    assert abs(res["r_peak"] - 1) < 0.011


def test_tmd_holds_its_absolute_tuning(rig_emu):
    nom, _ = fastpath.run_columns("ref-op", {"excitation.duration_s": 0.01}, series=())
    det, _ = fastpath.run_columns("ref-op", {"excitation.duration_s": 0.01, "primary.detune": -0.08},
                                  series=())
    assert det["ka_Npm"] == nom["ka_Npm"] and det["ca_Nspm"] == nom["ca_Nspm"]
    assert det["k_Npm"] == pytest.approx(nom["k_Npm"] * 0.92 ** 2, rel=1e-12)


@pytest.mark.parametrize("d,want", [(-0.08, 4.13), (0.08, 4.85)])
def test_ideal_actuator_off_tuned_as_the_independent_model(rig_emu, d, want):
    """The ideal actuator's off-tuned I1 of docs/physics.md, controller notes, within 2 %."""
    got = fastpath.evaluate_indices("ref-isa", {"primary.detune": d, "sim.rate_hz": 10000})["I1"]
    assert got == pytest.approx(want, rel=0.02)


def test_lcm_log_of_a_detuned_run_normalises_with_the_detuned_structure(rig_emu, tmp_path):
    """A log carries the params and k'; the analysis reads f0' from primary.detune."""
    lcmlog = pytest.importorskip("satmd_tools.analysis.lcmlog")
    from satmd_tools.analysis import rundata
    sets = {"primary.detune": 0.04, "excitation.duration_s": 30}
    r = fastpath.evaluate_indices("ref-op", sets, want_series=True)
    meta, _ = fastpath.run_columns("ref-op", sets, series=())
    run = rundata.RunData("ref-op", r["series"], 2000.0, meta["k_Npm"], meta["f_primary_hz"],
                          {"params": meta["params"]}, "mem")
    log = str(tmp_path / "d.lcm")
    log_writer.write_run(log, run)
    back = lcmlog.load(log)
    assert back.f_primary_hz == pytest.approx(F0_HZ * 1.04, rel=1e-12)
    assert back.k_Npm == meta["k_Npm"]
