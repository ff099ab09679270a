"""satmd-stall-probe tells the machine's stalls of the loop's CPU from the loop's own.

The flood test (test_flood.py) leaves the machine's stalls out of its bounds; this checks
the split it relies on. fw-davbg over LCM in real time (fixed-rate satmd-ctrl, 500 Hz),
5 s, with two kinds of stall made on purpose:

* the machine's: three times, a process at SCHED_FIFO 95 (above the probe's 90 and the
  loop's 80 and 50) spins ~30 ms on the loop's CPU. No process below it runs, the probe
  included;
* the loop's own: three times, satmd-ctrl is stopped for 30 ms (SIGSTOP, SIGCONT). The CPU
  is free meanwhile, and the probe runs on time (at least two of the three must read so: a
  stall of the machine may fall in the same 30 ms).

Both start once the run's satmd-ctrl is there and has run for a second.

Expected: each stall made is the longest stall of the loop (commands more than 3 periods
apart) in its window, of its kind: the machine's at least 26 ms (a spin measured 53 ms here, interpreter start
included) and covered by the probe's gaps, the loop's own from 30 ms to the stop's length
+ 10 ms and not; at least
3 x 12 overruns counted as the machine's.
"""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from satmd_tools import binaries
from satmd_tools.bus import lcm_flood, lcm_netns
from satmd_tools.bus.launcher import pin, rt_prefix

SPIN = "import time\nt = time.monotonic()\nwhile time.monotonic() - t < 0.03: pass"


def test_probe_refuses_bad_options(tmp_path):
    probe = binaries.stall_probe_path()
    for args, said in ((["--period-us", "5"], "--period-us 5: not an integer in 100..100000"),
                       (["--gap-us", "500"], "--gap-us 500: must exceed --period-us 1000"),
                       (["--seconds", "x"], "--seconds x: not an integer in 0..86400"),
                       (["--bogus", "1"], "unknown option --bogus"),
                       ([], "usage: satmd-stall-probe")):
        p = subprocess.run([probe, *args, *([str(tmp_path / "o.txt")] if args else [])],
                           capture_output=True, text=True, timeout=10)
        assert p.returncode == 2 and said in p.stderr, (args, p.returncode, p.stderr)
    p = subprocess.run([probe, "--seconds", "1", str(tmp_path / "no" / "o.txt")],
                       capture_output=True, text=True, timeout=10)
    assert p.returncode == 1 and "o.txt: No such file or directory" in p.stderr, p.stderr


def _controller_pid(out):
    """satmd-ctrl of this run (its --config-file is under out)."""
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/cmdline", "rb") as f:
                    argv = f.read().split(b"\0")
            except OSError:
                continue
            if argv and argv[0].endswith(b"satmd-ctrl") and any(out.encode() in a for a in argv):
                return int(d)
    return None


def _inject(out, cpu, made):
    # once the run's controller is there and the loop has run a second (its start-up
    # takes longer on a loaded machine)
    t_end = time.monotonic() + 20
    while made["pid"] is None and time.monotonic() < t_end:
        made["pid"] = _controller_pid(out)
        time.sleep(0.05)
    if made["pid"] is None:
        return
    time.sleep(1.0)
    for _ in range(3):  # the machine's: above everything on that CPU
        t0 = time.time()
        subprocess.run(["chrt", "-f", "95", "taskset", "-c", str(cpu), sys.executable,
                        "-c", SPIN], check=True, timeout=10)
        made["machine"].append((t0 * 1e6, time.time() * 1e6))
        time.sleep(0.3)
    for _ in range(3):  # the loop's own: the CPU stays free
        t0 = time.time()
        os.kill(made["pid"], signal.SIGSTOP)
        try:
            time.sleep(0.03)
        finally:
            os.kill(made["pid"], signal.SIGCONT)
        made["own"].append((t0 * 1e6, time.time() * 1e6))
        time.sleep(0.3)


def _run(out_dir):
    """inside a namespace: the loop, the stalls made beside it; the run's figures"""
    out = os.path.join(out_dir, "quiet")
    made = {"machine": [], "own": [], "pid": None}  # pid: set by _inject
    t = threading.Thread(target=_inject, args=(out, (os.cpu_count() or 1) - 1, made),
                         daemon=True)
    t.start()
    r = lcm_flood.run_once(out_dir, 5.0, 0.0, False)
    t.join(timeout=10)
    r["made"] = made
    return r


def _stalls_within(r, window):
    """the loop's stalls that overlap a window (wall clock, us) of a stall made"""
    a, b = window
    return [s for s in r["stall_list"] if s[0] < b and s[1] > a]


@pytest.mark.alone  # its stalls are counted: no other loop beside
@pytest.mark.realtime
def test_probe_tells_the_machines_stalls_from_the_loops(built, tmp_path):
    if not rt_prefix(95) or not pin("loop"):
        pytest.skip("needs SCHED_FIFO up to priority 95 (chrt) and 2 CPUs: the probe ranks "
                    "above the loop, the stalls made above the probe")
    if lcm_netns.inside():
        r = _run(str(tmp_path))
    else:
        import json
        p = lcm_netns.run([sys.executable, "-c",
                           "import json, sys; sys.path[:0] = sys.argv[2:]\n"
                           "from test_stall_probe import _run\n"
                           "print(json.dumps(_run(sys.argv[1])))",
                           str(tmp_path), os.path.dirname(__file__),
                           os.path.join(os.path.dirname(os.path.dirname(
                               os.path.dirname(os.path.abspath(__file__)))), "tools")],
                          capture_output=True, text=True, timeout=90)
        assert p.returncode == 0, p.stderr[-2000:]
        r = json.loads(p.stdout.strip().splitlines()[-1])
    r.pop("controller", None)
    print("\nstall probe figures:", r)
    made = r["made"]
    assert made["pid"] and len(made["machine"]) == 3 and len(made["own"]) == 3, r
    # each stall made is the longest stall of the loop in its window, of the right kind
    # (the machine's: the probe's gaps cover at least half of it). The spinning process
    # stalls the CPU at its exit too (a clean-clone run: 52 ms, then 8 ms 15 ms later,
    # both the machine's), and on a loaded machine others may come on top
    for w in made["machine"]:
        s = _stalls_within(r, w)
        assert s and s[0][2] >= 0.5, ("the machine's", w, s, r)
        assert (s[0][1] - s[0][0]) / 1e3 >= 26.0, ("the machine's", w, s, r)
    # the loop's own: a stall of the machine can fall in the same 30 ms (a clean-clone run
    # on a noisy machine: the probe saw 54 % of one stop away, and counted it the machine's,
    # as it should), so two of the three stops must read as the loop's own
    own = 0
    for w in made["own"]:
        s = _stalls_within(r, w)
        assert s, ("the loop's own", w, r)
        # as long as the stop lasted (this process's sleep, longer on a loaded machine),
        # give or take the periods around it
        stop_ms = (w[1] - w[0]) / 1e3
        assert 30.0 <= (s[0][1] - s[0][0]) / 1e3 <= stop_ms + 10.0, ("the loop's own", w, s, r)
        own += s[0][2] < 0.5
    assert own >= 2, ("the loop's own", made["own"], r)
    assert r["machine_stalls"] >= 3 and r["overruns_in_machine_stalls"] >= 3 * 12, r
    assert r["own_stalls"] >= 2, r
    assert r["controller_losses"] == 0 and r["steps_without_controller"] == 0, r
