"""Reading an lcm-logger log of a run into RunData (`./satmd analyze LOG.lcm`).

With the Python types lcm-gen generates into build/msgs/python (or $SATMD_LCMTYPES_PY);
messages are recognised by their type fingerprint, not by channel name. A log must hold
rig_truth (batches of the true states, indexed by first_index) and run_info (the final one
preferred); ctrl_status, if present, gives the controller's counters. The file is read by
eventlog (every length checked), every field used is checked (logcheck), the batches put
in sample order (truthseries) with repeats and conflicting overlaps dropped, and gaps up
to MAX_INTERP_GAP_SAMPLES interpolated, each counted in meta["log"]; a longer gap refuses
the log unless allow_gaps (then with a warning).
"""

from __future__ import annotations

import math
import os
import sys
import zlib

from satmd_tools._lazy import numpy as np

from .. import binaries
from . import eventlog, logcheck, rundata
from ..params import paramtable
from .rundata import RunDataError

MAX_INTERP_GAP_SAMPLES = 16   # 8 ms at 2 kHz: linear interpolation is exact to < 0.01 %
_NEEDED = ("rig_truth", "run_info", "ctrl_status", "ctrl_param_change")
LEGACY = ("rig_truth", "run_info", "ctrl_status")  # types whose wire version 1 still reads


def crc_ok(payload: bytes) -> bool:
    """A version-2 rig_truth / run_info payload whose last field (crc32, 4 bytes) is the
    CRC-32 of everything before it (msgs/rig_truth.lcm)."""
    return len(payload) >= 12 and zlib.crc32(payload[:-4]) == int.from_bytes(payload[-4:], "big")
TRUTH_COLUMNS = rundata.COLUMNS + ("f_exc_hz",)


def types_dir() -> str:
    return os.environ.get("SATMD_LCMTYPES_PY",
                          os.path.join(binaries.build_dir(), "msgs", "python"))


def lcm_types(*names):
    """The generated satmd LCM classes named (e.g. "ctrl_params", "ctrl_config_ack"), in
    that order; RunDataError when the build has not generated them."""
    load_types()  # puts the types' directory on sys.path, or explains why not
    import importlib
    return tuple(getattr(importlib.import_module(f"satmd.{n}"), n) for n in names)


def load_types(legacy: bool = False):
    """{fingerprint bytes: class} of the generated satmd LCM types; with legacy also the
    wire-version-1 types of msgs/legacy (marked, see is_legacy), for reading old logs."""
    d = types_dir()
    if not os.path.isfile(os.path.join(d, "satmd", "rig_truth.py")):
        raise RunDataError(f"the generated LCM Python types are not in '{d}' "
                           f"(run `make build`, or set SATMD_LCMTYPES_PY)")
    if d not in sys.path:
        sys.path.insert(0, d)
    import importlib
    out = {}
    for name in ("rig_truth", "run_info", "ctrl_status", "sensor_frame", "damper_cmd",
                 "ctrl_params", "ctrl_param_change", "ctrl_config_ack"):
        try:
            mod = importlib.import_module(f"satmd.{name}")
        except ImportError:
            continue  # a type this log reader does not need may not exist (yet)
        cls = getattr(mod, name)
        out[cls._get_packed_fingerprint()] = cls
    if not any(c.__name__ == "rig_truth" for c in out.values()):
        raise RunDataError(f"'{d}': no satmd.rig_truth type")
    for name in LEGACY if legacy else ():  # wire version 1 (msgs/legacy): old logs still read, with a warning
        try:
            cls = getattr(importlib.import_module(f"satmd_v1.{name}"), name)
        except (ImportError, AttributeError):
            continue
        if cls._get_packed_fingerprint() not in out:
            cls._satmd_legacy = True
            out[cls._get_packed_fingerprint()] = cls
    return out


def is_legacy(cls) -> bool:
    return getattr(cls, "_satmd_legacy", False)


def by_name(by_fp: dict, name: str, legacy: bool = False):
    for cls in by_fp.values():
        if cls.__name__ == name and is_legacy(cls) == legacy:
            return cls
    if legacy:
        return None
    raise RunDataError(f"no generated LCM type '{name}'")


def _status_dict(msg) -> dict:
    return {k: getattr(msg, k) for k in msg.__slots__}


