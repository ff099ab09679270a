"""`./satmd live --stop` keeps its word, and the live loop boots what `config save` stored.

The loop is started as a non-interactive shell starts a background job (`sh -c '... &'`:
SIGINT and SIGQUIT ignored), which a SIGINT-only stop could not end."""

import os
import signal
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SATMD = os.path.join(ROOT, "satmd")
sys.path.insert(0, os.path.join(ROOT, "tools"))

from satmd_tools import live  # noqa: E402
from slow_fsync import slow_fsync_env  # noqa: E402


def satmd(*args, env, timeout=60):
    return subprocess.run([SATMD, *args], capture_output=True, text=True, env=env,
                          timeout=timeout, cwd=ROOT)


def _env(tag):
    env = dict(os.environ, SATMD_LIVE_NS=f"satmd-live-{tag}-{os.getpid()}")
    env.pop("SATMD_NETNS", None)
    env.pop("LCM_DEFAULT_URL", None)
    return env


def log_tail(out, n=30):
    """The end of every live loop's output so far (OUT.log: each start appends to it)."""
    try:
        with open(f"{out}.log") as fh:
            lines = fh.read().splitlines()
    except OSError as e:
        return f"(no live log: {e})"
    return "\n--- the live loop's output (" + f"{out}.log" + ", last lines) ---\n" + \
        "\n".join(lines[-n:])


def start_in_background(env, out):
    """`./satmd live` as `sh -c 'cmd &'` starts it: SIGINT ignored; returns its pid."""
    ns = env["SATMD_LIVE_NS"]
    sh = subprocess.run(["sh", "-c", f"'{SATMD}' live --spy off --duration 120 --out '{out}' "
                                     f">> '{out}.log' 2>&1 & echo $!"],
                        capture_output=True, text=True, env=env, cwd=ROOT, timeout=10)
    pid = int(sh.stdout.split()[-1])
    with open(f"/proc/{pid}/status") as fh:  # the premise: this job ignores SIGINT
        ign = int(next(ln for ln in fh if ln.startswith("SigIgn")).split()[1], 16)
    assert ign & (1 << (signal.SIGINT - 1)), "sh did not start the job with SIGINT ignored"
    for _ in range(200):  # the namespace, then the controller answering
        if os.path.exists(f"/run/netns/{ns}"):
            p = satmd("config", "get", "w_per_s", env=env)
            if p.returncode == 0:
                return pid
        time.sleep(0.1)
    raise AssertionError("the live loop did not come up" + log_tail(out))


def stop_and_check(env, out):
    ns = env["SATMD_LIVE_NS"]
    pids = live.loop_pids(ns, live._state(ns))
    # owner, runner, rig, controller, logger: a loop that ended by itself says why in its log
    assert len(pids) >= 4, f"the live loop is not running (processes {pids})" + log_tail(out)
    t0 = time.monotonic()
    p = satmd("live", "--stop", env=env)
    dt = time.monotonic() - t0
    left = [x for x in pids if live._alive(x)]
    print(f"live --stop: exit {p.returncode} in {dt:.1f} s; {len(pids)} processes before, "
          f"{len(left)} after; {p.stdout.strip()}")
    assert p.returncode == 0 and "stopped the loop" in p.stdout, p.stdout + p.stderr + log_tail(out)
    assert left == [], [live._what(x) for x in left]
    assert not os.path.exists(f"/run/netns/{ns}")
    return dt


