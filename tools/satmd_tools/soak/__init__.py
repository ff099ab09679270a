"""`make soak`: the loop over LCM for a long time with injected faults; the books must balance.

Phase A: SOAK_SIM_S (default 3600) s of rig time in lockstep; phase B: SOAK_RT_S (default
600) s in real time at 500 Hz; fw-davbg under a band-limited random force, rig-emu and
satmd-ctrl on two LCM URLs with the fault relay (soak_relay) between them applying a seeded
plan (soak_plan), satmd-ctrl restarted every few minutes, a stray ctrl_status sender, VmRSS
sampled. soak_books then checks RSS, the books and every injected fault class.

    python -m satmd_tools.soak [--sim-s S] [--rt-s S] [--seed N] [--out DIR] [--phase A|B]

Prints the table, writes OUT/soak.json (default out/soak), exits 1 when a check fails.
"""

from __future__ import annotations

import argparse
import json
import os
import select
import signal
import subprocess
import sys
import time

from .. import binaries
from ..bus import lcm_netns
from . import soak_books, soak_plan, soak_relay
from ..bus.launcher import ctl_config, die_with_parent, pin, rt_prefix

RIG_PORT, CTRL_PORT = 7667, 7668
RATE_HZ = 500.0
LOCK_TIMEOUT_S = 0.05     # the lockstep rig's wait for each answer
LOSS_PERIODS = 25         # the real-time rig's controller loss limit (50 ms)
QUIESCE_S = {False: 0.03, True: 0.06}  # frames held back before a controller is stopped
STRAY_EVERY_S = 2.0       # a stray ctrl_status (another socket, another session) this often


def _model_sets(sim_s: float, seed: int):
    return ["excitation.kind=random", f"excitation.duration_s={sim_s:g}",
            f"excitation.seed={seed}", "sim.analysis_rate_hz=500"]


def _rss_kb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for ln in f:
                if ln.startswith("VmRSS:"):
                    return int(ln.split()[1])
    except OSError:
        return None
    return None


