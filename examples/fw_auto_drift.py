"""Accelerometer offset and drift beyond the suite: does fw-auto's I1 hold?

The suite (examples/suite/sensors.toml) has two drifts (0.05 m/s^2 over 100 s in the
tuning set, 0.1 m/s^2 over 30 s in the test set) and offsets of +-0.5 m/s^2 alone. This
probe runs the reference sweep (and a few other sweeps) under a grid of drift levels and
correlation times, offsets combined with a drift, and several seeds of the drift's
process, for fw-auto and fixed-w fw-davbg, and prints each I1 as the change against the
same model's sweep with the preset's sensors (+x.x %), with fw-auto's frequency-estimate
and identification update counts.

The figure that matters for the chain is the drift's random-walk intensity
sigma^2 / tau (sensors.accel_drift_mps2 = sigma, _tau_s = tau): the high-pass
integrators pass the drift's 1/f^2 spectrum as a displacement wander near their corner;
fw-auto's preset has 0.02 m/s^2 over 100 s (4e-6 (m/s^2)^2/s).

    PYTHONPATH=tools nice -n 10 .venv/bin/python examples/fw_auto_drift.py [--workers 2] [--quick]

(~90 runs, ~1 min on two workers.)
"""
import argparse
import itertools
from concurrent.futures import ProcessPoolExecutor

from satmd_tools.run import fastpath
from satmd_tools.analysis import indices

MODELS = ("fw-auto", "fw-davbg")
REF = {}  # the reference sweep: fw-auto's preset
CASES = {  # name -> (base condition, [(label, sensor keys)])
    "ref sweep": (REF, [
        (f"drift {sd} tau {tau:g} s", {"sensors.accel_drift_mps2": sd, "sensors.accel_drift_tau_s": tau})
        for sd, tau in itertools.product((0.05, 0.1, 0.2, 0.5), (3, 10, 30, 100, 300))] + [
        (f"offset {b:+g} + drift 0.1 tau 30 s", {"sensors.accel_bias_mps2": b,
                                                 "sensors.accel_drift_mps2": 0.1,
                                                 "sensors.accel_drift_tau_s": 30})
        for b in (0.5, -0.5)] + [
        (f"drift 0.1 tau 30 s seed {s}", {"sensors.accel_drift_mps2": 0.1,
                                          "sensors.accel_drift_tau_s": 30, "sim.seed": s})
        for s in (2, 3, 4, 5)] + [
        ("offset +1.0", {"sensors.accel_bias_mps2": 1.0}),
        ("offset -1.0 + drift 0.2 tau 10 s", {"sensors.accel_bias_mps2": -1.0,
                                              "sensors.accel_drift_mps2": 0.2,
                                              "sensors.accel_drift_tau_s": 10}),
        ("drift 0.1 tau 30 s + noise 0.02", {"sensors.accel_drift_mps2": 0.1,
                                             "sensors.accel_drift_tau_s": 30,
                                             "sensors.accel_noise_mps2": 0.02}),
    ]),
    "down sweep": ({"excitation.f_start": 35, "excitation.f_stop": 11}, [
        ("drift 0.1 tau 30 s", {"sensors.accel_drift_mps2": 0.1, "sensors.accel_drift_tau_s": 30}),
        ("drift 0.2 tau 10 s", {"sensors.accel_drift_mps2": 0.2, "sensors.accel_drift_tau_s": 10}),
        ("offset -0.5 + drift 0.1 tau 30 s", {"sensors.accel_bias_mps2": -0.5,
                                              "sensors.accel_drift_mps2": 0.1,
                                              "sensors.accel_drift_tau_s": 30})]),
    "detune +6 %": ({"primary.detune": 0.06}, [
        ("drift 0.1 tau 30 s", {"sensors.accel_drift_mps2": 0.1, "sensors.accel_drift_tau_s": 30}),
        ("offset +0.5 + drift 0.1 tau 30 s", {"sensors.accel_bias_mps2": 0.5,
                                              "sensors.accel_drift_mps2": 0.1,
                                              "sensors.accel_drift_tau_s": 30})]),
    "detune -6 %": ({"primary.detune": -0.06}, [
        ("drift 0.1 tau 30 s", {"sensors.accel_drift_mps2": 0.1, "sensors.accel_drift_tau_s": 30}),
        ("offset -0.5 + drift 0.1 tau 30 s", {"sensors.accel_bias_mps2": -0.5,
                                              "sensors.accel_drift_mps2": 0.1,
                                              "sensors.accel_drift_tau_s": 30})]),
    "80 N 400 s": ({"excitation.amplitude_n": 80, "excitation.duration_s": 400}, [
        ("drift 0.1 tau 30 s", {"sensors.accel_drift_mps2": 0.1, "sensors.accel_drift_tau_s": 30}),
        ("drift 0.2 tau 100 s", {"sensors.accel_drift_mps2": 0.2, "sensors.accel_drift_tau_s": 100})]),
}
QUICK = ("ref sweep",)


def one(item):
    model, params = item
    meta, cols = fastpath.run_columns(model, params)
    d = indices.summarise(cols, meta)
    c = meta["counters"].get("controller", {})
    return d["I1"], d["I2"], c.get("auto_updates"), c.get("adapt_updates")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="the reference sweep's rows only")
    args = ap.parse_args()
    cases = {k: v for k, v in CASES.items() if not args.quick or k in QUICK}
    items = []
    for name, (base, rows) in cases.items():
        for m in MODELS:
            items.append((m, dict(base)))
            items += [(m, dict(base, **keys)) for _, keys in rows]
    with ProcessPoolExecutor(args.workers) as ex:
        res = dict(zip([(m, tuple(sorted(p.items()))) for m, p in items], ex.map(one, items)))
    worst = 0.0
    for name, (base, rows) in cases.items():
        b = {m: res[(m, tuple(sorted(base.items())))] for m in MODELS}
        print(f"{name}: sensors of the preset: fw-auto I1 {b['fw-auto'][0]:.3f} I2 "
              f"{b['fw-auto'][1]:.3f}, fw-davbg I1 {b['fw-davbg'][0]:.3f}")
        for label, keys in rows:
            r = {m: res[(m, tuple(sorted(dict(base, **keys).items())))] for m in MODELS}
            da = 100 * (r["fw-auto"][0] / b["fw-auto"][0] - 1)
            dd = 100 * (r["fw-davbg"][0] / b["fw-davbg"][0] - 1)
            worst = max(worst, abs(da))
            print(f"  {label:38s} fw-auto I1 {r['fw-auto'][0]:.3f} ({da:+5.1f} %) I2 "
                  f"{r['fw-auto'][1]:.3f}  est. {r['fw-auto'][2]:6.0f} ident. {r['fw-auto'][3]:5.0f}"
                  f" | fw-davbg {r['fw-davbg'][0]:.3f} ({dd:+5.1f} %)"
                  f"  auto/davbg {r['fw-auto'][0] / r['fw-davbg'][0]:.3f}")
    print(f"largest |change| of fw-auto's I1: {worst:.1f} %")


if __name__ == "__main__":
    main()
