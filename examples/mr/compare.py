"""Friction (CDFD, LuGre) vs MR damper (Spencer et al. 1997, scaled): the thesis-style table
and |H(r)| figure for passive-off, DBG, DaVBG and the automatic law (docs/physics.md, MR damper).

    PYTHONPATH=tools nice -n 10 .venv/bin/python examples/mr/compare.py [OUT_DIR]

Per row: I1, I2 on the reference up-sweep (11 -> 35 Hz, 200 s); the primary's RMS displacement
under the band-limited random force (excitation.kind=random, 11-35 Hz, 113.1 N RMS, 200 s);
the worst I1 with the structure detuned by -8 % and +8 % (primary.detune, the TMD and the
controller as built). Writes OUT_DIR/mr-compare.csv, OUT_DIR/mr-frm.png and prints the table
as Markdown. Default OUT_DIR: docs/. "passive-off" is the DBG model's TMD with the damper held
at 0 V (controller.law=passive, cmd_passive_V=0): the device unpowered.
"""
import csv
import os
import subprocess
import sys
import tempfile

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from satmd_tools import api, binaries  # noqa: E402
from satmd_tools.run import fastpath  # noqa: E402
from satmd_tools.analysis import frm, rundata  # noqa: E402

OFF = {"controller.law": "passive", "controller.cmd_passive_V": 0}
ROWS = [  # device, law, model, overrides
    ("friction", "passive-off", "ref-dbg", OFF),
    ("friction", "DBG", "ref-dbg", {}),
    ("friction", "DaVBG", "davbg", {}),
    ("friction", "automatic", "fw-auto", {}),
    ("MR", "passive-off", "ref-mr-dbg", OFF),
    ("MR", "DBG", "ref-mr-dbg", {}),
    ("MR", "DaVBG", "mr-davbg", {}),
    ("MR", "automatic", "fw-mr-auto", {}),
]
RANDOM = {"excitation.kind": "random"}


def frm_curve(model, sets, out):
    args = [binaries.rig_emu_path(), "run", "--model", model, "--out", out, "--quiet"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    r = rundata.load_npy_pair(out + ".npy")
    est = frm.welch_h1(r["force_N"], r["x_m"], r.rate_hz)
    rr, h = frm.normalise(est, r.k_Npm, r.f_primary_hz)
    sel = (rr >= 0.5) & (rr <= 1.5)
    return rr[sel], h[sel], api.indices_of(r)


def main(out_dir):
    tmp = tempfile.mkdtemp(prefix="mr-compare-")
    table = []
    fig, ax = plt.subplots(figsize=(8, 5))
    styles = {"passive-off": ":", "DBG": "--", "DaVBG": "-.", "automatic": "-"}
    for device, law, model, sets in ROWS:
        rr, h, ix = frm_curve(model, sets, os.path.join(tmp, f"{device}-{law}"))
        rnd = fastpath.evaluate_indices(model, {**sets, **RANDOM})
        det = {d: fastpath.evaluate_indices(model, {**sets, "primary.detune": d})["I1"] for d in (-0.08, 0.08)}
        worst = max(det, key=det.get)
        row = {"device": device, "law": law, "model": model, "I1": ix["I1"], "I2": ix["I2"],
               "random_x_rms_um": 1e6 * rnd["x_rms_m"], "worst_detune_I1": det[worst], "worst_detune": worst}
        table.append(row)
        print(f"{device:8s} {law:11s} {model:11s} I1 {row['I1']:.3f} I2 {row['I2']:.3f} "
              f"x_rms {row['random_x_rms_um']:.2f} um  worst I1 {det[worst]:.3f} at {worst:+.0%}", flush=True)
        ax.plot(rr, h, styles[law], color="tab:blue" if device == "friction" else "tab:red", lw=1.1,
                label=f"{device} {law}: I1 {ix['I1']:.2f}")
    ax.set_xlabel("r = f / f0")
    ax.set_ylabel("|H| = X k / F")
    ax.set_xlim(0.5, 1.5)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("friction (blue) vs MR damper (red), reference up-sweep 11 -> 35 Hz, 200 s")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "mr-frm.png"), dpi=110)
    with open(os.path.join(out_dir, "mr-compare.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    print("\n| device | law | model | I1 | I2 | random x RMS [µm] | worst ±8 % detune I1 |")
    print("|---|---|---|---|---|---|---|")
    for r in table:
        print(f"| {r['device']} | {r['law']} | `{r['model']}` | {r['I1']:.2f} | {r['I2']:.2f} | "
              f"{r['random_x_rms_um']:.2f} | {r['worst_detune_I1']:.2f} ({r['worst_detune']:+.0%}) |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(binaries.ROOT, "docs"))
