"""The satmd Python API in a few lines: one sweep with its time series, then a small study.

    .venv/bin/python examples/api_example.py          # from the repository root
    (or PYTHONPATH=tools python examples/api_example.py with another Python that has the
    requirements; scripts/bootstrap.sh installs the package into .venv)

Takes about 15 s on two cores (three 200 s sweeps, a Dask cluster start, six short sweeps).
"""

import os
import sys

try:
    from satmd_tools import api
except ImportError:  # not installed: use the checkout's copy
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
    from satmd_tools import api


def main():
    # One sweep of the firmware model. Keys are rig-emu keys (`./satmd params`); in keyword
    # form a double underscore stands for the dot: tmd__beta is tmd.beta.
    r = api.evaluate("fw-davbg", tmd__beta=0.87, controller__w_per_s=15)
    print(f"fw-davbg: I1 {r.indices['I1']:.3f}, I2 {r.indices['I2']:.3f}, "
          f"x RMS {r.indices['x_rms_m'] * 1e6:.1f} um, x'' RMS {r.indices['a_rms_mps2']:.3f} m/s^2")
    t, x = r.series["t_s"], r.series["x_m"]
    i = x.argmax()
    print(f"  {len(t)} samples at {1 / (t[1] - t[0]):g} Hz; largest x {x[i] * 1e6:.1f} um "
          f"at t = {t[i]:.1f} s")

    # Indices only (what a study evaluates per point), dotted keys in a dict.
    for beta in (0.85, 0.90):
        d = api.evaluate_point("fw-davbg", {"tmd.beta": beta})
        print(f"  tmd.beta {beta}: I1 {d['I1']:.3f}, I2 {d['I2']:.3f}")

    # A small grid as a study (the same dict a study TOML file holds), on the embedded
    # Dask cluster; the result is a pandas DataFrame, one row per run. The table is also
    # stored in out/study/api-example (a second run of this script reads it back).
    spec = {"study": {"name": "api example", "model": "fw-davbg", "kind": "grid"},
            "set": {"excitation.duration_s": 30},
            "grid": {"tmd.beta": {"list": [0.85, 0.87, 0.89]},
                     "controller.w_per_s": {"list": [10, 20]}}}
    try:
        df = api.study(spec, executor="dask", workers=2, out="out/study/api-example")
    except NotImplementedError as e:  # a checkout without the study runner
        print(f"study skipped: {e}")
        return
    best = df.loc[df["I1"].idxmin()]
    print(df[["tmd.beta", "controller.w_per_s", "I1", "I2"]].to_string(index=False))
    print(f"best I1 {best['I1']:.3f} at tmd.beta {best['tmd.beta']}, "
          f"w {best['controller.w_per_s']} (30 s sweeps: not the 200 s reference)")


if __name__ == "__main__":  # required: Dask's worker processes import this file again
    main()
