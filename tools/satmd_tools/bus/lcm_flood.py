"""A real-time loop under a flood of operator requests, against the same loop without.

    python -m satmd_tools.bus.lcm_flood OUT_DIR [SECONDS] [RATE]   (inside a private namespace)
    run_flood(out_dir, seconds, rate) -> dict                   (enters one itself)

The fw-davbg loop over LCM in real time (500 Hz fixed rate), once quiet, once while RATE
requests a second (default 5000) come from sender ids -1 .. 15 in turn (reads, refused
writes, refused LOADs and ctrl_params). Prints one JSON object: each run's loop figures
(overruns, jitter, fail-safe steps, controller losses) and the flood's requests sent,
answers seen and the controller's counts of requests over their rate or dropped.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
import threading
import time

from . import lcm_netns, lcm_run
from .. import binaries
from ..analysis import lcmlog
from .launcher import die_with_parent, pin, rt_prefix

RATE_HZ = 500.0
FIRST_ID = 1 << 40


@functools.lru_cache(maxsize=None)
def _types():
    return lcmlog.lcm_types("ctrl_config_ack", "ctrl_config_req", "ctrl_params", "ctrl_status")


class Bus:
    """Status and answers, on a thread of its own."""

    def __init__(self):
        import lcm
        self.lc = lcm.LCM(os.environ.get("LCM_DEFAULT_URL", lcm_netns.URL))
        self.status = None
        self.acks = set()
        self.stop = threading.Event()
        self.lc.subscribe("SATMD_STATUS", self._on_status)
        self.lc.subscribe("SATMD_CONFIG_ACK", self._on_ack).set_queue_capacity(100000)
        self.t = threading.Thread(target=self._run, daemon=True)
        self.t.start()

    def _on_status(self, _c, d):
        self.status = _types()[3].decode(d)

    def _on_ack(self, _c, d):
        a = _types()[0].decode(d)
        if a.request_id >= FIRST_ID:
            self.acks.add(a.request_id)

    def _run(self):
        while not self.stop.is_set():
            self.lc.handle_timeout(20)


def flooder(bus, done, sent, seconds, rate):
    """rate requests per second in batches every 5 ms, from the loop's first steps
    until 1.5 s before its end."""
    import lcm
    _, ctrl_config_req, ctrl_params, _ = _types()
    # this thread off the loop's CPU (a real sender has its own): the kernel delivers a
    # loopback datagram on the sender's CPU, and that work is then not counted as the
    # machine's by the stall probe (which that CPU's interrupts would stall too)
    if pin("loop") and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})  # pid 0: this thread
    lc = lcm.LCM(os.environ.get("LCM_DEFAULT_URL", lcm_netns.URL))
    # from the loop's first steps (the rig has started: an older build, whose idle
    # heartbeat a flood silences, is then measured too)
    while (bus.status is None or bus.status.step < 1) and not done.is_set():
        time.sleep(0.005)
    t0 = time.monotonic()
    rid = FIRST_ID
    # by the wall clock (statuses may reach this busy process late): the loop starts
    # after the controller's first status and runs `seconds`
    end = t0 + seconds - 1.5
    k = 0
    while not done.is_set() and time.monotonic() < end:
        due = int((time.monotonic() - t0) * rate) - (rid - FIRST_ID)
        for _ in range(max(0, due)):
            sender = (k % 17) - 1
            kind = k % 4
            k += 1
            if kind == 3:
                p = ctrl_params()
                p.utime, p.request_id, p.sender_id, p.mask, p.w_per_s = 0, rid, sender, 2, 1.0
                lc.publish("SATMD_PARAMS", p.encode())
            else:
                q = ctrl_config_req()
                q.utime, q.request_id, q.sender_id = 0, rid, sender
                q.op, q.key, q.value = ((0, "w_per_s", 0.0), (1, "w_per_s", 1.0),
                                        (3, "", 0.0))[kind]
                lc.publish("SATMD_CONFIG", q.encode())
            rid += 1
        time.sleep(0.005)
    sent["n"] = rid - FIRST_ID
    sent["s"] = time.monotonic() - t0


def command_times(log_path: str) -> list:
    """The damper commands' publish times (utime, us) in the log, in order."""
    import lcm
    damper_cmd, = lcmlog.lcm_types("damper_cmd")
    return [damper_cmd.decode(e.data).utime for e in lcm.EventLog(log_path, "r")
            if e.channel == "SATMD_CMD"]


