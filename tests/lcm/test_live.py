"""`./satmd live`: a real-time loop in one named namespace that `./satmd set` and
`./satmd analyze --follow`, started as separate commands from the host's namespace, join by
themselves; a parameter change shows in the followed RMS; nothing is left behind."""

import json
import os
import signal
import subprocess
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SATMD = os.path.join(ROOT, "satmd")


def satmd(*args, env, timeout=60):
    return subprocess.run([SATMD, *args], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=ROOT)


def follow(env, spans):
    p = satmd("analyze", "--follow", "--json", "--spans", str(spans), "--span", "2", env=env)
    assert p.returncode == 0, p.stderr
    return [json.loads(ln) for ln in p.stdout.splitlines() if ln.strip()]


@pytest.fixture
def live_env(tmp_path):
    env = dict(os.environ, SATMD_LIVE_NS=f"satmd-live-test-{os.getpid()}")
    env.pop("SATMD_NETNS", None)
    env.pop("LCM_DEFAULT_URL", None)
    return env


def test_set_and_follow_refuse_without_a_live_loop(built, live_env):
    for args in (("set", "w=30"), ("analyze", "--follow")):
        p = satmd(*args, env=live_env)
        assert p.returncode == 1
        assert "no live loop" in p.stderr and "./satmd live" in p.stderr


@pytest.mark.realtime
def test_live_loop_joined_by_set_and_follow(built, live_env, tmp_path):
    ns = live_env["SATMD_LIVE_NS"]
    loop = subprocess.Popen([SATMD, "live", "--duration", "60", "--spy", "off", "--out",
                             str(tmp_path), "--set", "controller.w_per_s=115"],
                            env=live_env, cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        for _ in range(100):
            if os.path.exists(f"/run/netns/{ns}"):
                break
            time.sleep(0.1)
        again = satmd("live", "--spy", "off", env=live_env)
        assert again.returncode == 1 and "already running" in again.stderr
        before = follow(live_env, 4)[1:]  # the first span may hold the start-up transient
        assert all(s["w_per_s"] == 115 for s in before)
        # a follower running across the change: the span ends at it, the next names it
        # (5 spans of 2 s, the change after 4.5 s: room for a slow start of either tool)
        fp = subprocess.Popen([SATMD, "analyze", "--follow", "--json", "--spans", "5",
                               "--span", "2"], env=live_env, cwd=ROOT, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
        time.sleep(4.5)
        p = satmd("set", "w=15", env=live_env)
        assert p.returncode == 0 and "accepted" in p.stdout, p.stdout + p.stderr
        fout, ferr = fp.communicate(timeout=60)
        assert fp.returncode == 0, ferr
        spans = [json.loads(ln) for ln in fout.splitlines() if ln.strip()]
        (ch,) = [s for s in spans if s.get("changed")]
        assert [(c["key"], c["old"], c["new"], c["sender"]) for c in ch["changed"]] == [
            ("w_per_s", 115.0, 15.0, 1)]
        assert ch["w_per_s"] == 15 and spans[spans.index(ch) - 1]["w_per_s"] == 115
        follow(live_env, 1)  # the response settles
        after = follow(live_env, 3)
        assert all(s["w_per_s"] == 15 for s in after)
        rms_b = sum(s["x_rms_um"] for s in before) / len(before)
        rms_a = sum(s["x_rms_um"] for s in after) / len(after)
        # w = 115 -> 15 at 24 Hz: about 27 um -> 20 um of RMS primary displacement
        assert rms_a < 0.9 * rms_b, (rms_b, rms_a)
        assert all(abs(s["f_exc_hz"] - 24.0) < 1e-9 for s in before + after)
    finally:
        loop.send_signal(signal.SIGINT)
        loop.communicate(timeout=30)
    assert not os.path.exists(f"/run/netns/{ns}")
