"""The analysis series of a log, put together from its rig_truth batches (lcmlog.load).

Batches go in sample order by first_index. A repeat (the first_index and the values of a
batch already taken) is dropped and counted; a batch that shares samples with one already
taken but not its values overlaps it: it is dropped, counted, and never overwrites the
taken one (the log is then incomplete: logcheck.completeness). Memory is bounded by the
file's size whatever first_index claims (logcheck.series_span)."""

from __future__ import annotations

from dataclasses import dataclass, field

from satmd_tools._lazy import numpy as np

from . import logcheck
from ..errors import RunDataError


@dataclass
class Series:
    cols: dict                    # column -> float array over the whole index span
    have: np.ndarray              # sample received (else NaN until interpolated)
    seq: np.ndarray               # each kept batch's frame sequence number
    t_end: np.ndarray             # each kept batch's last sample time
    counts: dict = field(default_factory=dict)


def gaps(have: np.ndarray) -> list:
    """[(first missing index, length)] of each run of missing samples."""
    edges = np.diff(np.concatenate(([0], (~have).astype(np.int8), [0])))
    first = np.flatnonzero(edges == 1)
    end = np.flatnonzero(edges == -1)
    return [(int(a), int(b - a)) for a, b in zip(first, end)]


class _Rows:
    """Batch number over all groups -> its values, to compare two batches."""

    def __init__(self, groups, columns):
        self.groups, self.columns = groups, columns
        self.starts = np.cumsum([0] + [len(g["n"]) for g in groups])

    def row(self, i):
        gi = int(np.searchsorted(self.starts, i, side="right") - 1)
        g, j = self.groups[gi], int(i - self.starts[gi])
        return [g[c][j] for c in self.columns]

    def same(self, a, b) -> bool:
        return all(x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
                   for x, y in zip(self.row(a), self.row(b)))


def select(groups, columns, first, n):
    """(keep mask, repeats, overlapping batches, their samples) over all batches in file
    order (the first written of overlapping ones is kept)."""
    _, first_seen = np.unique(first, return_index=True)
    keep = np.zeros(first.size, dtype=bool)
    keep[first_seen] = True
    rows = _Rows(groups, columns)
    kept_at = dict(zip(first[first_seen].tolist(), first_seen.tolist()))
    duplicates = overlaps = overlap_samples = 0
    for i in np.flatnonzero(~keep):
        j = kept_at[int(first[i])]
        if n[i] == n[j] and rows.same(i, j):
            duplicates += 1
        else:
            overlaps += 1
            overlap_samples += int(n[i])
    idx = np.flatnonzero(keep)
    drop = logcheck.overlaps(first[idx], n[idx])
    keep[idx[drop]] = False
    return (keep, duplicates, overlaps + int(drop.sum()),
            overlap_samples + int(n[idx[drop]].sum()))


def batch_rate(path, groups, info) -> float:
    """The batches' analysis rate: one finite positive value for all, run_info's if it
    gives one."""
    rates = np.unique(np.concatenate([g["analysis_rate_hz"] for g in groups]))
    for r in rates[:3]:
        logcheck.number(f"'{path}'", "rig_truth.analysis_rate_hz", float(r), 0.0, 1e9)
    if rates.size > 1 or (info.analysis_rate_hz and rates[0] != info.analysis_rate_hz):
        raise RunDataError(f"'{path}': rig_truth.analysis_rate_hz = "
                           f"{', '.join(f'{r:g}' for r in rates[:4])} Hz; allowed: one rate, "
                           f"run_info's {info.analysis_rate_hz:g} Hz")
    return float(rates[0])


def assemble(path, groups, columns, file_size) -> Series:
    """The series over the kept batches' index span, samples not received NaN."""
    first = np.concatenate([g["first_index"] for g in groups]).astype(np.int64)
    n_all = np.concatenate([np.full(len(g["n"]), g["t_s"].shape[1]) for g in groups])
    keep, duplicates, overlaps, overlap_samples = select(groups, columns, first, n_all)
    base = int(first[keep].min())
    n_total = int((first[keep] + n_all[keep]).max() - base)
    logcheck.series_span(f"'{path}'", base, n_total, int(n_all[keep].sum()), file_size)
    cols = {c: np.full(n_total, np.nan) for c in columns}
    have = np.zeros(n_total, dtype=bool)
    seq_b, tend_b = [], []
    at = 0
    for g in groups:
        k, n = g["t_s"].shape
        sel = keep[at:at + k]
        at += k
        pos = ((g["first_index"][sel].astype(np.int64) - base)[:, None] + np.arange(n)).ravel()
        for c in columns:
            cols[c][pos] = g[c][sel].ravel()
        have[pos] = True
        seq_b.append(g["seq"][sel])
        tend_b.append(g["t_s"][sel][:, -1])
    logcheck.columns(f"'{path}'", cols, have)
    counts = dict(truth_batches=int(keep.sum()), truth_duplicates_dropped=duplicates,
                  truth_overlaps=overlaps, truth_overlap_samples=overlap_samples,
                  first_index=base, batch_samples=int(n_all.max()))
    return Series(cols, have, np.concatenate(seq_b), np.concatenate(tend_b), counts)
