"""Frequency-response curves as data: one run's normalised FRM as a table for a paper.

    c = api.evaluate("fw-davbg").frm        # an FrmCurve
    c.to_frame()                            # DataFrame: model, r, f_hz, H, coherence
    write([c1, c2], "curves.csv")           # .csv (pgfplots, spreadsheets) or .parquet

The curve is frm.analyse's, at every bin up to the analysis's Nyquist rate, with the Welch
coherence (NaN where the force has no power); I1, I2 and their band ride along (frame.attrs;
in a CSV '#' lines before the header: pandas.read_csv(path, comment="#")).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from satmd_tools._lazy import numpy as np

FORMATS = (".csv", ".parquet")
COLUMNS = ("model", "r", "f_hz", "H", "coherence")


class CurveError(ValueError):
    """A curve file that cannot be written: the message names the file and what is allowed."""


@dataclass
class FrmCurve:
    """One run's FRM: arrays r, f_hz, H, coherence (same length); I1, I2 over band."""

    model: str
    r: np.ndarray
    f_hz: np.ndarray
    H: np.ndarray
    coherence: np.ndarray | None
    I1: float | None = None
    I2: float | None = None
    band: tuple = (0.5, 1.5)
    analysis_rate_hz: float | None = None
    meta: dict = field(default_factory=dict)   # e.g. the run's params that differ

    def to_frame(self, band_only: bool = False):
        """A pandas DataFrame, one row per frequency bin (band_only: the index band only)."""
        import pandas as pd
        sel = slice(None)
        if band_only:
            sel = (self.r >= self.band[0]) & (self.r <= self.band[1])
        coh = self.coherence if self.coherence is not None else np.full(self.r.shape, np.nan)
        df = pd.DataFrame({"model": self.model, "r": self.r[sel], "f_hz": self.f_hz[sel],
                           "H": self.H[sel], "coherence": coh[sel]})
        df.attrs.update(self.summary())
        return df

    def summary(self) -> dict:
        return {"model": self.model, "I1": self.I1, "I2": self.I2, "band": list(self.band),
                "analysis_rate_hz": self.analysis_rate_hz, **self.meta}


def from_analysis(a, f_primary_hz: float, model: str, meta: dict | None = None) -> FrmCurve:
    """An FrmCurve from a frm.Analysis (frm.analyse's result)."""
    idx = a.indices
    return FrmCurve(model=model, r=np.asarray(a.r), f_hz=np.asarray(a.r) * float(f_primary_hz),
                    H=np.asarray(a.H), coherence=np.asarray(a.coherence), I1=idx.I1,
                    I2=idx.I2, band=tuple(idx.band), analysis_rate_hz=a.analysis_rate_hz,
                    meta=dict(meta or {}))


def frame(curves, band_only: bool = False):
    """Several curves as one long DataFrame (the 'model' column tells them apart)."""
    import pandas as pd
    curves = list(curves)
    if not curves:
        raise CurveError("no curves to put in a table")
    df = pd.concat([c.to_frame(band_only) for c in curves], ignore_index=True)
    df.attrs["runs"] = [c.summary() for c in curves]
    return df


def check_path(path: str) -> str:
    """path must end in .csv or .parquet and its folder must exist (one-line CurveError)."""
    ext = os.path.splitext(path)[1].lower()
    if ext not in FORMATS:
        raise CurveError(f"--frm '{path}': unknown file type '{ext or '(none)'}'; "
                         f"allowed: {', '.join(FORMATS)}")
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise CurveError(f"--frm '{path}': no directory '{d}'")
    return path


def write(curves, path: str, band_only: bool = False) -> str:
    """Write the curves (an FrmCurve or a list) to path (.csv or .parquet); returns path.
    CSV: '#' lines with each run's model, I1, I2, band first; floats to 17 digits."""
    if isinstance(curves, FrmCurve):
        curves = [curves]
    check_path(path)
    df = frame(curves, band_only)
    if path.lower().endswith(".parquet"):
        df.attrs = {}  # pyarrow keeps attrs as JSON metadata; the columns say it all
        df.to_parquet(path, engine="pyarrow", index=False)
        return path
    with open(path, "w", encoding="utf-8") as fh:
        for c in curves:
            s = c.summary()
            fh.write(f"# model {s['model']}: I1 {_g(s['I1'])}, I2 {_g(s['I2'])} over "
                     f"{s['band'][0]:g} <= r <= {s['band'][1]:g}, analysis rate "
                     f"{_g(s['analysis_rate_hz'])} Hz\n")
        df.to_csv(fh, index=False, float_format="%.17g")
    return path


def read(path: str):
    """A curve file back as a DataFrame (CSV comment lines skipped)."""
    import pandas as pd
    if path.lower().endswith(".parquet"):
        # pyarrow's own reader: pandas.read_parquet of a file with a repeated string column
        # aborts this venv's interpreter at exit (pyarrow 18.1, seen on 4097-row curves)
        import pyarrow.parquet as pq
        return pq.read_table(path).to_pandas()
    return pd.read_csv(path, comment="#", float_precision="round_trip")


def _g(v) -> str:
    return "-" if v is None or v != v else f"{v:.6g}"


__all__ = ["COLUMNS", "CurveError", "FORMATS", "FrmCurve", "check_path", "frame",
           "from_analysis", "read", "write"]
