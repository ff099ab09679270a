"""The soak's fault injector: a relay between the rig's LCM network and the controller's.

The rig and satmd-ctrl run on two udpm URLs (two ports of one multicast group on lo, in one
private namespace). The relay reads both groups' datagrams itself (LCM short messages,
"LC02"): sensor_frame rig -> controller, damper_cmd and ctrl_status back, applies the plan
(soak_plan) per direction and counts exactly what it did (every datagram in and out, each
fault, the datagrams a burst dropped, the frames dropped while the controller restarts).

Faults (d = direction, sensor or cmd):
  loss      the datagram dropped               burst   it and the next L-1 of d dropped
  dup       sent twice                         reorder held, sent after the next one of d
  nan       the inputs set to NaN (sensor: every measured and ideal field, cmd: cmd_V)
  range     the same set out of range (sensor: +-1e6 in their units; cmd: 1e6 or -5 V)
  delay     held `delay_s`, later datagrams of d queued behind it (order kept)
  seq_jump  (sensor) a forged copy with seq + 1e9 or 2^62 sent after it
  garbage   (sensor) a datagram that is not LCM sent after it
"""

from __future__ import annotations

import collections
import math
import socket
import struct
import time

from ..analysis import lcmlog
from .soak_plan import SPACING

MAGIC = b"LC02"
CH_SENSOR, CH_CMD, CH_STATUS, CH_RUN = b"SATMD_SENSOR", b"SATMD_CMD", b"SATMD_STATUS", b"SATMD_RUN"
GROUP = "239.255.76.67"
GARBAGE = b"soak: not an LCM datagram"
DUE_WINDOW = SPACING // 2  # frames an event waits for its direction's datagram
LATE_MARGIN_US = 2000  # the rig's wait for an answer ends within this of its timeout
SENSOR_FIELDS = ("accel_shaker_mps2", "accel_primary_mps2", "accel_aux_mps2", "lvdt_primary_m",
                 "lvdt_rel_m", "disp_m", "vel_mps", "relvel_mps")


STRAY_SESSION = 0x57A7_57A7  # the stray sender's session id


def url(port: int) -> str:
    return f"udpm://{GROUP}:{port}?ttl=0&recv_buf_size=4194304"


def rx_socket(port: int) -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    s.bind(("", port))
    mreq = struct.pack("4s4s", socket.inet_aton(GROUP), socket.inet_aton("0.0.0.0"))
    s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
    s.setblocking(False)
    return s


def tx_socket() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 4 << 20)
    return s


def split(data: bytes):
    """(channel, payload offset) of an LCM short message, else (None, 0)."""
    if data[:4] != MAGIC:
        return None, 0
    end = data.find(b"\0", 8)
    if end < 0:
        return None, 0
    return data[8:end], end + 1


def _types():
    return lcmlog.lcm_types("sensor_frame", "damper_cmd", "run_info")


