"""A real-time loop holds its period while requests flood it (issue 17, rows 1 and 6).

fw-davbg over LCM in real time (rig-emu --realtime against satmd-ctrl at 500 Hz, fixed
rate), 8 s, in one process: once without requests, once while a flooder publishes
requests at up to 5000 per second (1600 .. 3700 reached from Python on a loaded machine:
configuration reads, refused writes, refused LOADs, refused ctrl_params, sender ids -1 ..
15; satmd_tools/bus/lcm_flood.py). Asserted with generous bounds (a loaded 2-core machine):
no controller loss, no step without a controller, at most 3 fail-safe steps, 97 % of the
commands applied, overruns within max(10, 0.5 % of the steps) of the quiet run and the
p99 of the commands' interval jitter within max(500 us, 4x quiet), the machine's stalls of
the loop's CPU (those satmd-stall-probe saw too) left out of both; the loop's own stalls
within max(50 ms, 3x the quiet run's longest) and at most 10 more than quiet; every stall
within 1 s; the controller's books: every request it received served (answered) or counted
(over its sender's rate, queue full), at least 90 % of those sent received. The figures are
printed (pytest -s) and in `make bench` (bench_lcm_request_flood).

Before the fix (the previous build, this flood from the loop's first step, 3200 per
second): jitter p99 1064 us (quiet 40), 11 fail-safe steps, 170 steps without a frame,
4758 of 28 845 requests neither answered nor counted; a flood that starts before the rig
kept the rig from starting at all ("no ctrl_status from a controller within 5 s": the
idle heartbeat waited for 100 ms without a datagram). The issue's probe: 13 000 GETs per
second, 34 overruns (quiet 1), jitter max 27.7 ms (3.9), 5 fail-safe steps.
"""

import json

import pytest

from satmd_tools.bus import lcm_flood


@pytest.mark.alone  # its quiet and flood phases are compared: no other loop beside
def test_flood_of_requests_keeps_the_real_time_loop(built, tmp_path):
    r = lcm_flood.run_flood(str(tmp_path), seconds=8.0, rate=5000.0)
    q, f = r["quiet"], r["flood"]
    print("\nflood figures:", json.dumps({k: {kk: v for kk, v in x.items() if kk not in ("controller", "stall_list")}
                                          for k, x in (("quiet", q), ("flood", f))}))
    assert f["sent_per_s"] >= 1000, f  # thousands per second reached the controller
    for x in (q, f):
        assert x["controller_losses"] == 0 and x["steps_without_controller"] == 0, x
        assert x["steps_failsafe"] <= 3, x  # measured 0..1 here at load average 16
        # every frame answered but those the machine's stalls took (below)
        assert x["commands_applied"] >= 0.97 * x["frames"] - x["overruns_in_machine_stalls"], x
    # overruns and stalls: the flooder is a Python thread on the same 2 cores as the loop
    # (a real sender has its own CPU; this one is kept off the loop's), and make test runs
    # other lanes beside; a clean-clone run at load ~3 measured 12 overruns in 3975 steps
    # and one 11.1 ms delay (quiet 0 and 0.48 ms) with 0 fail-safe steps and 99 % of the
    # commands applied. The machine stalls the CPU that rig and controller share (both
    # SCHED_FIFO, pinned to it) now and then: one 100 ms gap (50 overruns) in one CI run,
    # eight of 6..34 ms (65 overruns, p99 396 us, 0 steps without a controller) in
    # another. satmd-stall-probe, above both on that CPU, sees those stalls too, and the
    # loop stalls it covers are left out of the overrun bound; the loop's own stalls (the
    # probe ran meanwhile) are held to 50 ms and to 10 more than quiet. A flood that
    # starves the loop (the previous build: 170 steps without a frame, jitter p99
    # 1064 us) stalls the loop, not the CPU, and still fails these.
    assert f["stall_max_ms"] <= 1000.0, f
    assert f["overruns"] - f["overruns_in_machine_stalls"] <= \
        q["overruns"] - q["overruns_in_machine_stalls"] + max(10, 0.005 * f["steps"]), (q, f)
    # the jitter of the commands' intervals outside the machine's stalls (the controller's
    # own p99 counts those: 553 us at 56 overruns in one clean-clone run, quiet 51)
    assert f["own_jitter_p99_us"] <= max(500.0, 4 * q["own_jitter_p99_us"]), (q, f)
    assert f["own_stall_max_ms"] <= max(50.0, 3 * q["own_stall_max_ms"]), (q, f)
    assert f["own_stalls"] <= q["own_stalls"] + 10, (q, f)
    # every request the controller received served (answered) or counted as not served;
    # under heavy load the kernel may drop datagrams on a full socket before either
    # process sees them (measured: 0 of 34 667 at load 14, 2259 of 20 929 with a VM
    # running beside), so the books are checked from the controller's side
    books = f["served"] + f["requests_limited"] + f["requests_dropped"]
    assert 0.9 * f["sent"] <= books <= f["sent"], f
    assert f["answered"] <= f["served"] and f["answered"] >= 0.9 * f["served"], f
    assert f["served"] >= 0.3 * f["sent"]
