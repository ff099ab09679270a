"""Random force: can any law of fw-auto's family beat fixed-w fw-davbg by 5 % in x RMS?

A study over the DaVBG family's phase on the random-force scenarios of the suite
(examples/suite/random.toml): fw-auto's hardware and sensors with
  * one fixed phase phi for every estimate (s = cos phi x' + sin phi 2 pi f x: the
    broadband phase forced, auto_spread_max tiny),
  * the scheduled step (the product's, never the broadband phase: auto_spread_max 1),
  * fixed w (law davbg, w_per_s = W),
and the same fixed-phase scan with the damper's force limit raised (damper.f_max x2, x4):
the friction damper is force-limited on random force when its best phase gains much
more from a larger F_max than from any choice of phase.
Each figure: x RMS over the steady part (satmd_tools.analysis.indices), as the mean over seeds of
the ratio to fw-davbg on the same seed (fw-davbg: the suite's baseline model).

    PYTHONPATH=tools nice -n 10 .venv/bin/python examples/fw_auto_random_phase.py [--split tuning|test]

(tuning: the suite's tuning scenarios and seeds; test: its held-out ones; ~3 min / ~5 min
on one worker.)
"""
import argparse
import sys

import numpy as np

from satmd_tools.run import fastpath
from satmd_tools.analysis import indices

SCEN = {
    "tuning": {
        "broad-11-35hz": ({"excitation.band_lo_hz": 11, "excitation.band_hi_hz": 35,
                           "excitation.rms_n": 113.1}, [1, 2, 3, 4]),
        "narrow-20-26hz": ({"excitation.band_lo_hz": 20, "excitation.band_hi_hz": 26,
                            "excitation.rms_n": 113.1}, [1, 2, 3, 4]),
        "narrow-18-23hz": ({"excitation.band_lo_hz": 18, "excitation.band_hi_hz": 23,
                            "excitation.rms_n": 80}, [5, 6, 7, 8]),
    },
    "test": {
        "broad-8-40hz-400s": ({"excitation.band_lo_hz": 8, "excitation.band_hi_hz": 40,
                               "excitation.rms_n": 113.1, "excitation.duration_s": 400}, [101, 102]),
        "narrow-21-25hz-400s": ({"excitation.band_lo_hz": 21, "excitation.band_hi_hz": 25,
                                 "excitation.rms_n": 100, "excitation.duration_s": 400}, [103, 104]),
        "narrow-23-28hz-400s": ({"excitation.band_lo_hz": 23, "excitation.band_hi_hz": 28,
                                 "excitation.rms_n": 60, "excitation.duration_s": 400}, [105, 106]),
    },
}
PHASES = [-40, -15, 0, 6, 15, 30, 45, 60, 90]
PHASES_FMAX = [0, 30, 60]  # the F_max check, at three phases
WS = [0, 15, 40, 115, 1e6]


def x_rms(model, sets):
    meta, cols = fastpath.run_columns(model, dict(sets, **{"excitation.kind": "random"}))
    return indices.summarise(cols, meta)["x_rms_m"]


def ratios(split, model, extra, base):
    out = {}
    for name, (sets, seeds) in SCEN[split].items():
        r = [x_rms(model, dict(sets, **extra, **{"excitation.seed": s})) / base[name][i]
             for i, s in enumerate(seeds)]
        out[name] = float(np.mean(r))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--split", default="tuning", choices=["tuning", "test"])
    a = ap.parse_args()
    base = {n: [x_rms("fw-davbg", dict(s, **{"excitation.seed": k})) for k in seeds]
            for n, (s, seeds) in SCEN[a.split].items()}
    names = list(SCEN[a.split])
    print(f"x RMS / fw-davbg's, mean over seeds ({a.split} scenarios): " + "  ".join(names))

    def row(label, model, extra):
        r = ratios(a.split, model, extra, base)
        print(f"{label:34s} " + "  ".join(f"{r[n]:.3f}" for n in names), flush=True)
        return r

    fixed = {"controller.auto_spread_max": 1e-4}
    row("fw-auto (the product)", "fw-auto", {})
    row("scheduled step, never broadband", "fw-auto", {"controller.auto_spread_max": 1.0})
    best = {n: (9.0, None) for n in names}
    for fmax in [130, 260, 520]:
        for ph in (PHASES if fmax == 130 else PHASES_FMAX):
            extra = dict(fixed, **{"controller.auto_phi_bb_deg": ph, "damper.f_max": fmax})
            r = row(f"fixed phase {ph:+4d} deg, F_max {fmax} N", "fw-auto", extra)
            if fmax == 130:
                for n in names:
                    best[n] = min(best[n], (r[n], ph))
    for w in WS:
        row(f"fixed w {w:g} 1/s (law davbg)", "fw-auto", {"controller.law": "davbg",
                                                          "controller.w_per_s": w})
    print("best fixed phase at F_max 130 N: " +
          "  ".join(f"{n} {best[n][0]:.3f} ({best[n][1]:+d} deg)" for n in names))


if __name__ == "__main__":
    sys.exit(main())
