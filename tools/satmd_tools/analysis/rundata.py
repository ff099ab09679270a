"""A run's data, whatever produced it: columns, sample rate, primary stiffness and frequency.

Sources:
  * the rig-emu pair PREFIX.npy (float64 (N, 8)) + PREFIX.json (docs/design.md);
  * an lcm-logger log (PREFIX.lcm), read by satmd_tools.analysis.lcmlog (runner.load picks).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field

from satmd_tools._lazy import numpy as np

from ..errors import RunDataError  # noqa: F401 (defined there for logcheck; used as rundata's)

COLUMNS = ("t_s", "force_N", "x_m", "xd_mps", "xa_m", "xad_mps", "damper_force_N", "cmd_V")


@dataclass
class RunData:
    model: str
    columns: dict           # name -> 1-D float array, all the same length
    rate_hz: float
    k_Npm: float
    f_primary_hz: float
    meta: dict = field(default_factory=dict)
    source: str = ""

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[name]
        except KeyError:
            raise RunDataError(f"{self.source}: no column '{name}'; "
                               f"have {', '.join(self.columns)}") from None

    @property
    def n(self) -> int:
        return len(self.columns["t_s"])


def _primary_freq(params: dict, source: str, meta: dict | None = None) -> float:
    """The structure's natural frequency f0' = primary.freq_hz (1 + primary.detune): the
    run's f_primary_hz when it has one (docs/physics.md, off-tuning)."""
    if meta and "f_primary_hz" in meta:
        return float(meta["f_primary_hz"])
    v = params.get("primary.freq_hz")
    if v is None:
        raise RunDataError(f"{source}: params has no 'primary.freq_hz'")
    return float(v) * (1.0 + float(params.get("primary.detune", 0.0)))


def _stiffness(meta: dict, params: dict, source: str) -> float:
    if "k_Npm" in meta:
        return float(meta["k_Npm"])
    try:
        m = float(params["primary.mass"])
    except KeyError as e:
        raise RunDataError(f"{source}: neither 'k_Npm' nor {e} to derive it") from None
    return m * (2.0 * math.pi * _primary_freq(params, source)) ** 2


def pair_paths(path: str):
    """(npy, json) paths for PREFIX, PREFIX.npy or PREFIX.json."""
    base = path
    for ext in (".npy", ".json"):
        if base.endswith(ext):
            base = base[: -len(ext)]
    return base + ".npy", base + ".json"


def check_readable(path: str) -> None:
    """A RunDataError unless path is a regular file this process can read."""
    if os.path.isdir(path):
        raise RunDataError(f"cannot read '{path}': is a directory")
    if not os.path.exists(path):
        raise RunDataError(f"cannot read '{path}': no such file")
    if not os.path.isfile(path):
        raise RunDataError(f"cannot read '{path}': not a regular file")
    if not os.access(path, os.R_OK):
        raise RunDataError(f"cannot read '{path}': permission denied")


def _check_npy_header(npy: str) -> None:
    """The shape a .npy header claims must fit in the file: a RunDataError naming the
    claim and the file's size, before anything is mapped or allocated."""
    from numpy.lib import format as npf
    try:
        with open(npy, "rb") as fh:
            version = npf.read_magic(fh)
            shape, _, dtype = (npf.read_array_header_1_0(fh) if version == (1, 0) else
                               npf.read_array_header_2_0(fh))
            data_at = fh.tell()
    except (OSError, ValueError, EOFError) as e:
        raise RunDataError(f"cannot read '{npy}': {str(e)[:200]}") from None
    size = os.path.getsize(npy)
    need = int(np.prod(shape, dtype=object)) * dtype.itemsize
    if need > size - data_at:
        raise RunDataError(f"cannot read '{npy}': its header claims shape {shape} of {dtype} "
                           f"({need} bytes); the file holds {size - data_at} bytes of values: "
                           f"truncated or a corrupt header")


def _load_array(npy: str) -> np.ndarray:
    """The .npy as float64 in memory, never more than the file holds (mapped first, so a
    header that claims more than the file is an error, not an allocation)."""
    _check_npy_header(npy)
    try:
        arr = np.load(npy, allow_pickle=False, mmap_mode="r")
    except (OSError, ValueError, EOFError) as e:
        raise RunDataError(f"cannot read '{npy}': {e}") from None
    if arr.dtype.kind not in "fiu":
        raise RunDataError(f"'{npy}': dtype {arr.dtype}; allowed: float64 (N, "
                           f"{len(COLUMNS)})")
    return arr


def load_npy_pair(path: str) -> RunData:
    from . import logcheck
    npy, js = pair_paths(path)
    for p in (npy, js):
        check_readable(p)
    try:
        with open(js) as fh:
            meta = json.load(fh)
    except (OSError, json.JSONDecodeError, RecursionError, UnicodeDecodeError) as e:
        raise RunDataError(f"cannot read '{js}': {str(e)[:200]}") from None
    logcheck.npy_meta(f"'{js}'", meta)
    arr = _load_array(npy)
    if arr.ndim != 2 or arr.shape[1] < len(COLUMNS):
        raise RunDataError(f"'{npy}': shape {arr.shape}, expected (N, {len(COLUMNS)}) with "
                           f"columns {', '.join(COLUMNS)}")
    if arr.shape[0] < 2:
        raise RunDataError(f"'{npy}': {arr.shape[0]} samples, need at least 2")
    params = meta.get("params", {})
    rate = meta.get("analysis_rate_hz")
    t = arr[:, 0]
    if rate is None:
        rate = logcheck.number(f"'{npy}'", "1 / median step of t_s",
                               1.0 / float(np.median(np.diff(t))), 0.0, 1e12)
    rate = float(rate)
    cols = {name: np.array(arr[:, i], dtype=float) for i, name in enumerate(COLUMNS)}
    logcheck.columns(f"'{npy}'", cols, np.ones(arr.shape[0], dtype=bool))
    return RunData(model=str(meta.get("model", os.path.basename(js)[:-5])), columns=cols,
                   rate_hz=rate, k_Npm=_stiffness(meta, params, js),
                   f_primary_hz=_primary_freq(params, js, meta), meta=meta, source=npy)


def looks_like_lcm_log(path: str) -> bool:
    # lcm-logger event records start with the sync word 0xEDA1DA01 (big-endian).
    try:
        with open(path, "rb") as fh:
            return fh.read(4) == b"\xed\xa1\xda\x01"
    except OSError:
        return False
