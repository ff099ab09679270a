"""Index table of rig-emu runs against the thesis (docs/physics.md, reference results).

    python emulator/tools/index_table.py PREFIX...      (PREFIX.npy + PREFIX.json from rig-emu run)

Uses the project's estimator (satmd_tools.analysis.frm: Welch H1, 8192 points, Hann, 75 %) at the
rate the run was written at (sim.analysis_rate_hz, 2 kHz by default), and the thesis table
of satmd_tools.analysis.reference (the check against it is tests/python/test_reference.py).
"""
import json
import sys

import numpy as np

from satmd_tools.analysis import frm, reference


def main(prefixes):
    print(f"{'model':<10} {'I1':>7} {'I2':>7}   {'thesis':>11}   {'dI1':>7} {'dI2':>7}  rate_hz  wall_s")
    for p in prefixes:
        meta = json.load(open(p + ".json"))
        d = np.load(p + ".npy")
        a = frm.analyse(d[:, 1], d[:, 2], meta["analysis_rate_hz"], meta["k_Npm"], meta["f_primary_hz"])
        i1, i2 = a.indices.I1, a.indices.I2
        ref = reference.thesis(meta["model"])  # the one copy of the thesis table
        cmp = (f"{ref.I1:5.2f}/{ref.I2:4.2f}   {100 * (i1 / ref.I1 - 1):+6.1f}% {100 * (i2 / ref.I2 - 1):+6.1f}%"
               if ref else f"{'-':>11}   {'':>7} {'':>7}")
        print(f"{meta['model']:<10} {i1:7.3f} {i2:7.3f}   {cmp}  {meta['analysis_rate_hz']:7g}  {meta['wall_s']:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
