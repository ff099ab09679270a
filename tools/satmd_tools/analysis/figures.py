"""Figures for papers: the project's matplotlib style, axis labels from the parameter table,
file formats, and legends and labels that do not sit on the data.

    with figures.style():                       # the project style (serif, 8-9 pt, thin lines)
        fig, ax = plt.subplots()
    ax.set_xlabel(figures.param_label("tmd.beta"))   # 'tuning ratio β'
    figures.save(fig, "out/x.pdf")                   # pdf, svg or png (300 dpi), by extension

A label is "name symbol [unit]": rig-emu's help text up to its first ';' or ':', the symbol
of the thesis and docs/physics.md (SYMBOLS; else the key's last part), the table's unit.
"""

from __future__ import annotations

import contextlib
import functools
import os
import re

FORMATS = ("pdf", "svg", "png")
DEFAULT_REPORT_FORMAT = "pdf"
PNG_DPI = 300

# the project style: a figure fits one column of a two-column paper at 3.5 in (or a
# thesis page at 6.3 in); serif text as in the body of a paper; fonts embedded as Type 42
STYLE = {
    "font.family": "serif",
    "font.serif": ["DejaVu Serif"],
    "mathtext.fontset": "dejavuserif",
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.linewidth": 0.6,
    "lines.linewidth": 1.2,
    "lines.markersize": 4,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "legend.frameon": True,
    "legend.framealpha": 0.9,
    "legend.edgecolor": "0.8",
    "figure.figsize": (6.3, 3.9),
    "figure.dpi": 100,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.03,
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
    "svg.fonttype": "none",
}

# symbols of the thesis / docs/physics.md for the keys studies vary most
SYMBOLS = {
    "tmd.beta": "β", "tmd.mass_ratio": "μ", "tmd.zeta": "ζₐ", "primary.zeta": "ζ",
    "primary.freq_hz": "f₁", "primary.mass": "m", "primary.detune": "δ",
    "controller.w_per_s": "w", "damper.f_max": "F_max", "damper.f_min_rel": "F_min/F_max",
    "damper.sigma0": "σ₀", "damper.sigma1": "σ₁", "damper.bandwidth_hz": "f_act",
    "damper.act_zeta": "ζ_act",
}
INDEX_LABELS = {
    "I1": "I1 = max H(r)", "I2": "I2 = ∫ H(r) dr", "r_peak": "r at the peak of H",
    "x_rms_m": "primary displacement RMS [m]", "x_peak_m": "primary |x| peak [m]",
    "a_rms_mps2": "primary acceleration RMS [m/s²]",
    "a_peak_mps2": "primary |x''| peak [m/s²]", "damper_power_W": "damper power [W]",
    "on_fraction": "fraction of time ON",
}
FRM_XLABEL = "frequency ratio r = f / f₁"
FRM_YLABEL = "normalised amplitude H = |X| k / F₀"


class FigureError(ValueError):
    """A figure request that cannot be met: names the option, the value and what is allowed."""


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


@contextlib.contextmanager
def style():
    """The project's matplotlib style for the figures made inside the block."""
    import matplotlib
    with matplotlib.rc_context(STYLE):
        yield


@functools.lru_cache(maxsize=None)
def _table() -> dict:
    try:
        from ..params import emu
        return dict(emu.param_table())
    except Exception:  # no rig-emu built: fall back to the key itself
        return {}


def param_label(key: str, with_unit: bool = True) -> str:
    """'tmd.beta' -> 'tuning ratio β'; 'damper.f_max' -> '... F_max [N]'. An index name
    (I1, x_rms_m, ...) gets its INDEX_LABELS text; an unknown key passes as it is."""
    if key in INDEX_LABELS:
        return INDEX_LABELS[key]
    p = _table().get(key)
    sym = SYMBOLS.get(key, key.split(".")[-1])
    if not p:
        return key
    name = re.split(r"[;:]", str(p.get("help") or ""))[0]
    name = re.sub(r"\s*\([^)]*\)\s*$", "", name).strip()   # a trailing "(F_S at 10 V)"
    # help texts often end in the symbol they define ("primary damping ratio") or name it
    text = f"{name} {sym}".strip() if name else sym
    unit = (p.get("unit") or "").strip()
    return f"{text} [{unit}]" if with_unit and unit and unit != "-" else text


def short_label(key: str) -> str:
    """The symbol alone ('β', 'w'), for legends and point labels."""
    return SYMBOLS.get(key, key.split(".")[-1])


def check_format(fmt: str | None, path: str | None = None, default: str = "png") -> str:
    """The format: fmt, else path's extension, else default; a FigureError if unknown."""
    if fmt is None and path:
        ext = os.path.splitext(path)[1].lstrip(".").lower()
        fmt = ext or default
    fmt = (fmt or default).lower()
    if fmt not in FORMATS:
        raise FigureError(f"--format {fmt}: unknown figure format; allowed: {', '.join(FORMATS)}")
    return fmt


def with_format(path: str, fmt: str) -> str:
    """path with its extension replaced by fmt's."""
    root, ext = os.path.splitext(path)
    return f"{root if ext.lstrip('.').lower() in FORMATS else path}.{fmt}"


def save(fig, path: str, fmt: str | None = None) -> str:
    """Save fig at path in fmt (default: path's extension); the folder is created; the
    figure is closed. PNG at PNG_DPI; PDF/SVG vector with the fonts embedded / as text."""
    fmt = check_format(fmt, path)
    if not path.lower().endswith("." + fmt):
        path = with_format(path, fmt)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with style():
        fig.savefig(path, format=fmt, dpi=PNG_DPI if fmt == "png" else None,
                    metadata={"Creator": "satmd"} if fmt in ("pdf", "svg") else None)
    _plt().close(fig)
    return path


def legend_outside(ax, ncol: int = 1, below: bool = True):
    """A legend that cannot cover data: under the axes (or right of them)."""
    if below:
        return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=ncol,
                         borderaxespad=0.0)
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)


def numbered_points(ax, xs, ys, texts, max_n: int = 12, title: str | None = None):
    """Label points 1..n on the plot and list 'n: text' in a box beside the axes, so no
    two labels pile up however close the points are (Pareto fronts)."""
    lines = []
    for n, (x, y, t) in enumerate(list(zip(xs, ys, texts))[:max_n], 1):
        ax.annotate(str(n), (x, y), xytext=(3, 3), textcoords="offset points", fontsize=6.5,
                    color="C3")
        lines.append(f"{n}: {t}")
    if lines:
        ax.text(1.03, 1.0, "\n".join(([title] if title else []) + lines),
                transform=ax.transAxes, va="top", ha="left", fontsize=6.5, family="monospace")


__all__ = ["DEFAULT_REPORT_FORMAT", "FORMATS", "FigureError", "INDEX_LABELS", "STYLE",
           "SYMBOLS", "check_format", "legend_outside", "numbered_points",
           "param_label", "save", "short_label", "style", "with_format"]
