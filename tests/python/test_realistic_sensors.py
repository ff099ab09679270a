"""The product model fw-auto runs on realistic sensors (docs/physics.md, sensors), and its
indices do not hang on one noise realisation or on the exact offset."""

import pytest

from satmd_tools.run import fastpath


@pytest.fixture(scope="module")
def nominal(rig_emu):
    return fastpath.evaluate_indices("fw-auto", {})


def test_fw_auto_has_the_realistic_sensors_on(rig_emu):
    meta, _ = fastpath.run_columns("fw-auto", {"excitation.duration_s": 0.01}, series=())
    p = meta["params"]
    assert (p["sensors.accel_noise_mps2"], p["sensors.accel_bias_mps2"], p["sensors.accel_drift_mps2"],
            p["sensors.accel_hp_hz"]) == (0.005, 0.05, 0.02, 0.5)
    base, _ = fastpath.run_columns("fw-davbg", {"excitation.duration_s": 0.01}, series=())
    assert base["params"]["sensors.accel_noise_mps2"] == 0 and base["params"]["sensors.accel_hp_hz"] == 0


@pytest.mark.parametrize("seed", [2, 3, 4, 5])
def test_noise_seed_moves_I1_by_under_2_percent(nominal, seed):
    assert fastpath.evaluate_indices("fw-auto", {"sim.seed": seed})["I1"] == \
        pytest.approx(nominal["I1"], rel=0.02)


@pytest.mark.parametrize("bias", [0.025, 0.075])
def test_half_or_one_and_a_half_the_offset_moves_I1_by_under_2_percent(nominal, bias):
    assert fastpath.evaluate_indices("fw-auto", {"sensors.accel_bias_mps2": bias})["I1"] == \
        pytest.approx(nominal["I1"], rel=0.02)