def stalls(t: list, rate_hz: float = RATE_HZ, min_periods: float = 3.0) -> list:
    """The loop's stalls in command times t: gaps between consecutive damper commands of
    more than min_periods periods, as (start, end) utimes in us, longest first."""
    gaps = [(a, b) for a, b in zip(t, t[1:]) if b - a > min_periods * 1e6 / rate_hz]
    return sorted(gaps, key=lambda g: g[0] - g[1])


def own_jitter_p99_us(t: list, machine: list, rate_hz: float = RATE_HZ) -> float:
    """p99 of |interval - period| between consecutive commands, over the intervals that no
    gap of the probe overlaps: the loop's jitter without the machine's stalls (the
    controller's own p99 counts every step, those stalls' too)."""
    import bisect
    period = 1e6 / rate_hz
    starts = sorted(machine)
    dev = []
    for a, b in zip(t, t[1:]):
        # the last gap that starts before b: the gaps follow one another, so it is the one
        # that ends last of those, and (a, b) overlaps a gap if it overlaps that one
        i = bisect.bisect_left(starts, (b, b))
        if i and starts[i - 1][1] > a:
            continue
        dev.append(abs((b - a) - period))
    if not dev:
        return float("nan")
    dev.sort()
    return float(dev[min(len(dev) - 1, int(0.99 * len(dev)))])


def probe_gaps(path: str) -> list:
    """satmd-stall-probe's gaps, (start, end) utimes in us; a LoopError when it wrote no
    result (it did not start, or did not end on SIGTERM) or lost gaps."""
    try:
        with open(path) as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise lcm_run.LoopError(f"satmd-stall-probe wrote no result: {e}") from None
    if not lines or not lines[0].startswith("# satmd-stall-probe "):
        raise lcm_run.LoopError(f"satmd-stall-probe: {path}: no header line (it did not end)")
    if " lost=0 " not in lines[0] + " ":
        raise lcm_run.LoopError(f"satmd-stall-probe lost gaps: {lines[0]}")
    return [tuple(int(x) for x in ln.split()) for ln in lines[1:]]


def machine_share(stall, gaps) -> float:
    """How much of a loop stall's lost time (all but one period) the probe's gaps cover:
    1 when the whole CPU was away (the machine's stall), 0 when only the loop was."""
    a, b = stall
    lost = (b - a) - 1e6 / RATE_HZ
    covered = sum(max(0, min(b, gb) - max(a, ga)) for ga, gb in gaps)
    return min(1.0, covered / lost) if lost > 0 else 1.0


def probe_start(out):
    """satmd-stall-probe on the loop's CPU, above the loop's priorities (satmd-ctrl 80,
    rig-emu 50), until SIGTERM; None without SCHED_FIFO (at the loop's own priority, a
    busy loop would delay the probe too, and its own stalls would read as the machine's:
    then no stall is counted as the machine's)."""
    rt = rt_prefix(90)
    if not rt:
        return None
    err = binaries.spool()
    p = subprocess.Popen([*pin("loop"), *rt, binaries.stall_probe_path(),
                          "--period-us", "1000", "--gap-us", "3000", out],
                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err,
                         preexec_fn=die_with_parent)
    p.err = err
    return p


def probe_stop(probe):
    """SIGTERM, and its exit status checked (SIGKILL after 10 s); the probe's result file is
    then complete (probe_gaps reads it)."""
    if probe is None:
        return
    probe.terminate()
    try:
        rc = probe.wait(timeout=10)
    except subprocess.TimeoutExpired:
        probe.kill()
        probe.wait()
        raise lcm_run.LoopError("satmd-stall-probe did not end on SIGTERM") from None
    if rc != 0:
        why = binaries.spooled(probe.err).strip().splitlines()
        raise lcm_run.LoopError(f"satmd-stall-probe exited {rc}: {why[-1] if why else ''}")


