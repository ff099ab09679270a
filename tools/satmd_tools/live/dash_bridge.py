"""The dashboard's bridge: runs inside the live loop's namespace, talks to the loop over its
LCM (and CAN, for a `live --can` loop), and to the dashboard's web server over its own
stdin / stdout, one JSON object per line (satmd_tools.live.dashboard starts it with `ip netns
exec`; nothing of the namespace's multicast leaves it, and the web server outside binds
127.0.0.1 only).

    python -m satmd_tools.live.dash_bridge [--can IFACE] [--sender ID] [--span S]

Out (stdout), at most every 50 ms:
    {"ev": "samples", "t": [...], "x_um": [...], "a_mps2": [...], "cmd_V": [...], "on_pct": [...]}
    {"ev": "status", ...ctrl_status: law, w_per_s, auto_f_hz, auto_w_per_s, counters}
    {"ev": "span", ...the figures `analyze --follow` prints for one span}
    {"ev": "spectrum", "f_hz": [...], "x_asd": [...], "frm_f_hz": [...], "frm": [...]}
    {"ev": "change", key, old, new, sender, request_id, step, source}
    {"ev": "ack", "cmd": id, ...the controller's answer (lcm_config.ack_dict), "ms": latency}
    {"ev": "config", "entries": [{key, value, unit, ...}], "pending": bool, "ms": ...}
In (stdin): {"cmd": id, "op": "get"|"set"|"save"|"load"|"defaults"|"reinit"|"rearm",
             "key": KEY, "value": V} ("get" without a key: the whole table).
Requests are sent as the authorised sender (--sender, $SATMD_SENDER or 1), one at a time,
from a worker thread: the telemetry never waits for an answer.
"""

from __future__ import annotations

import argparse
import bisect
import collections
import itertools
import json
import math
import os
import select
import socket
import struct
import sys
import threading
import time

import numpy as np

from . import lcm_follow
from ..analysis import lcmlog
from ..params import paramtable
from ..analysis.frm import welch_densities

PLOT_HZ = 250.0      # samples per second sent for the scrolling plots
FLUSH_S = 0.05       # 20 updates a second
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


class Out:
    """One JSON line per event on stdout, from any thread."""

    def __init__(self, fh=sys.stdout):
        self.fh, self.lock = fh, threading.Lock()

    def __call__(self, **ev):
        try:
            line = json.dumps(ev, allow_nan=False, default=float)
        except ValueError:  # a NaN or an infinity somewhere (a diverged rig, a bad frame):
            line = json.dumps(_finite(ev), allow_nan=False, default=float)  # as null
        self.line(line)

    def line(self, line: str):
        """One event already encoded (Telemetry.flush's samples)."""
        with self.lock:
            try:
                self.fh.write(line + "\n")
                self.fh.flush()
            except OSError:  # a broken pipe, or a reset connection (--serve-bridge)
                os._exit(0)  # the server is gone


