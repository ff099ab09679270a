"""The dashboard's bridge: runs inside the live loop's namespace, talks to the loop over its
LCM (and CAN, for a `live --can` loop) and to the dashboard's web server over its own
stdin / stdout, one JSON object per line (the events and commands: docs/interfaces.md,
`./satmd dashboard`). satmd_tools.live.dashboard starts it with `ip netns exec`; nothing
of the namespace's multicast leaves it.

    python -m satmd_tools.live.dash_bridge [--can IFACE] [--sender ID] [--span S]

Requests are sent as the authorised sender (--sender, $SATMD_SENDER or 1), one at a time,
from a worker thread: the telemetry never waits for an answer. The telemetry is in
dash_telemetry, the requests in dash_requests; here the process: its output, its loop.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import select
import sys
import threading
import time

import numpy as np

from . import lcm_follow
from ..analysis import lcmlog
from ..params import paramtable
from .dash_requests import CanConfig, LcmConfig, Requests, worker
from .dash_telemetry import CanTelemetry, Telemetry

FLUSH_S = 0.05       # 20 updates a second
HEARTBEAT_S = 1.0    # the bridge's own figures ({"ev": "bridge"}), whatever the bus does
QUIET_S = 3.0        # no rig_truth this long: {"ev": "quiet"} (again every QUIET_AGAIN_S)
QUIET_AGAIN_S = 5.0


class Out:
    """One JSON line per event on stdout, from any thread."""

    def __init__(self, fh=None):
        self.fh, self.lock = fh or sys.stdout, threading.Lock()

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


def _finite(v):
    """v with every non-finite float (also inside lists, dicts and numpy values) as None."""
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v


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


class Pump:
    """The bridge's main loop, one pass per FLUSH_S: take what the sources hold (lcm.LCM,
    CanTelemetry: fileno() and handle()), flush the telemetry, and say what the bridge does:
    a heartbeat every HEARTBEAT_S with its figures, `quiet` while no rig_truth comes, `error`
    when taking or flushing failed (the loop goes on). A bridge that sends nothing at all is
    therefore stuck, and the page's server says so (dashboard.Hub)."""

    def __init__(self, out, tel, sources, cmds=None, worker_start=None, clock=time.monotonic):
        self.out, self.tel, self.sources, self.cmds = out, tel, sources, cmds
        self.busy = [0.0]                 # set by the worker: when the current request began
        self.worker_start = worker_start  # (busy) -> Thread: (re)starts the request thread
        self.worker = worker_start(self.busy) if worker_start else None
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
            self.worker = self.worker_start(self.busy)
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

    def start_worker(busy):
        t = threading.Thread(target=worker, args=(cfg, cmds, out, busy), daemon=True)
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
    pump = Pump(out, tel, [lc] + ([can] if can else []), cmds, start_worker)
    threading.Thread(target=reader, daemon=True).start()
    while True:
        pump.once()


if __name__ == "__main__":
    sys.exit(main())