"""launcher.stop sends its signal again until the child ends: a child that lost the first
one (it reached the child before its exec, or before the child set up its handler) still
stops cleanly instead of being killed at the timeout."""

import signal
import subprocess
import time

from satmd_tools.bus import launcher

# exits 0 on the second SIGINT only (the first one is the "lost" one)
TWICE = ["sh", "-c", "n=0; trap 'n=$((n + 1)); [ $n -ge 2 ] && exit 0' INT; "
         "echo ready; while :; do sleep 0.05; done"]


def _started(argv):
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    return p


def test_a_lost_first_signal_still_stops_the_child_cleanly():
    p = _started(TWICE)
    t0 = time.monotonic()
    launcher.stop(p, signal.SIGINT, timeout_s=5.0, resend_s=0.3)
    assert p.returncode == 0, p.returncode   # ended by the signal, not SIGKILL (-9)
    assert time.monotonic() - t0 < 3.0


def test_a_child_that_ignores_the_signal_is_killed_at_the_timeout():
    p = _started(["sh", "-c", "trap '' INT; echo ready; while :; do sleep 0.05; done"])
    t0 = time.monotonic()
    launcher.stop(p, signal.SIGINT, timeout_s=1.0, resend_s=0.3)
    assert p.returncode == -9
    assert 0.9 < time.monotonic() - t0 < 3.0