def _epochs(settings, seq, t_end) -> list:
    """Spans of rig time over which the controller's (law, w) stayed the same, from the
    ctrl_status stream: [{"t_from_s", "law", "w_per_s"}], times of the frames they name
    (seq, t_end: each truth batch's frame sequence number and last sample time)."""
    seq = np.asarray(seq, dtype=float)
    t_end = np.asarray(t_end, dtype=float)
    ok = np.isfinite(t_end)
    order = np.argsort(seq[ok])
    seq, t_end = seq[ok][order], t_end[ok][order]
    try:  # law names: the controller's parameter table
        laws = paramtable.enum_values("law")
    except paramtable.TableError as e:
        raise RunDataError(f"naming the laws in ctrl_status: {e}") from None
    out = []
    prev_seq = None
    for last_seq, law, w in sorted(settings):
        if last_seq < 0 or seq.size == 0:
            continue
        name = laws[law] if 0 <= law < len(laws) else law
        if out and (out[-1]["law"], round(out[-1]["w_per_s"], 6)) == (name, round(w, 6)):
            prev_seq = last_seq
            continue
        # the change happened after the previous status and by this one: the span starts
        # at the earlier bound (the settling time skipped after it covers the rest)
        at = prev_seq if (out and prev_seq is not None) else last_seq
        out.append({"t_from_s": float(np.interp(at, seq, t_end)), "law": name, "w_per_s": w})
        prev_seq = last_seq
    return out


_NP_TYPES = {"int8_t": ">i1", "int16_t": ">i2", "int32_t": ">i4", "int64_t": ">i8",
             "float": ">f4", "double": ">f8", "boolean": ">i1", "byte": ">u1"}


def _decode_many(cls, payloads, counts) -> list:
    """Decode many messages of one generated LCM type: [{field: array}] per payload size,
    scalars shape (k,), 1-D array fields shape (k, n). The payloads of one size are viewed
    as one numpy record array laid out from the generated class's own metadata, its first
    checked field by field against cls.decode; a type that is not flat or any mismatch
    falls back to cls.decode per message."""
    groups = {}
    for pl in payloads:
        groups.setdefault(len(pl), []).append(pl)
    out = []
    for size, pls in groups.items():
        try:
            out.append(_decode_group_fast(cls, size, pls))
        except Exception:  # not flat, mismatch, or a corrupt first payload: one by one
            out.extend(_decode_group_slow(cls, pls, counts))
    return out


def _decode_group_fast(cls, size, pls) -> dict:
    first = cls.decode(pls[0])
    fields = [("_fingerprint", ">u8")]
    for name, tn, dim in zip(cls.__slots__, cls.__typenames__, cls.__dimensions__):
        t = _NP_TYPES[tn]                      # KeyError: not a flat type
        if dim is None:
            fields.append((name, t))
        elif len(dim) == 1:
            d = dim[0]
            count = int(getattr(first, d)) if isinstance(d, str) else int(d)
            fields.append((name, t, (count,)))
        else:
            raise ValueError("multi-dimensional array")
    dt = np.dtype(fields)
    if dt.itemsize != size:
        raise ValueError("size mismatch")
    rec = np.frombuffer(b"".join(pls), dtype=dt)
    for name, _, dim in zip(cls.__slots__, cls.__typenames__, cls.__dimensions__):
        if not np.array_equal(np.asarray(getattr(first, name), dtype=float),
                              rec[name][0].astype(float), equal_nan=True):
            raise ValueError(f"field {name} differs from the generated decoder")
        if dim is not None and isinstance(dim[0], str):
            if np.any(rec[dim[0]] != rec[dim[0]][0]):
                raise ValueError("array lengths differ within one payload size")
    return {name: rec[name] for name in cls.__slots__}


def _decode_group_slow(cls, pls, counts) -> list:
    by_n = {}
    for pl in pls:
        try:
            m = cls.decode(pl)
        except Exception:  # generated decode raises ValueError / struct.error
            counts["decode_errors"] += 1
            continue
        by_n.setdefault(m.n, []).append(m)
    return [{name: np.array([getattr(m, name) for m in ms]) for name in cls.__slots__}
            for ms in by_n.values()]


def _status_ok(msg) -> bool:
    """A ctrl_status whose law and w_per_s can name a controller setting."""
    return (math.isfinite(msg.w_per_s) and 0 <= msg.law < 16 and msg.last_seq >= -1)


