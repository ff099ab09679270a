"""A study's result folder: one row per run, written as it goes, and resumable.

    OUT/parts/part-00000-PID.parquet   one Parquet file per batch of finished runs
                                       (written to a temporary name, then renamed: a killed
                                       study leaves whole parts only; the process id keeps
                                       two runs on one folder from overwriting each other)
    OUT/results.parquet                the study's table in point order (at the end)
    OUT/results.csv                    the same table as CSV (--csv)
    OUT/study.toml                     the study file the table came from

A row's key is a hash of (model, every resolved parameter, seed): a rerun of the same study
(or a larger one that contains its points) finds the rows already stored and runs only the
rest; `Store.rows` maps key -> row. A stored row with an error (rig-emu refused, the
analysis failed) counts as not done: a rerun tries it again and its new row replaces it.
"""

from __future__ import annotations

import functools
import glob
import hashlib
import json
import os
import re
import subprocess
import time

import pandas as pd

from ..binaries import ROOT

PART_GLOB = "part-*.parquet"


def row_key(model: str, params: dict, seed) -> str:
    """16 hex digits of sha256 over (model, params sorted by key, seed); floats by repr,
    which round-trips, so the same numbers give the same key in any process."""
    doc = json.dumps([model, sorted((k, _canon(v)) for k, v in params.items()), _canon(seed)],
                     separators=(",", ":"))
    return hashlib.sha256(doc.encode()).hexdigest()[:16]


def _canon(v):
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, (int, float)):
        return repr(float(v))
    return str(v)


@functools.lru_cache(maxsize=None)
def provenance() -> dict:
    """The project version (CMakeLists.txt), git describe and the commit of this checkout."""
    version = "unknown"
    try:
        with open(os.path.join(ROOT, "CMakeLists.txt")) as fh:
            m = re.search(r"project\s*\(\s*\w+\s+VERSION\s+([0-9.]+)", fh.read())
            version = m.group(1) if m else version
    except OSError:
        pass

    def git(*args):
        try:
            p = subprocess.run(["git", "-C", ROOT, *args], capture_output=True, text=True,
                               timeout=10)
            return p.stdout.strip() if p.returncode == 0 else "unknown"
        except (OSError, subprocess.TimeoutExpired):
            return "unknown"
    return {"version": version, "git_describe": git("describe", "--always", "--dirty"),
            "git_commit": git("rev-parse", "HEAD")}


class Store:
    """Rows of one result folder; add() buffers, flush() writes a part."""

    def __init__(self, out_dir: str, batch: int = 10, flush_s: float = 5.0):
        self.out_dir = out_dir
        self.parts_dir = os.path.join(out_dir, "parts")
        os.makedirs(self.parts_dir, exist_ok=True)
        self.batch = max(1, int(batch))
        self.flush_s = flush_s
        self.rows: dict = {}
        self.pending: list = []
        self.n_parts = 0
        self._last_flush = time.monotonic()
        for path in self.part_files():
            self.n_parts = max(self.n_parts, _part_no(path) + 1)
            for row in pd.read_parquet(path).to_dict("records"):
                if row["key"] not in self.rows or not self.done(row["key"]):
                    self.rows[row["key"]] = row

    def part_files(self) -> list:
        return sorted(glob.glob(os.path.join(self.parts_dir, PART_GLOB)),
                      key=lambda p: (_part_no(p), p))

    def done(self, key) -> bool:
        """Stored without an error: a rerun need not run it again."""
        row = self.rows.get(key)
        return row is not None and not _has_error(row)

    def add(self, row: dict) -> None:
        self.rows[row["key"]] = row
        self.pending.append(row)
        if len(self.pending) >= self.batch or time.monotonic() - self._last_flush >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        if not self.pending:
            return
        path = os.path.join(self.parts_dir, f"part-{self.n_parts:05d}-{os.getpid()}.parquet")
        # straight to Arrow, column by column (the rows' keys in order of appearance): what
        # pandas' to_parquet writes, read back the same, at half its CPU (~10 ms a part)
        import pyarrow as pa
        import pyarrow.parquet as pq
        names = list(dict.fromkeys(k for row in self.pending for k in row))
        pq.write_table(pa.table({k: [row.get(k) for row in self.pending] for k in names}),
                       path + ".tmp")
        os.replace(path + ".tmp", path)
        self.n_parts += 1
        self.pending = []
        self._last_flush = time.monotonic()
        self.on_flush(path)

    def on_flush(self, path: str) -> None:
        """Called after each part is on disk (a hook for tests and progress)."""

    def stored(self) -> pd.DataFrame:
        """Every row on disk, in the order the parts were written."""
        files = self.part_files()
        if not files:
            return pd.DataFrame()
        return pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)


def _part_no(path: str) -> int:
    m = re.search(r"part-(\d+)[^/]*\.parquet$", path)
    return int(m.group(1)) if m else -1


def _has_error(row: dict) -> bool:
    e = row.get("error")
    return e is not None and not (isinstance(e, float) and e != e)


def table(store: Store, keys: list, columns: list | None = None) -> pd.DataFrame:
    """The rows of `keys` in that order (one row per entry; 'point' is the position), read
    back from the parts, so a resumed study and an uninterrupted one give the same frame."""
    store.flush()
    df = store.stored()
    if df.empty:
        return df
    # a retried run's new row (a later part) replaces the failed one
    df = df.drop_duplicates("key", keep="last").set_index("key", drop=False)
    out = df.loc[keys].reset_index(drop=True)
    out["point"] = range(len(out))
    if columns:
        first = [c for c in columns if c in out.columns]
        out = out[first + [c for c in out.columns if c not in first]]
    return out


def write_table(df: pd.DataFrame, out_dir: str, csv: bool = False) -> dict:
    paths = {"parquet": os.path.join(out_dir, "results.parquet")}
    df.to_parquet(paths["parquet"], engine="pyarrow", index=False)
    if csv:
        paths["csv"] = os.path.join(out_dir, "results.csv")
        df.to_csv(paths["csv"], index=False, float_format="%.17g")
    return paths


def read_csv(path: str) -> pd.DataFrame:
    """A results.csv back as a frame (for checks against results.parquet). The provenance
    columns are text: a short commit id such as 5052e44 otherwise reads as the float 5.052e47."""
    return pd.read_csv(path, float_precision="round_trip",
                       dtype={"version": str, "git_describe": str, "git_commit": str})
