"""FRM comparison plot: several runs' H(r) on one axis, like the thesis comparison figures."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import reference  # noqa: E402

# Stable colours per model so that figures compare across runs.
_STYLE = {
    "ref-op": ("tab:gray", "--"),
    "ref-isa": ("black", ":"),
    "ref-dbg": ("tab:blue", "-"),
    "ref-vbg": ("tab:orange", "-"),
    "davbg": ("tab:green", "-"),
    "fw-davbg": ("tab:red", "-"),
}


def frm_plot(curves, path: str, title: str | None = None, yscale: str = "auto",
             band=(0.5, 1.5), rate_hz: float | None = None) -> str:
    """curves: list of (label, r, H, I1, I2). Writes a PNG at path and returns it.

    yscale 'auto' is linear (reads best for the TMD curves, peaks 3-10) unless one curve
    peaks more than 6x above another (e.g. the bare primary at 50), then log.
    """
    if not curves:
        raise ValueError("frm_plot: no curves to plot")
    peaks = [c[3] for c in curves]
    if yscale == "auto":
        yscale = "log" if max(peaks) > 6.0 * min(peaks) else "linear"
    if yscale not in ("linear", "log"):
        raise ValueError(f"yscale: '{yscale}' not one of auto, linear, log")
    fig, ax = plt.subplots(figsize=(8.0, 5.0), dpi=120)
    lo, hi = band
    for i, (label, r, H, i1, i2) in enumerate(curves):
        r = np.asarray(r)
        H = np.asarray(H)
        sel = (r >= lo - 0.02) & (r <= hi + 0.02)
        colour, ls = _STYLE.get(label, (f"C{i % 10}", "-"))
        ref = reference.thesis(label)
        ref_txt = f"  (thesis {ref.I1:.2f} / {ref.I2:.2f})" if ref else ""
        ax.plot(r[sel], H[sel], color=colour, ls=ls, lw=1.4,
                label=f"{label}: I1 {i1:.2f}, I2 {i2:.2f}{ref_txt}")
    ax.set_xlim(lo, hi)
    ax.set_yscale(yscale)
    if yscale == "linear":
        ax.set_ylim(0.0, 1.08 * max(peaks))
    ax.set_xlabel("normalised frequency r = f / f_primary")
    ax.set_ylabel("H(r) = |X / F| · k   (dynamic amplification)")
    rate_txt = f"analysis rate {rate_hz:g} Hz, " if rate_hz else ""
    ax.set_title(title or f"Primary FRM ({rate_txt}Welch H1 8192 pt, Hann, 75 %; "
                          f"I1/I2 over {lo:g} ≤ r ≤ {hi:g})", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