class _Events:
    """What one pass over a log's events keeps: the truth payloads (decoded together
    later), the run_info records, the controller's settings and the tallies."""

    def __init__(self, path, by_fp):
        self.path = path
        self.by_fp = by_fp
        self.truth_cls = by_name(by_fp, "rig_truth")
        self.truth_v1_cls = by_name(by_fp, "rig_truth", legacy=True)
        self.truth_v1 = []     # version-1 payloads (no CRC)
        self.legacy = set()    # the version-1 types met
        self.info_crc_errors = 0
        self.wanted = {fp: c for fp, c in by_fp.items() if c.__name__ in _NEEDED}
        self.counts = {"events": 0, "unknown_type": 0, "decode_errors": 0,
                       "by_channel": {}, "by_type": {}}
        self.truth_payloads = []
        self.info_final = self.info_last = self.status_last = self.status_first = None
        self.info_start = False
        self.settings = []  # (last_seq, law, w_per_s) of each valid ctrl_status
        self.changes = []   # (ctrl_param_change, truth batches logged before it)
        self.tally = {}

    def read(self, path):
        # once per event (300k for a 200 s closed loop): kept lean. Events are tallied per
        # (channel, fingerprint) and only the types needed here are looked at.
        tally, wanted, truth_cls = self.tally, self.wanted, self.truth_cls
        for channel, data in eventlog.events(path, self.counts):
            key = (channel, data[:8])
            tally[key] = tally.get(key, 0) + 1
            cls = wanted.get(key[1])
            if cls is truth_cls:
                self.truth_payloads.append(data)  # decoded all at once later
            elif cls is not None and cls is self.truth_v1_cls:
                self.truth_v1.append(data)
            elif cls is not None:
                self.take(cls, data)
        self.count()
        if self.truth_v1:
            self.legacy.add("rig_truth")
            if self.truth_payloads:
                raise RunDataError(f"'{path}': rig_truth of wire versions 1 ({len(self.truth_v1)}"
                                   f" batches) and 2 ({len(self.truth_payloads)}) in one log; "
                                   f"allowed: one run's log, of one version")
            self.truth_cls, self.truth_payloads = self.truth_v1_cls, self.truth_v1

    def take(self, cls, data):
        if is_legacy(cls):
            self.legacy.add(cls.__name__)
        elif cls.__name__ == "run_info" and not crc_ok(data):
            self.info_crc_errors += 1  # a corrupt record: skipped, the log incomplete
            return
        try:
            msg = cls.decode(data)
        except Exception:  # generated decode raises ValueError / struct.error
            self.counts["decode_errors"] += 1
            return
        if cls.__name__ == "run_info":
            logcheck.run_info(f"'{self.path}'", msg)
            self.info_last = msg
            if msg.is_final:
                self.info_final = msg
            elif msg.sim_s == 0.0:
                self.info_start = True
        elif cls.__name__ == "ctrl_param_change":
            self.changes.append((msg, len(self.truth_payloads) + len(self.truth_v1)))
        elif not _status_ok(msg):
            self.counts["status_invalid"] = self.counts.get("status_invalid", 0) + 1
        else:
            self.status_last = msg
            self.status_first = self.status_first or msg
            self.settings.append((msg.last_seq, int(msg.law), float(msg.w_per_s)))

    def count(self):
        c = self.counts
        for (channel, fp), k in self.tally.items():
            c["events"] += k
            c["by_channel"][channel] = c["by_channel"].get(channel, 0) + k
            cls = self.by_fp.get(fp)
            if cls is None:
                c["unknown_type"] += k
            else:
                c["by_type"][cls.__name__] = c["by_type"].get(cls.__name__, 0) + k


def _read_events(path) -> _Events:
    rundata.check_readable(path)
    evs = _Events(path, load_types(legacy=True))
    try:
        evs.read(path)
    except OSError as e:
        raise RunDataError(f"cannot read '{path}' as an LCM log: {e.strerror or e}") from None
    if evs.info_final is None and evs.info_last is None:
        bad = (f", {evs.info_crc_errors} failing their CRC-32 (corrupt)"
               if evs.info_crc_errors else "")
        raise RunDataError(f"'{path}': no run_info message ({evs.counts['events']} events"
                           f"{bad}): cannot tell the model or the primary stiffness k_Npm")
    return evs


def _check_truth_crc(path, evs, allow_partial) -> list:
    """The version-2 truth payloads whose CRC-32 holds; a corrupt one is an error naming it
    (which batch, its samples) unless allow_partial (then dropped and counted)."""
    pls = evs.truth_payloads
    if "rig_truth" in evs.legacy:
        return pls
    ok = [crc_ok(p) for p in pls]
    bad = [i for i, good in enumerate(ok) if not good]
    evs.counts["truth_crc_errors"] = len(bad)
    if bad and not allow_partial:
        i = bad[0]
        try:
            m = evs.truth_cls.decode(pls[i])
            what = (f"seq {m.seq}, samples {m.first_index} .. {m.first_index + m.n - 1}")
        except Exception:  # the corruption may be in the lengths too
            what = "its fields do not decode"
        raise RunDataError(
            f"'{path}': {len(bad)} of {len(pls)} rig_truth batches fail their CRC-32 (the "
            f"first: batch {i}, {what}, CRC 0x{zlib.crc32(pls[i][:-4]):08x}, recorded "
            f"0x{int.from_bytes(pls[i][-4:], 'big'):08x}): the log is corrupt "
            f"(--allow-partial drops them and analyses the rest)")
    return [p for p, good in zip(pls, ok) if good]


