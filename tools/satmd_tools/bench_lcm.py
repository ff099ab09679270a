"""LCM benchmarks (discovered by satmd_tools.bench; `make bench-lcm` runs only these).

* lockstep: satmd-ctrl against rig-emu over udpm in a private namespace, fw-davbg sweep:
  simulated seconds per wall second (target >= 50x for the 500 Hz loop) and the
  frame -> command round trip as the rig measures it;
* real time, sample-triggered controller (satmd-ctrl --mode lockstep against the
  free-running rig): frame -> command round trip median / p99 (target p99 < 1 ms);
* real time, fixed-rate controller (timerfd 500 Hz, ticks phase-locked 150 us after the
  rig's frames): the controller's period jitter p99 / max and overruns, as it reports them
  in ctrl_status, and the frame -> command latency (150 us of it is the chosen phase);
  and once unaligned (free-running timer: the frame waits 0..2 ms for the next tick).
Figures only; the machine's load is printed beside them because it moves them a lot.
"""

from __future__ import annotations

import os
import tempfile

from . import lcm_run
from .bench import Figure

SWEEP_S = 100.0


def _load():
    try:
        return "load avg %.1f" % os.getloadavg()[0]
    except OSError:
        return ""


def _run(**kw):
    with tempfile.TemporaryDirectory(prefix="satmd-bench-lcm-") as d:
        return lcm_run.run_loop("fw-davbg", out_dir=d, **kw)


def bench_lcm_lockstep():
    """Lockstep over LCM: a fw-davbg sweep, simulated s per wall s."""
    doc = _run(sets=[f"excitation.duration_s={SWEEP_S:g}"])
    c = doc["counters"]["controller"]
    ratio = doc["sim_s"] / doc["wall_s"]
    yield Figure("lcm lockstep: simulated s per wall s", ratio, "x",
                 f"target >= 50x: {ratio / 50:.2f} of it; {SWEEP_S:g} s sweep in "
                 f"{doc['wall_s']:.2f} s; {_load()}")
    yield Figure("lcm lockstep: frame->command round trip median", c["rtt_median_us"], "us")
    yield Figure("lcm lockstep: frame->command round trip p99", c["rtt_p99_us"], "us")
    yield Figure("lcm lockstep: timeouts", c["timeouts"], "", "must be 0")


def bench_lcm_realtime_latency():
    """Real time, controller stepping on each frame: round trip as the rig measures it."""
    doc = _run(sets=["excitation.duration_s=10"], realtime=True, ctrl_args=["--mode=lockstep"])
    c = doc["counters"]["controller"]
    yield Figure("lcm real time: round trip median", c["rtt_median_us"], "us",
                 f"{int(c['rtt_samples'])} frames; {_load()}")
    yield Figure("lcm real time: round trip p99", c["rtt_p99_us"], "us",
                 f"target < 1000 us: {'met' if c['rtt_p99_us'] < 1000 else 'NOT met'}")
    yield Figure("lcm real time: round trip max", c["rtt_max_us"], "us")
    yield Figure("lcm real time: rig steps late (> 1 step)", c["late_steps"], "",
                 f"of {int(doc['counters']['steps'])}; max lag {c['max_lag_us']:.0f} us")


def bench_lcm_fixed_rate_jitter():
    """Real time, controller on its own 500 Hz timerfd: its period jitter."""
    doc = _run(sets=["excitation.duration_s=10"], realtime=True)
    c = doc["counters"]["controller"]
    yield Figure("lcm fixed-rate ctrl: period jitter p99", c["ctrl_jitter_p99_us"], "us",
                 f"{_load()}; {doc['controller'].split(';')[-1].strip()}")
    yield Figure("lcm fixed-rate ctrl: period jitter max", c["ctrl_jitter_max_us"], "us")
    yield Figure("lcm fixed-rate ctrl: overruns", c["ctrl_overruns"], "",
                 "late ticks + missed timer expirations")
    yield Figure("lcm fixed-rate ctrl: frame->command median", c["rtt_median_us"], "us",
                 "includes the 150 us tick phase")
    yield Figure("lcm fixed-rate ctrl: frame->command p99", c["rtt_p99_us"], "us")
    doc = _run(sets=["excitation.duration_s=5"], realtime=True, ctrl_args=["--align-us=0"])
    c = doc["counters"]["controller"]
    yield Figure("lcm fixed-rate ctrl, timer unaligned: frame->command median",
                 c["rtt_median_us"], "us", "the frame waits for the next tick (0..2 ms)")
    yield Figure("lcm fixed-rate ctrl, timer unaligned: period jitter p99",
                 c["ctrl_jitter_p99_us"], "us")