class Phase:
    """One run: rig-emu, a sequence of satmd-ctrl processes, the relay, RSS samples."""

    def __init__(self, name, realtime, sim_s, seed, out_dir, restarts, rss_every_s):
        self.name, self.realtime, self.sim_s = name, realtime, sim_s
        self.out = os.path.join(out_dir, name)
        os.makedirs(out_dir, exist_ok=True)
        n_frames = int(round(sim_s * RATE_HZ))
        self.plan = soak_plan.make_plan(seed, n_frames, sim_s / 3600.0, restarts)
        delay = 0.010 if realtime else 1.5 * LOCK_TIMEOUT_S
        self.relay = soak_relay.Relay(self.plan, RIG_PORT, CTRL_PORT, delay,
                                      None if realtime else LOCK_TIMEOUT_S,
                                      LOSS_PERIODS / RATE_HZ if realtime else None)
        self.rss_every_s = rss_every_s
        self.rss = []          # (wall s, process, pid, kB)
        self.controllers = []  # per satmd-ctrl process: its books and final status
        self.ctrl = None
        self.ctrl_log = open(self.out + ".ctrl.log", "w")
        mode, self.ctl_sets = ctl_config("fw-davbg", _model_sets(sim_s, seed))
        if mode != "sampled":
            raise RuntimeError("fw-davbg is not a sampled controller")

    # ---- processes ----
    def _ctrl_argv(self):
        return [*pin("loop"), binaries.satmd_ctrl_path(), "--lcm-url", soak_relay.url(CTRL_PORT),
                "--mode", "fixed" if self.realtime else "lockstep",
                "--rt", "on" if self.realtime else "off", "--prio", "55",
                *self.ctl_sets, *(["--align-us", "150"] if self.realtime else [])]

    def _rig_argv(self, seed):
        mode = (["--realtime", "--no-progress", "--on-controller-loss", "failsafe=0",
                 "--controller-loss-periods", str(LOSS_PERIODS)] if self.realtime else
                ["--truth-frames", "10", "--lcm-timeout", str(LOCK_TIMEOUT_S),
                 "--lcm-max-timeouts", "2000"])
        # SCHED_FIFO in real time only (lcm_run._inside says why)
        return [*pin("loop"), *(rt_prefix(50) if self.realtime else []), binaries.rig_emu_path(),
                "run", "--model", "fw-davbg",
                *[a for s in _model_sets(self.sim_s, seed) for a in ("--set", s)],
                "--out", self.out, "--transport", "lcm", "--quiet",
                "--lcm-url", soak_relay.url(RIG_PORT), "--lcm-wait", "30", *mode]

    def _start_ctrl(self):
        self.relay.new_controller()
        self.ctrl = subprocess.Popen(self._ctrl_argv(), stdout=subprocess.DEVNULL,
                                     stderr=self.ctrl_log, preexec_fn=die_with_parent)

    def _end_ctrl(self, socks):
        """Stop satmd-ctrl (SIGTERM), take its last status, book its share."""
        self.ctrl.send_signal(signal.SIGTERM)
        try:
            rc = self.ctrl.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.ctrl.kill()
            rc = "hung"
        time.sleep(0.02)
        soak_relay.drain(socks[1], self.relay.on_ctrl)
        st = soak_books.decode_status(self.relay.status)
        self.controllers.append({"pid": self.ctrl.pid, "exit": rc, "books": dict(self.relay.inc),
                                 "status": st, "statuses": self.relay.status_seen})
        self.ctrl = None

    # ---- the loop ----
    def run(self, seed):
        if self.realtime:
            try:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(58))
            except (OSError, AttributeError):
                pass
        rig_sock, ctrl_sock = soak_relay.rx_socket(RIG_PORT), soak_relay.rx_socket(CTRL_PORT)
        socks = (rig_sock, ctrl_sock)
        t0 = time.monotonic()
        self._start_ctrl()
        rig_err = open(self.out + ".rig.log", "w")
        rig_out = binaries.spool()  # a file: never a pipe read only at the end
        rig = subprocess.Popen(self._rig_argv(seed), stdout=rig_out, stderr=rig_err,
                               preexec_fn=die_with_parent)
        next_rss = t0
        next_stray = t0 + STRAY_EVERY_S
        try:
            while True:
                now = time.monotonic()
                due = self.relay.next_due()
                wait = 0.05 if due is None else max(0.0, min(0.05, due - now))
                ready, _, _ = select.select(socks, [], [], wait)
                if rig_sock in ready:
                    soak_relay.drain(rig_sock, self.relay.on_rig)
                if ctrl_sock in ready:
                    soak_relay.drain(ctrl_sock, self.relay.on_ctrl)
                now = time.monotonic()
                self.relay.release(now)
                if now >= next_rss:
                    self._sample(now - t0, rig)
                    next_rss = now + self.rss_every_s
                if now >= next_stray:  # a stray status sender throughout the run
                    self.relay.send_stray_status()
                    next_stray = now + STRAY_EVERY_S
                if self._housekeeping(now, rig, socks):
                    break
        finally:
            if rig.poll() is None:
                rig.kill()
        rig.wait()
        out = binaries.spooled(rig_out)
        rig_err.close()
        self._finish(socks, t0)
        return self._doc(rig, out, time.monotonic() - t0)

    def _sample(self, t, rig):
        for name, p in (("rig-emu", rig), ("satmd-ctrl", self.ctrl)):
            if p is not None:
                kb = _rss_kb(p.pid)
                if kb is not None:
                    self.rss.append((round(t, 2), name, p.pid, kb))
        self.rss.append((round(t, 2), "relay", os.getpid(), _rss_kb(os.getpid())))

    def _housekeeping(self, now, rig, socks):
        """Restarts, the rig's end; True when the run is over."""
        r = self.relay
        if r.down_since is not None and self.ctrl is not None and \
                now - r.down_since >= QUIESCE_S[self.realtime]:
            r.send_stray_status()  # and one while the controller is down: never followed
            self._end_ctrl(socks)
            r.restarts_done += 1
            self._start_ctrl()
        if self.ctrl is not None and self.ctrl.poll() is not None:
            raise RuntimeError(f"satmd-ctrl exited {self.ctrl.returncode} by itself "
                               f"(see {self.out}.ctrl.log)")
        return rig.poll() is not None

    def _finish(self, socks, t0):
        end = time.monotonic() + 0.3  # the last commands and statuses
        while time.monotonic() < end:
            ready, _, _ = select.select(socks, [], [], 0.02)
            for s, h in zip(socks, (self.relay.on_rig, self.relay.on_ctrl)):
                if s in ready:
                    soak_relay.drain(s, h)
        self.relay.flush()
        if self.ctrl is not None:
            self._sample(time.monotonic() - t0, _Gone())
            self._end_ctrl(socks)
        self.ctrl_log.close()

    def _doc(self, rig, out, wall_s):
        lines = [ln for ln in out.splitlines() if ln.strip()]
        try:
            run = json.loads(lines[-1])
        except (IndexError, ValueError):
            run = {"error": f"rig-emu exited {rig.returncode} without its JSON "
                            f"(see {self.out}.rig.log)"}
        r = self.relay
        return {"phase": self.name, "mode": "real time" if self.realtime else "lockstep",
                "sim_s": self.sim_s, "wall_s": round(wall_s, 1), "rig_exit": rig.returncode,
                "rig": run, "controllers": self.controllers, "relay_books": dict(r.books),
                "injected": {d: dict(c) for d, c in r.injected.items()},
                "planned": self.plan.planned(), "restarts_done": r.restarts_done,
                "controller_senders": r.senders, "stray_status_out": r.stray_sent,
                "not_reached": r.not_reached(),
                "rss": self.rss}


