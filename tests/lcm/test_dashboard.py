"""`./satmd live --web` / `./satmd dashboard` in a real browser (Debian's chromium, headless,
driven by selenium through chromium-driver) against a real live loop over LCM: the page
loads, its plots update at least 10 times a second, w_per_s set from the page is
acknowledged and changes the RMS per span, and a page without a loop says so. The
screenshot is kept under out/test-artifacts/ (its path is printed)."""

import os
import socket
import subprocess
import time

import pytest

from satmd_tools.live import dash_probe

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SATMD = os.path.join(ROOT, "satmd")
ART = os.path.join(ROOT, "out", "test-artifacts")


def _free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def _wait_port(port, proc, timeout_s=30):
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if proc.poll() is not None:
            raise AssertionError(f"exited {proc.returncode}: {proc.stdout.read()}")
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return
        except OSError:
            time.sleep(0.1)
    raise AssertionError(f"nothing listens on 127.0.0.1:{port}")


def _listens_only_on_loopback(port) -> bool:
    out = subprocess.run(["ss", "-Hltn", f"sport = :{port}"], capture_output=True, text=True).stdout
    addrs = [ln.split()[3] for ln in out.splitlines() if ln.strip()]
    return bool(addrs) and all(a.startswith("127.0.0.1:") for a in addrs)


@pytest.fixture
def browser():
    from satmd_tools.live import dash_probe
    if dash_probe.available():
        pytest.fail(dash_probe.available())
    with dash_probe.browser() as d:
        yield d


@pytest.mark.realtime
def test_dashboard_in_a_browser(built, browser, tmp_path):
    d = browser
    env = dict(os.environ, SATMD_LIVE_NS=f"satmd-live-web-{os.getpid()}")
    env.pop("SATMD_NETNS", None)
    env.pop("LCM_DEFAULT_URL", None)
    # no loop: the page says so
    port0 = _free_port()
    dash = subprocess.Popen([SATMD, "dashboard", "--port", str(port0)], env=env, cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        _wait_port(port0, dash)
        assert _listens_only_on_loopback(port0)
        d.get(f"http://127.0.0.1:{port0}/")
        dash_probe.until(d, "return window.satmd && window.satmd.ready", 20, "the page without a loop")
        banner = d.find_element("id", "banner").text
        assert "no live loop" in banner and env["SATMD_LIVE_NS"] in banner, banner
    finally:
        dash.terminate()
        dash.wait(10)
    # a live loop with its dashboard: w = 115 1/s to start with, 15 set from the page
    port = _free_port()
    loop = subprocess.Popen([SATMD, "live", "--spy", "off", "--duration", "120", "--out",
                             str(tmp_path), "--set", "controller.w_per_s=115", "--web", str(port)],
                            env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    try:
        _wait_port(port, loop)
        assert _listens_only_on_loopback(port)
        dp = dash_probe
        page = dp.open_page(d, f"http://127.0.0.1:{port}/")
        # update rate on the page's own clock, over 3 s: redraws showing new rig time, the
        # server's frame messages, and what the browser could do at all (a 50 ms timer)
        r = dp.rates(d, 3.0)
        # spans with w = 115 (the first one may hold the start-up transient)
        dp.until(d, dp.SPANS_JS.replace("return ", "const s = ") + "; return s.length >= 3 && s",
                 30, "three spans at w = 115")
        before = [x for w, x, _ in dp.spans(d)[1:] if w == 115]
        ack = dp.set_value(d, "w_per_s", 15)
        assert "15" in ack["text"], ack
        # the span table: the change ends a span, the next ones run at w = 15
        dp.wait_spans(d, 15, 3, 30)
        spans = dp.spans(d)
        first15 = next(i for i, s in enumerate(spans) if s[0] == 15)
        assert spans[first15][2], "the first span at w = 15 names the change"
        after = [x for w, x, _ in spans[first15 + 2:] if w == 15]  # settled
        # a refusal is shown with the controller's reason
        refused = dp.set_value(d, "cmd_on_V", 12, expect="refused")["text"]
        assert "range" in refused and "0 .. 10" in refused, refused
        log = d.find_element("id", "log").text
        assert "w_per_s 115 → 15" in log, log
        os.makedirs(ART, exist_ok=True)
        shot = os.path.join(ART, "dashboard.png")
        d.save_screenshot(shot)
        rb, ra = sum(before) / len(before), sum(after) / len(after)
        print(f"\ndashboard: refusal shown: {refused}")
        print(f"dashboard: page load to first plot update {page['load_s']:.2f} s (page's own "
              f"set-up {page['setup_ms']:.0f} ms); plot updates {r['updates_per_s']:.1f}/s, "
              f"server frames {r['frames_per_s']:.1f}/s, a 50 ms timer {r['timer_per_s']:.1f}/s "
              f"(load average {r['load']:.1f} on {r['cpus']} CPUs); set w_per_s=15 -> "
              f"acknowledgement shown {ack['ms']:.0f} ms (page's clock); x rms {rb:.2f} um at "
              f"w 115 -> {ra:.2f} um at w 15; screenshot {shot}")
        # The server pushes 20 frames a second whatever the load (measured 18-20/s at load
        # 16 on 2 CPUs); the page redraws in its animation frames, so its rate is also the
        # browser's: >= 10/s, or where the browser's main thread itself is starved (the 50 ms
        # timer ran fewer than its 20 ticks a second) at least 0.8 of that timer's rate
        # (measured: 20/s at load 8; 5.8/s with the timer at 4.4/s at load 16)
        assert r["rig_s_per_s"] > 0.5, r
        assert r["frames_per_s"] >= 15.0, r
        assert r["updates_per_s"] >= min(10.0, 0.8 * r["timer_per_s"]), r
        assert ack["ms"] < 3000.0, ack  # the page's own clock
        # w = 115 -> 15 at 24 Hz: about 27 -> 20 um of RMS primary displacement
        assert ra < 0.9 * rb, (before, after)
    finally:
        subprocess.run([SATMD, "live", "--stop", "--stop-timeout", "5"], env=env, cwd=ROOT,
                       capture_output=True, timeout=60)
        loop.wait(30)


def test_serve_bridge_and_remote_without_a_loop():
    """`--serve-bridge` (the loop's machine) answers a connection with one "waiting" line a
    second naming the missing namespace, listening on loopback only by default; a bad
    --remote / --serve-bridge value is refused with the option and what to give (exit 2).
    The page against a served bridge with a real loop: tests/can/test_vcan.py's dashboard
    test (the VM's guest serves it)."""
    env = dict(os.environ, SATMD_LIVE_NS=f"satmd-live-nobody-{os.getpid()}")
    port = _free_port()
    p = subprocess.Popen([SATMD, "dashboard", "--serve-bridge", str(port)], env=env, cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        _wait_port(port, p)
        assert _listens_only_on_loopback(port)
        with socket.create_connection(("127.0.0.1", port), timeout=10) as c:
            line = c.makefile("r").readline()
        import json
        ev = json.loads(line)
        assert ev["ev"] == "waiting" and env["SATMD_LIVE_NS"] in ev["why"], ev
    finally:
        p.terminate()
        p.wait(10)
    for argv, want in ((["--remote", "nohost"], "--remote 'nohost': give HOST:PORT"),
                       (["--serve-bridge", "x:99999"], "--serve-bridge 'x:99999': give [ADDR:]PORT")):
        r = subprocess.run([SATMD, "dashboard", *argv], env=env, cwd=ROOT, capture_output=True,
                           text=True, timeout=60)
        assert r.returncode == 2 and want in r.stderr, (r.returncode, r.stderr)
