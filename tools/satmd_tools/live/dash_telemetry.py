"""The dashboard bridge's telemetry (satmd_tools.live.dash_bridge runs it): rig_truth turned
into decimated plot samples and spans as `analyze --follow` cuts them, with the spectrum and
FRM of each span; ctrl_status and the changes, from LCM or from the CAN interface."""

from __future__ import annotations

import bisect
import itertools
import json
import math
import socket
import struct
import time

import numpy as np

from . import lcm_follow
from ..analysis.frm import welch_densities

PLOT_HZ = 250.0      # samples per second sent for the scrolling plots
ON_WINDOW_S = 0.5    # the ON share: fraction of the last 0.5 s commanded above 5 V


# the plot samples' decimals (t in s, x in um, a in m/s^2, command in V, ON share in %)
SAMPLE_DIGITS = {"t": 5, "x_um": 4, "a_mps2": 5, "cmd_V": 3, "on_pct": 2}
_SAMPLE_FMT = {k: f"%.{d}f".__mod__ for k, d in SAMPLE_DIGITS.items()}


def samples_line(buf: dict) -> str:
    """The samples event as one JSON line, each value with its SAMPLE_DIGITS decimals:
    string formatting in C instead of round() per value and the JSON encoder (half the
    flush's cost on the VM's emulated CPU). A NaN or an infinity goes as null."""
    parts = [",".join(map(_SAMPLE_FMT[k], vs)) for k, vs in buf.items()]
    if any("n" in p for p in parts):  # "nan", "inf" (a digit never formats an n): null
        return json.dumps({"ev": "samples", **{
            k: [round(v, SAMPLE_DIGITS[k]) if math.isfinite(v) else None for v in vs]
            for k, vs in buf.items()}})
    return '{"ev": "samples", ' + ", ".join(f'"{k}": [{p}]' for k, p in zip(buf, parts)) + "}"