class Relay:
    """Datagram handling and counters; the caller owns the sockets' select loop."""

    def __init__(self, plan, rig_port: int, ctrl_port: int, delay_s: float, late_s=None,
                 gap_s=None):
        self.plan = plan
        self.gap_s = gap_s
        self.last_cmd_t = None     # when the newest command with a frame came
        self.late_us = None if late_s is None else late_s * 1e6
        self.clean = collections.OrderedDict()  # seq -> rig's utime, frames passed untouched
        self.delay_s = delay_s
        self.tx = tx_socket()
        self.senders = 0           # sockets the controllers' traffic came from
        self.stray = tx_socket()   # a stray ctrl_status sender: its own socket and session
        self.stray_sent = 0
        self.dst = {"sensor": (GROUP, ctrl_port), "cmd": (GROUP, rig_port)}
        self.sensor_t, self.cmd_t, self.run_t = _types()
        # pending events in seq order; one fires on the first datagram of its direction at
        # or after its seq (within DUE_WINDOW frames): in real time a loaded controller may
        # answer no command for the planned frame itself
        self.events = {"sensor": dict(sorted(plan.sensor.items())),
                       "cmd": dict(sorted(plan.cmd.items()))}
        self.missed = {"sensor": 0, "cmd": 0}  # events whose window passed unseen
        self.restarts = sorted(plan.restarts)
        self.injected = {"sensor": collections.Counter(), "cmd": collections.Counter()}
        self.books = collections.Counter()   # datagrams in / out / dropped per reason
        self.burst_left = {"sensor": 0, "cmd": 0}
        self.held = {"sensor": None, "cmd": None}
        self.queue = {"sensor": collections.deque(), "cmd": collections.deque()}
        self.up = False            # forwarding frames to the controller
        self.down_since = None     # monotonic time the restart began
        self.restarts_done = 0
        self.inc = collections.Counter()   # this controller's share of the books
        self.status = None         # newest ctrl_status payload of this controller
        self.status_seen = 0       # statuses from this controller
        self.last_step = 0         # ctrl_status.step of the newest status

    # ---- the controller's lifetime ----
    def new_controller(self):
        """A fresh satmd-ctrl: its books start at zero; frames flow on its first status.
        Its statuses and commands reach the rig from a new socket (another port), as a
        restarted controller's would from its new process (issue 17)."""
        if self.senders:
            self.tx.close()
            self.tx = tx_socket()
        self.senders += 1
        self.inc = collections.Counter()
        self.status, self.status_seen = None, 0
        self.up, self.down_since = False, None
        self.last_cmd_t = None

    # ---- output ----
    def _send(self, d: str, data: bytes):
        self.tx.sendto(data, self.dst[d])
        self.books[f"{d}_out"] += 1
        if d == "sensor":
            self.inc["sensor_out"] += 1
        else:
            self.inc["cmd_out"] += 1

    def _emit(self, d: str, data: bytes, now: float):
        q = self.queue[d]
        if q:
            q.append((max(q[-1][0], now), data))
        else:
            self._send(d, data)

    def release(self, now: float):
        for d, q in self.queue.items():
            while q and q[0][0] <= now:
                self._send(d, q.popleft()[1])

    def next_due(self):
        due = [q[0][0] for q in self.queue.values() if q]
        return min(due) if due else None

    def flush(self):
        """Everything held goes out (end of a run)."""
        for d in ("sensor", "cmd"):
            if self.held[d] is not None:
                self._emit(d, self.held[d], 0.0)
                self.held[d] = None
        self.release(math.inf)

    # ---- input ----
    def on_rig(self, data: bytes, now: float):
        ch, off = split(data)
        if ch == CH_RUN and "cmd_out_at_rig_end" not in self.books:
            if self.run_t.decode(data[off:]).is_final:  # the rig reads no more commands
                self.books["cmd_out_at_rig_end"] = self.books["cmd_out"]
            return
        if ch != CH_SENSOR:
            return  # truth, our own forwarded commands
        self.books["sensor_in"] += 1
        seq = struct.unpack_from(">q", data, off + 16)[0]  # fingerprint, utime, seq
        if self.restarts and seq >= self.restarts[0] and self.up:
            self.restarts.pop(0)
            self.up, self.down_since = False, now
        if not self.up:
            self.books["sensor_dropped_ctrl_down"] += 1
            return
        self._fault("sensor", seq, data, off, now)

    def on_ctrl(self, data: bytes, now: float):
        ch, off = split(data)
        if ch == CH_STATUS:
            self.books["status_in"] += 1
            self.status = data[off:]
            self.status_seen += 1
            step = struct.unpack_from(">q", data, off + 16)[0]  # fingerprint, utime, step
            if step < self.last_step:
                self.books["status_step_resets"] += 1  # a new controller, seen in telemetry
            self.last_step = step
            if self.down_since is None and not self.up:
                self.up = True  # the controller's hello: frames may flow
            self._send_raw(data, self.dst["cmd"])
            return
        if ch != CH_CMD:
            return  # our own forwarded frames
        self.books["cmd_in"] += 1
        self.inc["cmd_in"] += 1
        seq = struct.unpack_from(">q", data, off + 16)[0]
        self._fault("cmd", seq, data, off, now)

    def _send_raw(self, data, dst):
        self.tx.sendto(data, dst)

    def send_stray_status(self):
        """One ctrl_status of another session from another socket to the rig: never
        followed (it answers no frame), counted by the rig as status_wrong_sender."""
        if self.status is None:
            return
        from satmd.ctrl_status import ctrl_status
        st = ctrl_status.decode(self.status)
        st.session_id, st.step, st.rt_note = STRAY_SESSION, 0, "stray"
        body = st.encode()
        self.stray.sendto(MAGIC + struct.pack(">I", self.stray_sent) + CH_STATUS + b"\0" + body,
                          self.dst["cmd"])
        self.stray_sent += 1
        self.books["stray_status_out"] += 1

    # ---- faults ----
    def _fault(self, d, seq, data, off, now):
        if seq < 0:  # a command of a step without a frame: no fault, no release
            self._emit(d, data, now)
            return
        if d == "cmd":
            self._watch_gap(now)
        if self.burst_left[d] > 0:
            self.burst_left[d] -= 1
            self.injected[d]["burst_dropped"] += 1
            self.books[f"{d}_dropped_burst"] += 1
            return
        ev = self._due(d, seq)
        held, self.held[d] = self.held[d], None
        if ev is None and self.late_us is not None:
            self._watch_late(d, seq, data, off, held)
        if ev is None:
            self._emit(d, data, now)
        else:
            self._apply(d, ev, seq, data, off, now)
        if held is not None:  # a reordered datagram, after the one that overtook it
            self._emit(d, held, now)

    def _due(self, d, seq):
        """The pending event of d that the datagram of `seq` carries, if any."""
        ev = self.events[d]
        while ev:
            first = next(iter(ev))
            if seq < first:
                return None
            if seq - first < DUE_WINDOW:
                return ev.pop(first)
            del ev[first]
            self.missed[d] += 1
        return None

    def not_reached(self):
        """{direction: events never injected} (pending at the end, or their window passed)."""
        return {d: len(e) + self.missed[d] for d, e in self.events.items()}

    def _watch_gap(self, now):
        """Real time: commands of one controller further apart than the rig's controller
        loss limit (the machine's load, no fault of ours)."""
        if self.gap_s is not None and self.last_cmd_t is not None and \
                now - self.last_cmd_t > self.gap_s:
            self.books["cmd_gaps_unplanned"] += 1
        self.last_cmd_t = now

    def _watch_late(self, d, seq, data, off, held):
        """Lockstep: an answer to an untouched frame later than the rig's timeout (the
        machine's load, no fault of ours) is counted: the rig saw a timeout and a stale
        answer for it."""
        if self.queue[d] or held is not None:
            return
        if d == "sensor":
            self.clean[seq] = struct.unpack_from(">q", data, off + 8)[0]
            while len(self.clean) > 16:
                self.clean.popitem(last=False)
            return
        sent = self.clean.pop(seq, None)
        if sent is None:
            return
        late = time.time() * 1e6 - sent - self.late_us
        if late > LATE_MARGIN_US:
            self.books["answers_late_unplanned"] += 1
        elif late > -LATE_MARGIN_US:  # the rig's own wait may end either side of this
            self.books["answers_late_borderline"] += 1

    def _apply(self, d, ev, seq, data, off, now):
        cls, p = ev
        self.injected[d][cls] += 1
        if cls in ("loss", "burst"):
            self.books[f"{d}_dropped_{cls}"] += 1
            if cls == "burst":
                self.injected[d]["burst_dropped"] += 1
                self.burst_left[d] = p - 1
            return
        if cls == "reorder":
            self.held[d] = data
            return
        if cls == "delay":
            self.queue[d].append((now + self.delay_s, data))
            return
        if cls in ("nan", "range"):
            data = self._corrupt(d, data, off, math.nan if cls == "nan" else p)
        self._emit(d, data, now)
        if cls == "dup":
            self._emit(d, data, now)
        elif cls == "seq_jump":
            self._emit(d, self._reseq(data, off, seq + p), now)
        elif cls == "garbage":
            self._send_raw(GARBAGE, self.dst["sensor"])
            self.inc["garbage"] += 1

    def _corrupt(self, d, data, off, value):
        t = self.sensor_t if d == "sensor" else self.cmd_t
        m = t.decode(data[off:])
        if d == "sensor":  # every input a controller may use (measured or ideal sensors)
            for f in SENSOR_FIELDS:
                setattr(m, f, value)
        else:
            m.cmd_V = value
        return data[:off] + m.encode()

    @staticmethod
    def _reseq(data, off, seq):
        return data[:off + 16] + struct.pack(">q", seq) + data[off + 24:]


def drain(sock, handler, now_fn=time.monotonic):
    """Hand every queued datagram of sock to handler(data, now)."""
    while True:
        try:
            data = sock.recv(65536)
        except BlockingIOError:
            return
        handler(data, now_fn())
