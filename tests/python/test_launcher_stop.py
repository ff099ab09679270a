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
    p = launcher.start(argv, stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    return p


def _with_sigint_ignored(fn):
    """fn() while this process ignores SIGINT, as a launcher started in the background by a
    non-interactive shell does (`cmd &`): the disposition children inherit across exec."""
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return fn()
    finally:
        signal.signal(signal.SIGINT, old)


def test_a_child_of_a_launcher_that_ignores_sigint_still_stops_on_sigint():
    # sh cannot trap a signal ignored on entry: without the launcher's reset it runs on
    # to the SIGKILL at the timeout (-9)
    p = _with_sigint_ignored(lambda: _started(
        ["sh", "-c", "trap 'exit 0' INT; echo ready; while :; do sleep 0.05; done"]))
    launcher.stop(p, signal.SIGINT, timeout_s=3.0, resend_s=0.3)
    assert p.returncode == 0, p.returncode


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
