"""The thesis table through rig-emu (docs/physics.md, reference results), with the project's estimator.

    python tests/emulator/test_reference.py RIG_EMU

I2 within 3 % and I1 within 6 % of the thesis for the five reference models, their
ordering by I1, and fw-davbg (the firmware at 500 Hz on accelerometers) beating the
optimal passive TMD clearly on both indices. Exit status 0 only if all hold.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "tools"))
from satmd_tools import frm  # noqa: E402

THESIS = {"ref-op": (7.15, 3.20), "ref-isa": (3.36, 1.92), "ref-dbg": (6.23, 2.72),
          "ref-vbg": (8.24, 2.35), "davbg": (4.05, 2.32)}


def indices(emu, model, tmp):
    out = os.path.join(tmp, model)
    subprocess.run([emu, "run", "--model", model, "--out", out, "--quiet"], check=True,
                   stdout=subprocess.DEVNULL)
    meta = json.load(open(out + ".json"))
    d = np.load(out + ".npy")
    a = frm.analyse(d[:, 1], d[:, 2], meta["analysis_rate_hz"], meta["k_Npm"], meta["f_primary_hz"])
    return a.indices.I1, a.indices.I2


def main(emu):
    fails = []
    got = {}
    with tempfile.TemporaryDirectory() as tmp:
        for m in list(THESIS) + ["fw-davbg"]:
            got[m] = indices(emu, m, tmp)
            ref = THESIS.get(m)
            if ref:
                d1, d2 = got[m][0] / ref[0] - 1, got[m][1] / ref[1] - 1
                print(f"{m:<9} I1 {got[m][0]:6.3f} ({100 * d1:+5.1f} %)  I2 {got[m][1]:6.3f} ({100 * d2:+5.1f} %)")
                if abs(d1) > 0.06:
                    fails.append(f"{m}: I1 {got[m][0]:.3f} off the thesis {ref[0]} by {100 * d1:+.1f} % (> 6 %)")
                if abs(d2) > 0.03:
                    fails.append(f"{m}: I2 {got[m][1]:.3f} off the thesis {ref[1]} by {100 * d2:+.1f} % (> 3 %)")
            else:
                print(f"{m:<9} I1 {got[m][0]:6.3f}  I2 {got[m][1]:6.3f}")
    order = ["ref-isa", "davbg", "ref-dbg", "ref-op", "ref-vbg"]
    i1 = [got[m][0] for m in order]
    if i1 != sorted(i1):
        fails.append(f"I1 ordering {order} broken: {[round(v, 3) for v in i1]}")
    op, fw = got["ref-op"], got["fw-davbg"]
    if not (fw[0] < 0.8 * op[0] and fw[1] < 0.9 * op[1]):
        fails.append(f"fw-davbg {fw[0]:.3f}/{fw[1]:.3f} does not beat ref-op {op[0]:.3f}/{op[1]:.3f} "
                     f"by 20 % on I1 and 10 % on I2")
    for f in fails:
        print("FAIL:", f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
