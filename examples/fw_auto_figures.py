"""fw-auto: the thesis-style comparison |H(r)| and the automatic law over the reference sweep.

    PYTHONPATH=tools .venv/bin/python examples/fw_auto_figures.py [OUT_DIR]

writes OUT_DIR/fw-auto-frm.png (ref-op, ref-isa, davbg, fw-davbg, fw-auto on the reference
up-sweep, fw-auto also at primary.detune -8 % and +8 %) and OUT_DIR/fw-auto-schedule.png (the
estimated frequency, the identified f_ref and the scheduled w over the sweep, from the
controller trace the emulator writes when SATMD_CTL_TRACE names a file: float32 rows
f_hz, w_per_s, f_ref_hz, period spread per controller step). Default OUT_DIR: docs/.
"""
import os
import subprocess
import sys
import tempfile

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from satmd_tools import api, binaries  # noqa: E402
from satmd_tools.analysis import frm, rundata  # noqa: E402


def frm_of(model, params=None):
    d = api.evaluate_point(model, params or {})
    return d


def run(model, sets, out, trace=None):
    args = [binaries.rig_emu_path(), "run", "--model", model, "--out", out, "--quiet"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    env = dict(os.environ)
    if trace:
        env["SATMD_CTL_TRACE"] = trace
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, env=env)
    r = rundata.load_npy_pair(out + ".npy")
    est = frm.welch_h1(r["force_N"], r["x_m"], r.rate_hz)
    rr, h = frm.normalise(est, r.k_Npm, r.f_primary_hz)
    sel = (rr >= 0.5) & (rr <= 1.5)
    return rr[sel], h[sel], api.indices_of(r)


def main(out_dir):
    tmp = tempfile.mkdtemp(prefix="fw-auto-fig-")
    fig, ax = plt.subplots(figsize=(8, 5))
    for model, sets, style in [("ref-op", {}, "k:"), ("ref-isa", {}, "k-"), ("davbg", {}, "b--"),
                               ("fw-davbg", {}, "g-."), ("fw-auto", {}, "r-"),
                               ("fw-auto", {"primary.detune": -0.08}, "m-"),
                               ("fw-auto", {"primary.detune": 0.08}, "c-")]:
        rr, h, ix = run(model, sets, os.path.join(tmp, model))
        tag = model + ("" if not sets else f" detune {sets['primary.detune']:+.0%}")
        ax.plot(rr, h, style, lw=1.2, label=f"{tag}: I1 {ix['I1']:.2f}, I2 {ix['I2']:.2f}")
    ax.set_xlabel("r = f / f0'")
    ax.set_ylabel("|H| = X k / F")
    ax.set_xlim(0.5, 1.5)
    ax.set_ylim(0, 13)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("reference up-sweep 11 -> 35 Hz, 200 s; fw-* on the firmware at 500 Hz")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "fw-auto-frm.png"), dpi=110)

    trace = os.path.join(tmp, "trace.bin")
    run("fw-auto", {"primary.detune": 0.08}, os.path.join(tmp, "sched"), trace)
    tr = np.fromfile(trace, dtype=np.float32).reshape(-1, 4)
    t = np.arange(len(tr)) / 500.0
    f_true = (11.0 + 24.0 * t / 200.0) * 1.08
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(t, f_true, "k-", lw=0.8, label="excitation frequency")
    a1.plot(t, tr[:, 0], "r-", lw=0.6, label="estimated f")
    a1.plot(t, tr[:, 2], "b-", lw=1.2, label="identified f_ref (true f0' = 24.84 Hz)")
    a1.set_ylabel("Hz")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a1.set_title("fw-auto, structure at +8 % (primary.detune 0.08), up-sweep")
    a2.plot(t, tr[:, 1], "g-", lw=0.6)
    a2.set_ylabel("scheduled w [1/s]")
    a2.set_xlabel("t [s]")
    a2.set_ylim(-2100, 2100)
    a2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "fw-auto-schedule.png"), dpi=110)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(binaries.ROOT, "docs"))