def _fill_gaps(path, series, rate0, allow_gaps) -> tuple:
    """Interpolate the short gaps; (gaps, long gaps, longest). Long gaps are an error
    unless allow_gaps."""
    from . import truthseries
    cols, have = series.cols, series.have
    missing, n_total = int((~have).sum()), have.size
    gaps = truthseries.gaps(have)
    longest = max(gaps, key=lambda g: g[1]) if gaps else (0, 0)
    long_gaps = [g for g in gaps if g[1] > MAX_INTERP_GAP_SAMPLES]
    if long_gaps and not allow_gaps:
        i0, n = longest
        t0 = cols["t_s"][i0 - 1] if i0 > 0 else float("nan")
        raise RunDataError(
            f"'{path}': {missing} of {n_total} samples missing in {len(gaps)} gaps; "
            f"{len(long_gaps)} longer than {MAX_INTERP_GAP_SAMPLES} samples, the longest "
            f"{n} samples ({n / rate0:.3g} s after t = {t0:.2f} s): a sweep cannot be "
            f"reconstructed across them (the logger dropped messages; --allow-gaps "
            f"interpolates anyway)")
    if missing:
        idx = np.arange(n_total)
        for c in TRUTH_COLUMNS:
            cols[c][~have] = np.interp(idx[~have], idx[have], cols[c][have])
    return gaps, long_gaps, longest


def load(path: str, allow_gaps: bool = False, allow_partial: bool = False) -> rundata.RunData:
    from . import paramspans, truthseries  # a log's reading: not the LCM tools' start-up
    evs = _read_events(path)
    counts = evs.counts
    info = evs.info_final or evs.info_last
    truth = _check_truth_crc(path, evs, allow_partial)
    groups = [g for g in _decode_many(evs.truth_cls, truth, counts)
              if len(g["n"]) and g["t_s"].shape[1] > 0]
    if not groups:
        raise RunDataError(f"'{path}': no rig_truth samples ({counts['events']} events, "
                           f"channels {', '.join(counts['by_channel']) or 'none'})")
    rate_batch = truthseries.batch_rate(path, groups, info)
    series = truthseries.assemble(path, groups, TRUTH_COLUMNS, os.path.getsize(path))
    missing = int((~series.have).sum())
    gaps, long_gaps, longest = _fill_gaps(path, series, float(info.analysis_rate_hz or
                                                              rate_batch), allow_gaps)
    params = logcheck.params(f"'{path}': run_info.params_json",
                             logcheck.json_object(f"'{path}'", "run_info.params_json",
                                                  info.params_json))
    try:
        rig_counters = logcheck.json_object(path, "counters_json", info.counters_json)
    except RunDataError:
        rig_counters = {"unparsed": info.counters_json[:200]}
    rate = float(info.analysis_rate_hz or rate_batch)
    counts.update(series.counts, samples=series.have.size, samples_interpolated=missing,
                  gaps_allowed=bool(allow_gaps),
                  gaps=len(gaps), gaps_long=len(long_gaps), longest_gap_samples=int(longest[1]),
                  start_run_info=evs.info_start, final_run_info=evs.info_final is not None)
    meta = {"model": info.model, "transport": info.transport, "params": params,
            "k_Npm": info.k_Npm, "analysis_rate_hz": rate, "sim_rate_hz": info.sim_rate_hz,
            "ctrl_rate_hz": info.ctrl_rate_hz, "sim_s": info.sim_s, "wall_s": info.wall_s,
            "counters": rig_counters, "log": counts}
    if evs.status_last is not None:
        meta["ctrl_status"] = _status_dict(evs.status_last)
    if evs.settings:
        meta["ctrl_epochs"] = _epochs(evs.settings, series.seq, series.t_end)
    if evs.status_first is not None:
        meta["ctrl_start"] = paramspans.start_values(evs.status_first)
    if evs.changes:
        meta["param_changes"] = paramspans.changes(evs.changes, evs.truth_payloads,
                                                   evs.truth_cls, float(series.cols["t_s"][0]))
    counts["run_info_crc_errors"] = evs.info_crc_errors
    meta["wire_version"] = 1 if evs.legacy else 2
    warnings = []
    if evs.legacy:
        warnings.append(f"log of wire version 1 ({', '.join(sorted(evs.legacy))} without "
                        f"CRC-32): its integrity cannot be checked")
    if long_gaps:
        warnings.append(f"{len(long_gaps)} gaps longer than {MAX_INTERP_GAP_SAMPLES} "
                        f"samples (longest {longest[1]}) interpolated: the indices are "
                        f"not reliable")
    if warnings:
        meta["warnings"] = warnings
    return rundata.RunData(model=info.model or os.path.basename(path), columns=series.cols,
                           rate_hz=rate, k_Npm=float(info.k_Npm),
                           f_primary_hz=rundata._primary_freq(params, path), meta=meta,
                           source=path)