class _Gone:
    pid = -1


def run_phases(phases, sim_s, rt_s, seed, out_dir, rss_every_s):
    docs = []
    for name in phases:
        rt = name == "B"
        dur = rt_s if rt else sim_s
        # lockstep: a restart every 5 min of rig time; real time: every 2 min
        restarts = max(1, int(dur // (120 if rt else 300)))
        ph = Phase(name, rt, dur, seed, out_dir, restarts, rss_every_s)
        docs.append(ph.run(seed))
    return docs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m satmd_tools.soak")
    ap.add_argument("--sim-s", type=float, default=float(os.environ.get("SOAK_SIM_S", 3600)))
    ap.add_argument("--rt-s", type=float, default=float(os.environ.get("SOAK_RT_S", 600)))
    ap.add_argument("--seed", type=int, default=int(os.environ.get("SOAK_SEED", 1)))
    ap.add_argument("--rss-s", type=float, default=float(os.environ.get("SOAK_RSS_S", 2)))
    ap.add_argument("--out", default=os.environ.get("SOAK_OUT", "out/soak"))
    ap.add_argument("--phase", action="append", choices=("A", "B"))
    a = ap.parse_args(argv)
    phases = a.phase or ["A", "B"]
    if not lcm_netns.inside():
        ok, why = lcm_netns.available()
        if not ok:
            print(f"soak: error: cannot create a private network namespace ({why})", file=sys.stderr)
            return 1
        return lcm_netns.run([sys.executable, "-m", "satmd_tools.soak",
                              *(sys.argv[1:] if argv is None else argv)]).returncode
    t0 = time.monotonic()
    docs = run_phases(phases, a.sim_s, a.rt_s, a.seed, a.out, a.rss_s)
    report = soak_books.judge(docs)
    report["wall_s"] = round(time.monotonic() - t0, 1)
    report["seed"] = a.seed
    path = os.path.join(a.out, "soak.json")
    with open(path, "w") as f:
        json.dump(report, f, indent=1)
    print(soak_books.table(report))
    print(f"soak: report {path}; {'PASS' if report['ok'] else 'FAIL'} "
          f"({report['failed']} checks failed) in {report['wall_s']:.0f} s wall")
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
