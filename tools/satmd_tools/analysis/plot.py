"""FRM comparison plot: several runs' H(r) on one axis, like the thesis comparison figures."""

from __future__ import annotations


import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import frm, reference  # noqa: E402

# Stable colours per model so that figures compare across runs.
_STYLE = {
    "ref-op": ("tab:gray", "--"),
    "ref-isa": ("black", ":"),
    "ref-dbg": ("tab:blue", "-"),
    "ref-vbg": ("tab:orange", "-"),
    "davbg": ("tab:green", "-"),
    "fw-davbg": ("tab:red", "-"),
}


def _two(v) -> str:
    return "-" if v is None or v != v else f"{v:.2f}"  # an index the excitation lacks


def frm_plot(curves, path: str, title: str | None = None, yscale: str = "auto",
             band=(0.5, 1.5), rate_hz: float | None = None, labels=None,
             fmt: str | None = None, size=None) -> str:
    """curves: list of (label, r, H, I1, I2), drawn in the thesis style (frm_figure's, with
    the thesis's values in the legend, under the axes) at path (format from fmt or the
    extension); labels replace the names in order; returns the path. yscale 'auto' is
    linear (the TMD curves peak at 3-10) unless one curve peaks more than 6x above another
    (the bare primary at 50), then log. rate_hz: the analysis rate, in a note."""
    from . import figures
    if not curves:
        raise ValueError("frm_plot: no curves to plot")
    labels = list(labels or [])
    peaks = [c[3] for c in curves if c[3] is not None and c[3] == c[3]] or [1.0]
    if yscale == "auto":
        yscale = "log" if max(peaks) > 6.0 * min(peaks) else "linear"
    if yscale not in ("linear", "log"):
        raise ValueError(f"yscale: '{yscale}' not one of auto, linear, log")
    fmt = figures.check_format(fmt, path)
    lo, hi = band
    with figures.style():
        fig, ax = plt.subplots(figsize=size or (6.3, 4.2))
        names = [c[0] for c in curves]
        by_model = len(set(names)) == len(names)  # one curve per model: its fixed colour
        for i, (label, r, H, i1, i2) in enumerate(curves):
            r = np.asarray(r)
            H = np.asarray(H)
            sel = (r >= lo - 0.02) & (r <= hi + 0.02)
            colour, ls = _STYLE.get(label, (f"C{i % 10}", "-")) if by_model else \
                (f"C{i % 10}", "-")
            ref = reference.thesis(label)
            ref_txt = f" (thesis {ref.I1:.2f} / {ref.I2:.2f})" if ref else ""
            name = labels[i] if i < len(labels) else label
            ax.plot(r[sel], H[sel], color=colour, ls=ls,
                    label=f"{name}: I1 {_two(i1)}, I2 {_two(i2)}{ref_txt}")
        ax.set_xlim(lo, hi)
        ax.set_yscale(yscale)
        if yscale == "linear":
            ax.set_ylim(0.0, 1.08 * max(peaks))
        ax.set_xlabel(figures.FRM_XLABEL)
        ax.set_ylabel(figures.FRM_YLABEL)
        if title:
            ax.set_title(title)
        note = (f"I1, I2 over {lo:g} ≤ r ≤ {hi:g}; Welch H1, 8192 points"
                + (f" at {rate_hz:g} Hz" if rate_hz else ""))
        leg = figures.legend_outside(ax, ncol=2 if len(curves) > 3 else 1)
        leg.set_title(note, prop={"size": 6.5})
        return figures.save(fig, path, fmt)


def frm_figure(curves, path: str, title: str | None = None, labels=None, band=None,
               yscale: str = "auto", fmt: str | None = None, size=None) -> str:
    """The thesis-style FRM comparison: r on x over the index band (a little beyond),
    the normalised amplitude H on y, each curve named in the legend with its I1 and I2.
    curves: FrmCurves (api.evaluate(...).frm) or (label, r, H, I1, I2) tuples. labels
    replace the names in order. Returns the path written."""
    rows = []
    for c in curves:
        if hasattr(c, "r"):
            rows.append((c.model, c.r, c.H, c.I1, c.I2))
            band = band or c.band
        else:
            rows.append(tuple(c))
    return frm_plot(rows, path, title=title, yscale=yscale, band=band or (0.5, 1.5),
                    labels=labels, fmt=fmt, size=size)


def rms_plot(series, path: str, window_s: float = 0.5, title: str | None = None) -> str:
    """series: list of (label, t_s, xd_mps, spans) — windowed RMS of the primary velocity
    against time, with each controller-setting span's steady RMS drawn over it."""
    from . import figures
    fig, ax = plt.subplots(figsize=(8.0, 4.5))
    for i, (label, t, xd, spans) in enumerate(series):
        tc, v = frm.windowed_rms(t, xd, window_s)
        colour = f"C{i % 10}"
        ax.plot(tc, 1e3 * v, color=colour, lw=1.0, alpha=0.7,
                label=f"{label}: RMS over {window_s:g} s windows")
        for sp in spans:
            if sp.get("xd_rms_mps") is None:
                continue
            setting = f"{sp['law']}, w {sp['w_per_s']:g}" if sp.get("law") else "steady"
            ax.hlines(1e3 * sp["xd_rms_mps"], sp["t_from_s"], sp["t_to_s"], colors=colour,
                      linestyles="--", lw=1.6)
            ax.annotate(f"{setting}: {1e3 * sp['xd_rms_mps']:.2f} mm/s",
                        (0.5 * (sp["t_from_s"] + sp["t_to_s"]), 1e3 * sp["xd_rms_mps"]),
                        textcoords="offset points", xytext=(0, 6), ha="center", fontsize=8)
            if sp["t_from_s"] > t[0]:
                ax.axvline(sp["t_from_s"], color="k", lw=0.8, alpha=0.5)
    ax.set_xlabel("rig time t [s]")
    ax.set_ylabel("primary velocity RMS [mm/s]")
    top = max((float(np.max(frm.windowed_rms(t, xd, window_s)[1])) for _, t, xd, _ in series),
              default=1e-3)
    ax.set_ylim(0.0, 1.25e3 * top)
    ax.set_title(title or "Primary velocity RMS at fixed excitation frequency", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return figures.save(fig, path)  # format from the extension (pdf, svg, png at 300 dpi)
