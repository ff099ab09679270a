"""The product model fw-auto (the automatic law, docs/physics.md) against its goals on the
reference sweep with realistic sensors: I1 <= 3.40 and I2 <= 2.10; the structure off-tuned by
+-4 % and +-8 % (the TMD held): worst I1 <= 4.85, the ideal semi-active actuator's own worst
case; a down-sweep within 5 % of the up-sweep; on a random force less motion than the fixed-w
fw-davbg; and the law's counters in the run's JSON. Where its assumptions fail (issue 19): a
rotating unbalance (force ~ f^2) spun down within 5 % of its run-up, the identification held
rather than locked; accelerometer offsets of +-0.5 m/s^2 (1 % of full scale) and a drift
change I1 by < 2 % with the frequency estimator running (before: 0 estimates, I1 4.13)."""

import pytest

from satmd_tools.run import fastpath


@pytest.fixture(scope="module")
def nominal(rig_emu):
    return fastpath.evaluate_indices("fw-auto", {})


def test_reference_sweep_meets_the_goals(nominal):
    assert nominal["I1"] <= 3.40 and nominal["I2"] <= 2.10, nominal


@pytest.mark.parametrize("detune", [-0.08, -0.04, 0.04, 0.08])
def test_off_tuned_structure_stays_within_the_ideal_actuators_worst_case(rig_emu, detune):
    r = fastpath.evaluate_indices("fw-auto", {"primary.detune": detune})
    assert r["I1"] <= 4.85, (detune, r["I1"])


def test_down_sweep_within_5_percent_of_the_up_sweep(nominal):
    r = fastpath.evaluate_indices("fw-auto", {"excitation.f_start": 35, "excitation.f_stop": 11})
    assert r["I1"] == pytest.approx(nominal["I1"], rel=0.05)
    assert r["I2"] == pytest.approx(nominal["I2"], rel=0.05)


def test_random_force_less_motion_than_fixed_w(rig_emu):
    auto = fastpath.evaluate_indices("fw-auto", {"excitation.kind": "random"})
    fixed = fastpath.evaluate_indices("fw-davbg", {"excitation.kind": "random"})
    assert auto["x_rms_m"] < fixed["x_rms_m"] and auto["a_rms_mps2"] < fixed["a_rms_mps2"]


def test_counters_report_the_estimate_and_the_identification(rig_emu):
    meta, _ = fastpath.run_columns("fw-auto", {}, series=())
    c = meta["counters"]["controller"]
    assert c["auto_updates"] > 8000  # two estimates per period over the sweep
    assert c["adapt_updates"] > 0 and abs(c["auto_f_ref_hz"] / 23.0 - 1.0) < 0.02
    assert c["auto_invalid_steps"] < 0.05 * c["steps"]


def _counters(meta):
    return meta["counters"]["controller"]


def test_unbalance_spin_down_within_5_percent_of_the_run_up(rig_emu):
    runs = {}
    for profile in ("up", "down"):
        meta, cols = fastpath.run_columns("fw-auto", {"excitation.kind": "unbalance",
                                                      "excitation.speed_profile": profile})
        runs[profile] = (fastpath.summarise(cols, meta), _counters(meta))
    up, down = runs["up"][0]["I1"], runs["down"][0]["I1"]
    assert down == pytest.approx(up, rel=0.05), (up, down)
    for profile, (_, c) in runs.items():
        # the force's mean square changes through the ramp: fits held, not locked on a
        # wrong f_ref (before: 25.4 Hz on the spin-down, 10 % high, I1 7.8)
        assert c["adapt_nonstat"] > 0, (profile, c)
        assert abs(c["auto_f_ref_hz"] / 23.0 - 1.0) < 0.02, (profile, c)


# a fast drift (0.1 m/s^2 over 30 s, 83 times the preset's random-walk intensity
# sigma^2 / tau): the high-pass integrators pass it as a 16 um displacement wander near
# 2 Hz; before the law's signal was formed on the crossings' high-passed x: I1 +13 %
# (3.81), offset -0.5 with it +14 %, and 2.5 % for fixed-w fw-davbg
# an offset of 1 m/s^2 (2 % of full scale, twice the issue's): the sliding velocity's
# prediction took the raw a - aa (2b of offset) and added 2 b pred_s to it: I1 +20 %
# (4.03) before ar lost its slow mean
@pytest.mark.parametrize("sets", [{"sensors.accel_bias_mps2": 0.5},
                                  {"sensors.accel_bias_mps2": -0.5},
                                  {"sensors.accel_bias_mps2": 1.0},
                                  {"sensors.accel_drift_mps2": 0.1},
                                  {"sensors.accel_drift_mps2": 0.1, "sensors.accel_drift_tau_s": 30},
                                  {"sensors.accel_drift_mps2": 0.1, "sensors.accel_drift_tau_s": 30,
                                   "sensors.accel_bias_mps2": -0.5}],
                         ids=["offset+0.5", "offset-0.5", "offset+1.0", "drift0.1", "drift0.1-tau30s",
                              "offset-0.5-drift0.1-tau30s"])
def test_offsets_and_drift_change_I1_by_less_than_2_percent(nominal, sets):
    meta, cols = fastpath.run_columns("fw-auto", sets)
    r, c = fastpath.summarise(cols, meta), _counters(meta)
    assert r["I1"] == pytest.approx(nominal["I1"], rel=0.02), (sets, r["I1"])
    assert c["auto_updates"] > 8000, (sets, c)  # the estimator runs: two per period