def run_once(out_dir, seconds, rate, flood):
    """One run (flood: with the flooder), inside a namespace; its figures."""
    bus = Bus()
    done, sent = threading.Event(), {"n": 0, "s": 0.0}
    ft = threading.Thread(target=flooder, args=(bus, done, sent, seconds, rate),
                          daemon=True) if flood else None
    if ft:
        ft.start()
    out = os.path.join(out_dir, "flood" if flood else "quiet")
    os.makedirs(out, exist_ok=True)
    probe_out = os.path.join(out, "stall_probe.txt")
    probe = probe_start(probe_out)
    try:
        doc = lcm_run.run_loop("fw-davbg", sets=[f"excitation.duration_s={seconds:g}"],
                               out_dir=out, realtime=True,
                               ctrl_args=[f"--config-file={os.path.join(out, 'cfg.blk')}"])
    finally:
        done.set()
        probe_stop(probe)
    if ft:
        ft.join()
    time.sleep(0.2)
    bus.stop.set()
    bus.t.join()
    c = doc["counters"]["controller"]
    st = bus.status
    r = {"overruns": c["ctrl_overruns"], "jitter_p99_us": c["ctrl_jitter_p99_us"],
         "jitter_max_us": c["ctrl_jitter_max_us"], "steps": c["ctrl_steps"],
         "steps_failsafe": st.steps_failsafe if st else None,
         "steps_without_controller": c["steps_without_controller"],
         "controller_losses": c["controller_losses"],
         "commands_applied": c["commands_applied"], "frames": doc["counters"]["frames"],
         "controller": doc["controller"]}
    t_cmd = command_times(os.path.join(out, "fw-davbg.lcm"))
    gaps = stalls(t_cmd)
    machine = probe_gaps(probe_out) if probe is not None else []
    # a stall the probe's gaps cover for the most part is the machine's (the CPU was away
    # from the highest priority too: a hypervisor, the kernel's real-time throttling);
    # the rest are the loop's own, which a flood that starves the loop would add
    shares = [machine_share(g, machine) for g in gaps]
    theirs = [g for g, x in zip(gaps, shares) if x >= 0.5]
    own = [g for g, x in zip(gaps, shares) if x < 0.5]
    ms = [(b - a) / 1e3 for a, b in gaps]
    r.update(stalls=len(gaps), stall_max_ms=ms[0] if ms else 0.0,
             machine_stalls=len(theirs), own_stalls=len(own),
             own_stall_max_ms=(own[0][1] - own[0][0]) / 1e3 if own else 0.0,
             # periods the machine's stalls cost (one overrun per period lost)
             overruns_in_machine_stalls=sum(max(0, round((b - a) * RATE_HZ / 1e6) - 1)
                                            for a, b in theirs),
             # every stall: start, end (utime, us) and how much of it the probe covers
             stall_list=[(a, b, round(x, 3)) for (a, b), x in zip(gaps, shares)],
             own_jitter_p99_us=own_jitter_p99_us(t_cmd, machine),
             probe=probe is not None, probe_gaps=len(machine),
             probe_gap_max_ms=max(((b - a) / 1e3 for a, b in machine), default=0.0))
    if flood:
        import re
        m = re.search(r"requests (\d+) served", doc["controller"] or "")
        r.update(sent=sent["n"], sent_per_s=sent["n"] / max(sent["s"], 1e-9),
                 answered=len(bus.acks),  # as this (busy) process saw them
                 served=int(m.group(1)) if m else None,  # as the controller counted them
                 **{k: getattr(st, k, None) for k in (  # None: a build without them
                     "requests_limited", "requests_dropped", "requests_deferred",
                     "log_dropped")})
    return r


def run_flood(out_dir: str, seconds: float = 8.0, rate: float = 5000.0) -> dict:
    """Both runs, the quiet one first; in a fresh namespace unless already in one."""
    if lcm_netns.inside():
        return {"seconds": seconds, "rate": rate,
                "quiet": run_once(out_dir, seconds, rate, False),
                "flood": run_once(out_dir, seconds, rate, True)}
    p = lcm_netns.run([sys.executable, "-m", "satmd_tools.bus.lcm_flood", out_dir, str(seconds),
                       str(rate)], capture_output=True, text=True, timeout=60 + 4 * seconds)
    lines = [ln for ln in p.stdout.splitlines() if ln.strip()]
    if p.returncode != 0 or not lines:
        raise lcm_run.LoopError((p.stderr.strip().splitlines() or [f"exit {p.returncode}"])[-1])
    return json.loads(lines[-1])


def main(argv=None) -> int:
    a = sys.argv[1:] if argv is None else argv
    seconds = float(a[1]) if len(a) > 1 else 8.0
    rate = float(a[2]) if len(a) > 2 else 5000.0
    print(json.dumps(run_flood(a[0], seconds, rate)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