def clean(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v



def spectrum(t, x, force, k_Npm=None):
    """Amplitude spectral density of x [um/sqrt(Hz)] and, where the force has power, the
    frequency response |X/F| (normalised by k when known) of one span."""
    if len(t) < 64:
        return None
    fs = (len(t) - 1) / (t[-1] - t[0])
    n = int(min(len(t), 2 ** int(math.log2(len(t)))))
    nseg = min(n, 4096)
    # one pass over the segments for the three spectra (numpy only: the bridge runs where
    # scipy is not, the test VM's guest)
    f, pff, pxx, pfx = welch_densities(force, x, fs, nseg)
    keep = (f > 0) & (f <= 100.0)
    sel = keep & (pff > 5e-2 * pff.max()) if pff.max() > 0 else keep & False
    h = np.abs(pfx[sel] / pff[sel]) * (k_Npm or 1.0)
    return {"f_hz": f[keep].round(3).tolist(),
            "x_asd": (1e6 * np.sqrt(pxx[keep])).tolist(),
            "frm_f_hz": f[sel].round(3).tolist(), "frm": h.tolist(),
            "frm_unit": "x k / F" if k_Npm else "m/N", "fs_hz": fs}


# rig_truth's encoding (msgs/rig_truth.lcm, big-endian after the 8-byte fingerprint):
# utime, seq, first_index (int64), analysis_rate_hz (double), n (int32), nine columns of n
# doubles (t_s, force_N, x_m, xd_mps, xa_m, xad_mps, damper_force_N, cmd_V, f_exc_hz), crc32
# (int32): 48 + 72 n bytes. The columns the bridge uses (xa_m, xad_mps, damper_force_N skipped):
_TRUTH_STRUCTS = {}
_TRUTH_USED = ("t_s", "force_N", "x_m", "xd_mps", "cmd_V", "f_exc_hz")


def _truth_struct(n: int) -> struct.Struct:
    s = _TRUTH_STRUCTS.get(n)
    if s is None:
        s = _TRUTH_STRUCTS[n] = struct.Struct(f">8s3qdi{4 * n}d{24 * n}x{2 * n}di")
    return s


def decode_truths(raws, fingerprint, decode_one=None) -> list:
    """Raw rig_truth messages -> one batch each, {"first_index": int, "rate": Hz, "n": n,
    column: n values}: one struct.unpack per message (the same values as the generated
    decoder, without its per-field cost). A message whose fingerprint or size does not fit
    goes through decode_one (the generated decoder, which raises on it) or is dropped."""
    out = []
    for raw in raws:
        size = len(raw)
        n = (size - 48) // 72
        if n > 0 and (size - 48) % 72 == 0 and raw[:8] == fingerprint:
            v = _truth_struct(n).unpack(raw)
            if v[5] == n:
                b = {k: v[6 + c * n:6 + (c + 1) * n] for c, k in enumerate(_TRUTH_USED)}
                b.update(first_index=v[3], rate=v[4], n=n)
                out.append(b)
                continue
        try:  # what does decode, as the generated code would
            m = decode_one(raw) if decode_one else None
        except Exception:
            m = None
        if m is not None and m.n > 0:
            out.append(_batch_of(m))
    return out


def _batch_of(m) -> dict:
    """One decoded rig_truth (or anything with its fields) as a batch."""
    b = {k: [float(x) for x in getattr(m, k)] for k in _TRUTH_USED}
    b.update(first_index=int(m.first_index), rate=float(m.analysis_rate_hz), n=int(m.n))
    return b


class Telemetry:
    """rig_truth -> decimated plot samples and spans; ctrl_status; ctrl_param_change.

    Per rig_truth message only its bytes are kept (truth_raw); each flush decodes them (one
    struct.unpack each), cuts the spans as `analyze --follow` does and computes the plot
    samples in one pass. Plain Python, no numpy, on this path: a batch is tens to hundreds
    of samples, where numpy's cost per call dominates (67 ms a flush on the test VM's CPU)."""

    def __init__(self, out, span_s: float):
        self.out, self.span_s = out, span_s
        self.spans = lcm_follow.Spans(span_s)
        self.force = []  # beside Spans' columns, for the spectrum / FRM
        self.pending = []       # rig_truth messages not yet turned into plot samples
        self.buf = {k: [] for k in ("t", "x_um", "a_mps2", "cmd_V", "on_pct")}
        self.prev = None        # (t, xd) of the last sample: the acceleration across batches
        self.on_t = []          # times of the samples of the last ON_WINDOW_S (ON share)
        self.on_c = [0]         # on_c[i + 1] - on_c[i]: sample i ON (commanded above 5 V)
        self.raw = []           # rig_truth messages as received, not yet decoded
        self.n_raw = 0          # rig_truth messages received (the heartbeat's count)
        self.fingerprint = b""  # rig_truth's (main() sets it)
        self.decode_one = None  # the generated decoder, for a message that does not fit
        self.status = None      # (law name, w) of the newest status
        self.in_force = {}
        self.changed = []
        self.n_spans = 0
        self.last_status_t = 0.0
        self.k_Npm = None

    def truth_raw(self, data: bytes):
        self.raw.append(data)
        self.n_raw += 1

    def truth(self, m):  # one decoded rig_truth (or an object with its fields)
        if m.n <= 0:
            return
        self._batch(_batch_of(m))

    def _decode(self):
        raws, self.raw = self.raw, []
        for b in decode_truths(raws, self.fingerprint, self.decode_one) if raws else ():
            self._batch(b)

    def _batch(self, b):
        """One message: Spans.add's bookkeeping, with the force kept for the spectrum."""
        sp = self.spans
        if sp.last_index is not None and b["first_index"] != sp.last_index:
            sp.gaps += 1
        sp.last_index = b["first_index"] + b["n"]
        self.pending.append(b)
        for key, v in sp.cols.items():
            v.extend(b[key])
        self.force.extend(b["force_N"])
        tt = sp.cols["t_s"]
        if len(tt) >= 3 and tt[-1] - tt[0] >= self.span_s:
            fig = self._cut()
            if fig is not None:
                self._finish(fig)

    def drain(self):
        """The pending messages -> plot samples in buf (PLOT_HZ of them a second; acceleration
        = d(velocity)/dt; ON share of the last ON_WINDOW_S). Per sample only list work done in
        C (the ON flags, their running count); the rest per plotted sample."""
        self._decode()
        bs, self.pending = self.pending, []
        if not bs:
            return
        rate = bs[-1]["rate"]
        step = max(1, int(round(rate / PLOT_HZ))) if rate > 0 else 1
        bt, bx, ba, bc, bo = (self.buf[k] for k in ("t", "x_um", "a_mps2", "cmd_V", "on_pct"))
        on_t, on_c = self.on_t, self.on_c  # the ON window's times and running count of ON
        prev = self.prev
        for b in bs:
            ts, xd, cmd, x = b["t_s"], b["xd_mps"], b["cmd_V"], b["x_m"]
            base = len(on_t)
            on_t.extend(ts)
            on_c.extend(itertools.accumulate((c > 5.0 for c in cmd), initial=on_c[-1]))
            on_c.pop(base)  # (accumulate's initial value is the last count already there)
            for j in range((-b["first_index"]) % step, len(ts), step):
                t = ts[j]
                p = base + j
                # ON share: commanded above 5 V in the ON_WINDOW_S up to this sample
                lo = bisect.bisect_left(on_t, t - ON_WINDOW_S)
                share = 100.0 * (on_c[p + 1] - on_c[lo]) / max(1, p + 1 - lo)
                pt, pxd = (ts[j - 1], xd[j - 1]) if j else (prev if prev else (t, xd[j]))
                dt = t - pt
                bt.append(t)
                bx.append(1e6 * x[j])
                ba.append((xd[j] - pxd) / dt if dt > 0 else 0.0)
                bc.append(cmd[j])
                bo.append(share)
            prev = (ts[-1], xd[-1])
        self.prev = prev
        lo = bisect.bisect_left(on_t, on_t[-1] - ON_WINDOW_S)
        if lo > 0:  # the window only (the counts stay absolute: differences are what count)
            del on_t[:lo]
            del on_c[:lo]

    def _cut(self):
        cols = {k: np.asarray(v, dtype=float) for k, v in self.spans.cols.items()}
        force = np.asarray(self.force, dtype=float)
        self.force = []
        fig = self.spans.cut()
        # the spectrum of a span long enough for a few Hz of resolution
        if fig is not None and force.size == cols["t_s"].size and \
                fig["t_to_s"] - fig["t_from_s"] >= 1.0:
            sp = spectrum(cols["t_s"], cols["x_m"], force, self.k_Npm)
            if sp is not None:
                self.out(ev="spectrum", t_from_s=fig["t_from_s"], t_to_s=fig["t_to_s"], **sp)
        return fig

    def _finish(self, fig):
        if self.status is not None:
            fig.update(law=self.status[0], w_per_s=self.status[1])
        fig.update(self.in_force)
        fig["gaps"] = self.spans.gaps
        if self.changed:
            fig["changed"], self.changed = self.changed, []
        self.n_spans += 1
        fig["n"] = self.n_spans
        self.out(ev="span", **{k: clean(v) for k, v in fig.items()})

    def change(self, m):
        self.changed_to(lcm_follow._change(m))

    def changed_to(self, c: dict):
        """A change the controller made: the span so far ran with the old value."""
        self.drain()
        fig = self._cut()
        if fig is not None:
            self._finish(fig)
        if c["key"] in ("law", "w_per_s"):
            self.in_force[c["key"]] = c["new"]
        self.changed.append(c)
        self.out(ev="change", **c)

    def _status_due(self) -> bool:
        now = time.monotonic()
        if now - self.last_status_t < 0.1:
            return False
        self.last_status_t = now
        return True

    def ctrl_status(self, m):
        self.status = (lcm_follow._law_name(m.law), float(m.w_per_s))
        self.in_force.clear()
        if not self._status_due():
            return
        self.out(ev="status", law=lcm_follow._law_name(m.law), w_per_s=float(m.w_per_s),
                 auto_f_hz=float(getattr(m, "auto_f_hz", 0.0)),
                 auto_w_per_s=float(getattr(m, "auto_w_per_s", 0.0)),
                 cmd_on_V=float(m.cmd_on_V), step=int(m.step), on=bool(m.on),
                 failsafe_latched=bool(m.failsafe_latched), writer_id=int(m.writer_id),
                 params_accepted=int(m.params_accepted), params_rejected=int(m.params_rejected),
                 writes_denied=int(m.writes_denied), param_changes=int(m.param_changes),
                 frames_lost=int(m.frames_lost), steps_failsafe=int(m.steps_failsafe),
                 overruns=int(m.overruns), jitter_p99_us=clean(float(m.jitter_p99_us)),
                 rt_note=m.rt_note, last_reject=m.last_reject)

    def can_status(self, law: str, w: float, flags: int, changes: int):
        """CTRL_STATUS of a loop over CAN (law, w and the step's flags: the automatic law's
        estimate, the step and the counters are not on that frame)."""
        self.status = (law, w)
        self.in_force.clear()
        if not self._status_due():
            return
        self.out(ev="status", law=law, w_per_s=clean(w), auto_f_hz=None, auto_w_per_s=None,
                 step=None, on=bool(flags & 0x01), failsafe_latched=bool(flags & 0x08),
                 writer_id=None, param_changes=changes, steps_failsafe=None, bus="CAN")

    def flush(self):
        self.drain()
        if self.buf["t"]:
            line = getattr(self.out, "line", None)
            if line is not None:  # the samples written out at their precision, in one go
                line(samples_line(self.buf))
            else:
                self.out(ev="samples", **{k: [round(v, SAMPLE_DIGITS[k]) for v in vs]
                                          for k, vs in self.buf.items()})
            self.buf = {k: [] for k in self.buf}


class CanTelemetry:
    """A `live --can` loop's controller side from its CAN interface: CTRL_STATUS (law, w,
    flags) and the CTRL_PARAM_CHANGE pairs (old, new) of every change, from any sender. A
    raw socket of its own (every socket gets every frame), read without blocking from the
    bridge's select loop; frames that fail their E2E check are counted and skipped."""

    def __init__(self, iface: str, tel: Telemetry):
        from .can_config import open_bus
        from ..bus import can_wire
        self.db, self.tel, self.cw = can_wire.load_db(), tel, can_wire
        if "CTRL_STATUS" not in self.db.ids or "CTRL_STATUS" not in self.db.data_ids:
            raise can_wire.WireError(f"{can_wire.dbc_path()}: no CTRL_STATUS")
        self.status_id, self.change_id = self.db.ids["CTRL_STATUS"], self.db.ids["CTRL_PARAM_CHANGE"]
        self.bus = open_bus(iface, [self.status_id, self.change_id])
        self.bus.s.setblocking(False)
        self.laws = self.db.tables.get(("CTRL_STATUS", "law"), {})
        self.half = {}           # (index, sender, token) -> old value
        self.n_changes = 0
        self.bad = 0

    def fileno(self) -> int:
        return self.bus.s.fileno()

    def handle(self):
        while True:
            try:
                raw = self.bus.s.recv(16)
            except (BlockingIOError, socket.timeout):
                return
            can_id, dlc, data = struct.unpack("=IB3x8s", raw[:16])
            can_id &= 0x1FFFFFFF
            data = data[:dlc]
            if can_id == self.status_id:
                if len(data) != 8 or self.cw.crc8_p2(
                        data, self.db.data_ids["CTRL_STATUS"] + (data[1] & 0xF)) != data[0]:
                    self.bad += 1
                    continue
                law = self.laws.get(data[2], str(data[2]))
                w = struct.unpack("<f", data[4:8])[0]
                self.tel.can_status(law, float(w), data[3], self.n_changes)
            elif can_id == self.change_id:
                f = self.cw.decode(self.db, can_id, data)
                if f is None:
                    self.bad += 1
                    continue
                k = (f.second, f.sender, f.token)
                if f.first & 1 == 0:
                    self.half[k] = f.value
                    continue
                old = self.half.pop(k, None)
                e = next((x for x in self.db.entries if x.index == f.second), None)
                key = e.key if e else str(f.second)
                shown = lambda v: e.values[int(v)] if e and e.values and v is not None and \
                    float(v).is_integer() and 0 <= v < len(e.values) else v
                self.n_changes += 1
                self.tel.changed_to({"key": key, "old": shown(old), "new": shown(f.value),
                                     "sender": f.sender, "request_id": f"token {f.token}",
                                     "step": None, "source": "CAN"})