@pytest.mark.realtime
def test_stop_sigint_ignored_and_saved_config_boots(built, tmp_path):
    env = _env("stop")
    out = str(tmp_path / "live")
    # the store's fsync 300 ms slow: the SAVE waits for it, the loop must not (it once
    # stalled satmd-ctrl past the rig's 100 ms controller-loss limit and the live loop
    # stopped by itself after a save)
    slow_env, marks = slow_fsync_env(env, tmp_path)
    start_in_background(slow_env, out)
    try:
        p = satmd("config", "set", "w=42", "cmd_on_V=8.5", env=env)
        assert p.returncode == 0, p.stdout + p.stderr
        assert "w_per_s = 42 1/s  (w_per_s: 15 -> 42)" in p.stdout, p.stdout  # old -> new
        time.sleep(1.0)
        p = satmd("config", "set", "hp_corner_hz=2", env=env)  # staged until the reinit
        assert "hp_corner_hz = 2 Hz  (hp_corner_hz: 1.5 -> 2)  (staged" in p.stdout, p.stdout
        p = satmd("config", "get", "hp_corner_hz", "w", env=env)
        assert "hp_corner_hz = 2 Hz  [staged]" in p.stdout and "w_per_s = 42 1/s\n" in p.stdout
        p = satmd("config", "get", "w_per", env=env)
        assert p.returncode == 1 and "did you mean 'w_per_s'?" in p.stdout, p.stdout
        p = satmd("config", "reinit", env=env)
        assert p.returncode == 0, p.stdout + p.stderr
        time.sleep(1.5)
        p = satmd("config", "save", env=env)
        assert p.returncode == 0 and "stored" in p.stdout, p.stdout + p.stderr + log_tail(out)
        assert os.path.getsize(os.path.join(out, "ctrl.cfg")) > 0
        assert marks.read_text() == "fsync delayed\n"  # the save's, 300 ms late
        time.sleep(1.0)  # a controller loss would end the loop within 0.5 s
        stop_and_check(env, out)
        # analyze of the live log splits every output at every change: w, cmd_on_V and the
        # reinit of hp_corner_hz 1.5 -> 2
        p = subprocess.run([SATMD, "analyze", os.path.join(out, "fw-davbg.lcm"), "--json", "--allow-partial",
                            "--plot", "none"], capture_output=True, text=True, env=env,
                           cwd=ROOT, timeout=120)
        assert p.returncode == 0, p.stderr
        import json
        doc = json.loads(p.stdout)
        keys = [c["key"] for sp in doc["param_spans"] for c in sp["changed"]]
        assert keys.count("hp_corner_hz") == 1 and "cmd_on_V" in keys and "w_per_s" in keys, keys
        assert [round(sp["t_from_s"], 6) for sp in doc["rms"]["spans"]] == \
            [round(sp["t_from_s"], 6) for sp in doc["param_spans"]]
        print(f"analyze of the live log: {len(doc['param_spans'])} param spans, "
              f"{len(doc['rms']['spans'])} RMS spans")
        # a restart boots the saved configuration, not the model's w = 15 1/s
        start_in_background(env, out)
        p = satmd("config", "get", "w_per_s", "cmd_on_V", "--json", env=env)
        print("after restart:", p.stdout.strip())
        assert p.returncode == 0, p.stderr
        got = {d["key"]: d["value"] for d in map(json.loads, p.stdout.splitlines())}
        assert got == {"w_per_s": 42.0, "cmd_on_V": 8.5}, got
        stop_and_check(env, out)
    finally:
        if os.path.exists(f"/run/netns/{env['SATMD_LIVE_NS']}"):
            satmd("live", "--stop", "--stop-timeout", "2", env=env)


def test_stop_fails_and_names_what_still_runs(built, tmp_path):
    """Something keeps starting processes in the namespace: --stop kills what it finds,
    finds more, exits 1 naming them and keeps the namespace."""
    env = _env("stuck")
    ns = env["SATMD_LIVE_NS"]
    live.create(ns, {"pid": None, "model": "fw-davbg", "out": str(tmp_path), "can": None})
    spawner = subprocess.Popen(["sh", "-c", f"while :; do ip netns exec {ns} sleep 77; done"],
                               start_new_session=True)
    try:
        for _ in range(50):
            if live.loop_pids(ns, None):
                break
            time.sleep(0.1)
        t0 = time.monotonic()
        p = satmd("live", "--stop", "--stop-timeout", "1", env=env)
        print(f"stuck loop: exit {p.returncode} in {time.monotonic() - t0:.1f} s: "
              f"{p.stderr.strip()}")
        assert p.returncode == 1, p.stdout + p.stderr
        assert "still run" in p.stderr and "sleep" in p.stderr
        assert "stopped" not in p.stdout
        assert os.path.exists(f"/run/netns/{ns}")  # kept for whoever looks into it
    finally:
        os.killpg(spawner.pid, signal.SIGKILL)
        spawner.wait()
        for x in live.loop_pids(ns, None):
            os.kill(x, signal.SIGKILL)
        time.sleep(0.2)
        live.delete(ns)