def _clean(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v


def _finite(v):
    """v with every non-finite float (also inside lists, dicts and numpy values) as None."""
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v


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
# doubles in this order, crc32 (int32): 48 + 72 n bytes
TRUTH_COLS = ("t_s", "force_N", "x_m", "xd_mps", "xa_m", "xad_mps", "damper_force_N", "cmd_V",
              "f_exc_hz")
_TRUTH_STRUCTS = {}
# the columns the bridge uses, in message order (xa_m, xad_mps, damper_force_N skipped)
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
    b = {k: [float(x) for x in getattr(m, k)] for k in ("t_s", "force_N", "x_m", "xd_mps", "cmd_V", "f_exc_hz")}
    b.update(first_index=int(m.first_index), rate=float(m.analysis_rate_hz), n=int(m.n))
    return b


class Telemetry:
    """rig_truth -> decimated plot samples and spans; ctrl_status; ctrl_param_change.

    Per rig_truth message the bridge only keeps its bytes (truth_raw); every FLUSH_S
    (drain()) the messages since the last one are decoded (one struct.unpack each), the
    span's columns appended as `analyze --follow` collects them (a span ends after the same
    message as there), and the plot samples, the acceleration and the ON share computed in
    one pass over the samples. Plain Python, no numpy, on this path: a batch is tens to
    hundreds of samples, where numpy's cost per call is most of the work (on the test VM's
    emulated CPU, beside the real-time loop, a flush cost 67 ms of CPU with numpy)."""

    def __init__(self, out: Out, span_s: float):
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

    def truth(self, m):
        """One decoded rig_truth message (or an object with its fields)."""
        if m.n <= 0:
            return
        self._batch(_batch_of(m))

    def _decode(self):
        raws, self.raw = self.raw, []
        for b in decode_truths(raws, self.fingerprint, self.decode_one) if raws else ():
            self._batch(b)

    def _batch(self, b):
        """One message: Spans.add's bookkeeping (gaps, and a span ends after the first
        message that makes it span_s long), with the force kept beside for the spectrum /
        FRM."""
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
        """The pending messages -> plot samples in buf (every PLOT_HZ-th sample of the run's
        analysis series; acceleration = d(velocity)/dt; ON share of the last ON_WINDOW_S).
        Per sample only list work done in C (the ON flags, their running count); the rest
        per plotted sample, a few in each message."""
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
        self.out(ev="span", **{k: _clean(v) for k, v in fig.items()})

    def change(self, m):
        self.changed_to(lcm_follow._change(m))

    def changed_to(self, c: dict):
        """A change the controller made: the span so far ran with the old value (as
        analyze --follow cuts it)."""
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
                 overruns=int(m.overruns), jitter_p99_us=_clean(float(m.jitter_p99_us)),
                 rt_note=m.rt_note, last_reject=m.last_reject)

    def can_status(self, law: str, w: float, flags: int, changes: int):
        """CTRL_STATUS of a loop over CAN (law, w and the step's flags: the automatic law's
        estimate, the step and the counters are not on that frame)."""
        self.status = (law, w)
        self.in_force.clear()
        if not self._status_due():
            return
        self.out(ev="status", law=law, w_per_s=_clean(w), auto_f_hz=None, auto_w_per_s=None,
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
        from . import can_config
        from ..bus import can_wire
        self.db, self.tel, self.cw = can_wire.load_db(), tel, can_wire
        for n in ("CTRL_STATUS",):
            if n not in self.db.ids or n not in self.db.data_ids:
                raise can_wire.WireError(f"{can_wire.dbc_path()}: no {n}")
        self.status_id, self.change_id = self.db.ids["CTRL_STATUS"], self.db.ids["CTRL_PARAM_CHANGE"]
        self.bus = can_config.open_bus(iface, [self.status_id, self.change_id])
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


class LcmConfig:
    """Configuration requests over LCM (ctrl_config_req / ctrl_config_ack)."""

    def __init__(self, sender, timeout_s=2.0):
        from .lcm_config import Client
        self.cl = Client(None, timeout_s, sender)

    def ask(self, op, key="", value=0.0):
        from .lcm_config import ack_dict
        a = self.cl.ask(op, key, value)
        return None if a is None else ack_dict(a)


class CanConfig:
    """The same over CAN (satmd_tools.live.can_config: OP_CONFIG / CTRL_CONFIG_ACK)."""

    def __init__(self, iface, sender, timeout_s=2.0):
        from . import can_config
        from ..bus import can_wire
        self.cc, self.db = can_config, can_wire.load_db()
        ids = [self.db.ids[n] for n in ("CTRL_CONFIG_ACK", "CTRL_PARAM_ACK", "CTRL_PARAM_CHANGE")]
        self.cl = can_config.Client(can_config.open_bus(iface, ids), self.db, sender, timeout_s,
                                    can_config.Counters(can_config.state_path(iface, sender)))
        self.sender = sender

    def ask(self, op, key="", value=0.0):
        import satmd_tools.bus.can_wire as cw
        i, e = self.cc._entry_of(self.db, key) if key else (cw.INDEX_NONE, None)
        d = self.cc.answer_dict(self.db, self.sender, op, i, key, value,
                                self.cl.ask("OP_CONFIG", self.cc.OPS.index(op), i, value))
        self.cl.counters.save()
        if not d.get("answered"):
            return None
        d.setdefault("pending", False)
        return d


class Requests:
    """The page's requests waiting for the worker, in order, with two exceptions: while a
    read of the whole table runs (one round trip per entry: over CAN in the test VM's guest
    that is tens of seconds when answers need their retry), a write or an operation that
    comes is served between two entries, not after the read; and a read of the whole table
    asked for while another waits is answered by that one (one `config` event)."""

    def __init__(self):
        self.items = collections.deque()
        self.cv = threading.Condition()

    @staticmethod
    def whole_read(c) -> bool:
        return isinstance(c, dict) and c.get("op") == "get" and not c.get("key")

    def put(self, c):
        with self.cv:
            if self.whole_read(c) and any(self.whole_read(x) for x in self.items):
                return  # the waiting read answers it
            self.items.append(c)
            self.cv.notify()

    def get(self):
        with self.cv:
            while not self.items:
                self.cv.wait()
            return self.items.popleft()

    def urgent(self):
        """The oldest waiting request that is not a read of the whole table, or None."""
        with self.cv:
            for c in self.items:
                if not self.whole_read(c):
                    self.items.remove(c)
                    return c
            return None

    def __len__(self):
        return len(self.items)


def worker(cfg, cmds: Requests, out: Out, alive=None):
    """The request thread: every request answered on out, whatever it raises (a CAN socket
    error, a timeout, a value JSON cannot carry, a line that is not a request object), and
    the thread goes on to the next one. alive: a list whose first item is set to the
    monotonic time of the request being served (0 between requests), for the heartbeat."""
    keys = [p.key for p in paramtable.params()]
    while True:
        c = cmds.get()
        serve(cfg, c, keys, out, cmds, alive)


def serve(cfg, c, keys, out: Out, cmds=None, alive=None) -> None:
    """One request answered on out: its answer, or `error` with the reason. Never raises
    (Out ends the process itself when the server is gone)."""
    if alive is not None:
        alive[0] = time.monotonic()
    try:
        if not isinstance(c, dict):
            raise BadRequest(f"a request is a JSON object {{\"cmd\": ID, \"op\": ...}}, not "
                            f"{json.dumps(c)[:80]}")
        if c.get("op") not in OPS:
            raise BadRequest(f"op {c.get('op')!r} unknown: one of {', '.join(OPS)}")
        _request(cfg, c, keys, out, cmds, alive)
    except BaseException as e:  # noqa: BLE001 (a thread's end is no one's answer)
        if not isinstance(e, BadRequest):  # (a bad line: the answer says it all)
            try:
                import traceback
                traceback.print_exc(file=sys.stderr)
                sys.stderr.flush()
            except Exception:  # noqa: BLE001
                pass
        d = c if isinstance(c, dict) else {}
        what = "bad-input" if isinstance(e, BadRequest) else "error"
        ev = {"ev": "ack", "cmd": d.get("cmd"), "op": d.get("op"), "key": d.get("key"),
              "result": what, "reason": str(e) if what == "bad-input" else f"{type(e).__name__}: {e}"}
        if Requests.whole_read(d):
            ev.update(ev="config", error=f"reading the configuration failed: {ev['reason']}")
        try:
            out(**ev)
        except Exception:  # noqa: BLE001 (an answer JSON cannot carry: the reason as text)
            out(ev="ack", cmd=repr(d.get("cmd"))[:40], op=repr(d.get("op"))[:40],
                key=repr(d.get("key"))[:80], result="error", reason=repr(ev["reason"])[:300])
    finally:
        if alive is not None:
            alive[0] = 0.0


OPS = ("get", "set", "save", "load", "defaults", "reinit", "rearm")


class BadRequest(ValueError):
    """A line from the server that is not a request (answered bad-input, no traceback)."""


def _request(cfg, c: dict, keys, out: Out, cmds=None, alive=None) -> None:
    """One request from the page, answered on out."""
    op = c.get("op")
    t0 = time.monotonic()
    if op == "get" and not c.get("key"):
        entries, pending = [], False
        for k in keys:
            # a write or an operation the page sent meanwhile goes first (this read is
            # long over CAN; a get that follows its answer reads what it left)
            while cmds is not None and (u := cmds.urgent()) is not None:
                serve(cfg, u, keys, out, None, alive)
                if alive is not None:
                    alive[0] = time.monotonic()
            d = cfg.ask("get", k)
            if d is None:
                out(ev="config", cmd=c.get("cmd"), error=f"no answer to get {k} within 2 s")
                return
            pending = pending or bool(d.get("pending"))
            entries.append({"key": k, "value": _clean(d.get("value")), "unit": d.get("unit")})
        out(ev="config", cmd=c.get("cmd"), entries=entries, pending=pending,
            ms=round(1e3 * (time.monotonic() - t0), 1))
        return
    try:
        d = cfg.ask(op, c.get("key") or "", float(c.get("value") or 0.0))
    except (ValueError, TypeError) as e:
        out(ev="ack", cmd=c.get("cmd"), op=op, key=c.get("key"), result="bad-input",
            reason=str(e))
        return
    if d is None:
        out(ev="ack", cmd=c.get("cmd"), op=op, key=c.get("key"), result="timeout",
            reason="no answer within 2 s (is satmd-ctrl running?)")
        return
    d = {k: v for k, v in d.items() if k not in ("ev", "cmd")}
    out(ev="ack", cmd=c.get("cmd"), ms=round(1e3 * (time.monotonic() - t0), 1),
        **{k: _clean(v) for k, v in d.items()})


def preload() -> None:
    """Everything main() imports, ahead of time (`dashboard --serve-bridge` does it before a
    loop runs and forks the bridge from there: on a slow machine the imports take longer
    than the rest of the bridge's start)."""
    import lcm  # noqa: F401
    from . import can_config
    from ..bus import can_wire
    from ..params import sender  # noqa: F401
    lcmlog.load_types()
    from satmd import ctrl_param_change, ctrl_status, rig_truth, run_info  # noqa: F401
    paramtable.params()
    can_wire.load_db()


HEARTBEAT_S = 1.0    # the bridge's own figures ({"ev": "bridge"}), whatever the bus does
QUIET_S = 3.0        # no rig_truth this long: {"ev": "quiet"} (again every QUIET_AGAIN_S)
QUIET_AGAIN_S = 5.0


class Pump:
    """The bridge's main loop, one pass per FLUSH_S: take what the sockets hold (LCM, and
    the CAN interface for a loop over CAN), flush the telemetry, and say what the bridge
    itself does: a heartbeat every HEARTBEAT_S with its figures (flushes and rig_truth per
    second, the time a flush costs, its CPU share, the request being served), `quiet` while
    no rig_truth comes, `error` when taking or flushing failed (the loop goes on). A bridge
    that runs therefore never goes silent; one that sends nothing at all is stuck, and the
    page's server says so (dashboard.Hub)."""

    def __init__(self, out, tel, sources, cmds=None, worker_start=None, clock=time.monotonic):
        self.out, self.tel, self.sources, self.cmds = out, tel, sources, cmds
        self.worker_start = worker_start  # () -> Thread: (re)starts the request thread
        self.worker = worker_start() if worker_start else None
        self.busy = [0.0]                 # set by the worker: when the current request began
        self.clock = clock
        now = clock()
        self.next_flush = now + FLUSH_S
        self.last_truth = now
        self.quiet_at = None
        self.beat_at = now + HEARTBEAT_S
        self.n_flush = self.n_truth = self.n_err = 0
        self.work_s = self.work_max_s = 0.0
        self.cpu0 = os.times()
        self.wall0 = now
        self.err_said = 0.0

    def once(self):
        clock = self.clock
        # once per FLUSH_S: everything that queued meanwhile (the sockets hold it), not one
        # wake-up per message (on the test VM's emulated CPU each wake-up is costly, and
        # nothing here is sooner than the flush anyway)
        time.sleep(max(0.0, self.next_flush - clock()))
        t0 = clock()
        # drain for half a flush period at most: where taking a message costs more than
        # the time between two (a slow machine, a backlog after a stall) an unbounded drain
        # never reached the flush and the page's telemetry stopped for good; what is left
        # stays in the sockets for the next pass
        drain_end = t0 + 0.5 * FLUSH_S
        n0 = self.tel.n_raw
        try:
            while clock() < drain_end:
                r, _, _ = select.select([s.fileno() for s in self.sources], [], [], 0)
                if not r:
                    break
                for s in self.sources:
                    if s.fileno() in r:
                        s.handle()
        except Exception as e:  # noqa: BLE001 (a message that does not decode: said, and on)
            self._error("taking a message", e)
        now = clock()
        if self.tel.n_raw != n0 or self.tel.raw or self.tel.pending:
            self.last_truth, self.quiet_at = now, None
        if now >= self.next_flush:
            try:
                self.tel.flush()
            except Exception as e:  # noqa: BLE001 (that batch is dropped, the next ones go)
                self.tel.raw, self.tel.pending = [], []
                self._error("a flush", e)
            self.n_flush += 1
            w = clock() - t0
            self.work_s += w
            self.work_max_s = max(self.work_max_s, w)
            # at a fixed rate (a pass that cost W leaves FLUSH_S - W of sleep, not
            # FLUSH_S: 8.6 flushes a second where a pass cost 66 ms in the VM's guest);
            # one that fell behind does not catch up, and leaves a fifth of a period to
            # the rest of its machine
            self.next_flush = max(self.next_flush + FLUSH_S, clock() + 0.2 * FLUSH_S)
        now = clock()
        if now - self.last_truth > QUIET_S and (self.quiet_at is None or now >= self.quiet_at):
            self.out(ev="quiet", s=round(now - self.last_truth, 1))
            self.quiet_at = now + QUIET_AGAIN_S
        if now >= self.beat_at:
            self.heartbeat(now)

    def _error(self, what, e):
        self.n_err += 1
        if self.clock() - self.err_said > 1.0:  # at most one line a second
            self.err_said = self.clock()
            self.out(ev="error", what=f"{what}: {type(e).__name__}: {e} ({self.n_err} so far; "
                                      f"the bridge goes on)")

    def heartbeat(self, now):
        if self.worker is not None and not self.worker.is_alive():  # (serve() never raises)
            self.out(ev="error", what="the bridge's request thread had ended: started again")
            self.worker = self.worker_start()
        cpu = os.times()
        wall = max(1e-6, now - self.wall0)
        n_truth = self.tel.n_raw - self.n_truth
        busy = self.busy[0]
        self.out(ev="bridge", s=round(wall, 2), flushes_per_s=round(self.n_flush / wall, 2),
                 truth_per_s=round(n_truth / wall, 1),
                 flush_ms=round(1e3 * self.work_s / max(1, self.n_flush), 1),
                 flush_ms_max=round(1e3 * self.work_max_s, 1),
                 cpu_pct=round(100.0 * (cpu.user + cpu.system - self.cpu0.user - self.cpu0.system)
                               / wall, 1),
                 request_s=round(now - busy, 1) if busy else 0.0,
                 queued=len(self.cmds) if self.cmds is not None else 0, errors=self.n_err)
        self.n_truth, self.n_flush, self.work_s, self.work_max_s = self.tel.n_raw, 0, 0.0, 0.0
        self.cpu0, self.wall0 = cpu, now
        self.beat_at = now + HEARTBEAT_S


class _Lcm:
    """An lcm.LCM as one of Pump's sources."""

    def __init__(self, lc):
        self.lc = lc

    def fileno(self):
        return self.lc.fileno()

    def handle(self):
        self.lc.handle()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m satmd_tools.live.dash_bridge")
    ap.add_argument("--can", default=None, metavar="IFACE")
    ap.add_argument("--sender", default=None)
    ap.add_argument("--span", type=float, default=2.0)
    a = ap.parse_args(argv)
    import lcm
    from ..params.sender import sender_id
    lcmlog.load_types()
    from satmd.ctrl_param_change import ctrl_param_change
    from satmd.ctrl_status import ctrl_status
    from satmd.rig_truth import rig_truth
    from satmd.run_info import run_info
    out = Out()
    tel = Telemetry(out, a.span)
    sender = sender_id(a.sender)
    cfg = CanConfig(a.can, sender) if a.can else LcmConfig(sender)
    cmds = Requests()
    pump = None

    def start_worker():
        t = threading.Thread(target=worker, args=(cfg, cmds, out, pump.busy if pump else None),
                             daemon=True)
        t.start()
        return t

    def reader():
        try:
            for line in sys.stdin:
                try:
                    cmds.put(json.loads(line))
                except ValueError:
                    out(ev="error", what=f"not a JSON command: {line[:80]!r}")
        except (OSError, UnicodeDecodeError):  # a connection (--serve-bridge) reset
            pass
        os._exit(0)  # the server closed our stdin: it is gone

    lc = lcm.LCM(os.environ.get("LCM_DEFAULT_URL", ""))

    def on_info(_ch, data):
        try:
            m = run_info.decode(data)
            tel.k_Npm = float(getattr(m, "k_Npm", 0.0)) or None
        except Exception:
            pass

    # rig_truth kept as bytes and decoded per flush (Telemetry.drain)
    tel.fingerprint, tel.decode_one = rig_truth._get_packed_fingerprint(), rig_truth.decode
    lc.subscribe(lcm_follow.CHANNEL_TRUTH, lambda _c, d: tel.truth_raw(d))
    lc.subscribe(lcm_follow.CHANNEL_STATUS, lambda _c, d: tel.ctrl_status(ctrl_status.decode(d)))
    lc.subscribe(lcm_follow.CHANNEL_CHANGE,
                 lambda _c, d: tel.change(ctrl_param_change.decode(d)))
    lc.subscribe("SATMD_RUN", on_info)
    # a loop over CAN: the controller's status and changes are on the bus, not on LCM
    can = CanTelemetry(a.can, tel) if a.can else None
    out(ev="hello", sender=sender, bus=f"CAN {a.can}" if a.can else "LCM",
        span_s=a.span, pid=os.getpid())
    pump = Pump(out, tel, [_Lcm(lc)] + ([can] if can else []), cmds)
    pump.worker_start = start_worker
    pump.worker = start_worker()
    threading.Thread(target=reader, daemon=True).start()
    while True:
        pump.once()


if __name__ == "__main__":
    sys.exit(main())
