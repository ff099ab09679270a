"""The integration step is converged where a user reads it: the indices of the full reference
sweep (200 s, 11 -> 35 Hz) at the default step (sim.rate_hz = 10 kHz) stay within 0.1 % of a
40 kHz reference, for the continuous thesis laws, the ideal actuator and the sampled firmware
(docs/physics.md, integration)."""

import pytest

from satmd_tools.run import fastpath

MODELS = ("ref-op", "ref-isa", "ref-dbg", "ref-vbg", "davbg", "fw-davbg", "ref-mr-dbg", "mr-davbg", "fw-mr-auto")


def test_default_step_is_10_khz(rig_emu):
    meta, _ = fastpath.run_columns("ref-dbg", {"excitation.duration_s": 0.01}, series=())
    assert meta["sim_rate_hz"] == 10000.0


@pytest.mark.parametrize("model", MODELS)
def test_indices_within_0p1_percent_of_40_khz(rig_emu, model):
    default = fastpath.evaluate_indices(model)
    fine = fastpath.evaluate_indices(model, {"sim.rate_hz": 40000})
    for key in ("I1", "I2"):
        rel = default[key] / fine[key] - 1.0
        assert abs(rel) < 1e-3, f"{model} {key}: {default[key]:.6g} at 10 kHz vs {fine[key]:.6g} at 40 kHz ({rel:+.3%})"
