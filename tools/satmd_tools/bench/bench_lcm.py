"""LCM benchmarks (discovered by satmd_tools.bench; `make bench-lcm` runs only these):
satmd-ctrl against rig-emu over udpm in a private namespace (satmd_tools.bus.lcm_run), in
lockstep and in real time, sample-triggered and on the controller's own 500 Hz timerfd
(ticks phase-locked 150 us after the rig's frames, and once free-running), quiet and under a
flood of operator requests (satmd_tools.bus.lcm_flood). The targets are in the figures'
notes; the machine's load is printed beside them because it moves them a lot.
"""

from __future__ import annotations

import os
import tempfile

from ..bus import lcm_run
from . import Figure

SWEEP_S = 100.0


def _load():
    try:
        return "load avg %.1f" % os.getloadavg()[0]
    except OSError:
        return ""


def _run(**kw):
    """The loop's document and the controller's counters in it."""
    with tempfile.TemporaryDirectory(prefix="satmd-bench-lcm-") as d:
        doc = lcm_run.run_loop("fw-davbg", out_dir=d, **kw)
    return doc, doc["counters"]["controller"]


def bench_lcm_lockstep():
    """Lockstep over LCM: a fw-davbg sweep, simulated s per wall s."""
    doc, c = _run(sets=[f"excitation.duration_s={SWEEP_S:g}"])
    ratio = doc["sim_s"] / doc["wall_s"]
    yield Figure("lcm lockstep: simulated s per wall s", ratio, "x",
                 f"target >= 50x: {ratio / 50:.2f} of it; {SWEEP_S:g} s sweep in "
                 f"{doc['wall_s']:.2f} s; {_load()}")
    yield Figure("lcm lockstep: frame->command round trip median", c["rtt_median_us"], "us")
    yield Figure("lcm lockstep: frame->command round trip p99", c["rtt_p99_us"], "us")
    yield Figure("lcm lockstep: timeouts", c["timeouts"], "", "must be 0")


def bench_lcm_realtime_latency():
    """Real time, controller stepping on each frame: round trip as the rig measures it."""
    doc, c = _run(sets=["excitation.duration_s=10"], realtime=True, ctrl_args=["--mode=lockstep"])
    yield Figure("lcm real time: round trip median", c["rtt_median_us"], "us",
                 f"{int(c['rtt_samples'])} frames; {_load()}")
    yield Figure("lcm real time: round trip p99", c["rtt_p99_us"], "us",
                 f"target < 1000 us: {'met' if c['rtt_p99_us'] < 1000 else 'NOT met'}")
    yield Figure("lcm real time: round trip max", c["rtt_max_us"], "us")
    yield Figure("lcm real time: rig steps late (> 1 step)", c["late_steps"], "",
                 f"of {int(doc['counters']['steps'])}; max lag {c['max_lag_us']:.0f} us")


def bench_lcm_fixed_rate_jitter():
    """Real time, controller on its own 500 Hz timerfd: its period jitter."""
    doc, c = _run(sets=["excitation.duration_s=10"], realtime=True)
    yield Figure("lcm fixed-rate ctrl: period jitter p99", c["ctrl_jitter_p99_us"], "us",
                 f"{_load()}; {doc['controller'].split(';')[-1].strip()}")
    yield Figure("lcm fixed-rate ctrl: period jitter max", c["ctrl_jitter_max_us"], "us")
    yield Figure("lcm fixed-rate ctrl: overruns", c["ctrl_overruns"], "",
                 "late ticks + missed timer expirations")
    yield Figure("lcm fixed-rate ctrl: frame->command median", c["rtt_median_us"], "us",
                 "includes the 150 us tick phase")
    yield Figure("lcm fixed-rate ctrl: frame->command p99", c["rtt_p99_us"], "us")
    doc, c = _run(sets=["excitation.duration_s=5"], realtime=True, ctrl_args=["--align-us=0"])
    yield Figure("lcm fixed-rate ctrl, timer unaligned: frame->command median",
                 c["rtt_median_us"], "us", "the frame waits for the next tick (0..2 ms)")
    yield Figure("lcm fixed-rate ctrl, timer unaligned: period jitter p99",
                 c["ctrl_jitter_p99_us"], "us")


def bench_lcm_request_flood():
    """Real time, fixed rate: the loop quiet and under a flood of requests (8 s each)."""
    from ..bus import lcm_flood
    with tempfile.TemporaryDirectory(prefix="satmd-bench-flood-") as d:
        r = lcm_flood.run_flood(d, seconds=8.0, rate=5000.0)
    q, f = r["quiet"], r["flood"]
    yield Figure("lcm flood: requests per second sent", f["sent_per_s"], "/s",
                 f"{f['sent']} requests; {_load()}")
    for key, name, unit in (("overruns", "overruns", ""), ("jitter_p99_us", "jitter p99", "us"),
                            ("jitter_max_us", "jitter max", "us"),
                            ("steps_failsafe", "fail-safe steps", "")):
        yield Figure(f"lcm flood: {name}", f[key], unit, f"quiet run: {q[key]:g}")
    yield Figure("lcm flood: the loop's own stalls (> 3 periods)", f["own_stalls"], "",
                 f"longest {f['own_stall_max_ms']:.1f} ms; quiet run {q['own_stalls']}; the "
                 f"machine's (satmd-stall-probe saw them too): {f['machine_stalls']}, "
                 f"{f['overruns_in_machine_stalls']} overruns (quiet {q['machine_stalls']})")
    books = (f["served"] or 0) + f["requests_limited"] + f["requests_dropped"]
    yield Figure("lcm flood: requests served (answered)", f["served"], "",
                 f"answers seen {f['answered']}; over their sender's rate "
                 f"{f['requests_limited']}, queue full {f['requests_dropped']}; "
                 f"{f['sent'] - books} of {f['sent']} never reached the controller")
