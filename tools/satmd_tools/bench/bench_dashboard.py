"""The dashboard in a real browser (discovered by satmd_tools.bench): `./satmd live --web`
over LCM in a namespace of its own, the page in headless chromium (satmd_tools.live.dash_probe).
A 50 ms timer's ticks per second show what the browser's main thread could do at all: below
20/s the browser is starved, not the dashboard. The machine's load is printed beside them.
"""

from __future__ import annotations

import os
import socket
import statistics
import subprocess
import tempfile
import time

from . import Figure, free_port

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def bench_dashboard_lcm():
    """./satmd live --web over LCM: load, update rate, set -> acknowledgement."""
    from ..live import dash_probe as dp
    if dp.available():
        raise RuntimeError(dp.available())
    satmd = os.path.join(ROOT, "satmd")
    env = {k: v for k, v in os.environ.items() if k not in ("SATMD_NETNS", "LCM_DEFAULT_URL")}
    env["SATMD_LIVE_NS"] = f"satmd-bench-web-{os.getpid()}"
    port = free_port()
    with tempfile.TemporaryDirectory(prefix="satmd-bench-web-") as tmp:
        loop = subprocess.Popen([satmd, "live", "--spy", "off", "--duration", "120", "--out", tmp,
                                 "--web", str(port)], env=env, cwd=ROOT,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            t_end = time.monotonic() + 30
            while time.monotonic() < t_end:
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                    break
                except OSError:
                    time.sleep(0.1)
            with dp.browser() as d:
                page = dp.open_page(d, f"http://127.0.0.1:{port}/")
                r = dp.rates(d, 5.0)
                acks = [dp.set_value(d, "w_per_s", w)["ms"] for w in (100, 90, 80, 70, 60)]
        finally:
            subprocess.run([satmd, "live", "--stop", "--stop-timeout", "5"], env=env, cwd=ROOT,
                           capture_output=True, timeout=60)
            loop.wait(30)
    load = f"load avg {r['load']:.1f} on {r['cpus']} CPUs"
    yield Figure("dashboard lcm: page load to first plot update", page["load_s"], "s",
                 f"page set-up {page['setup_ms']:.0f} ms; {load}")
    yield Figure("dashboard lcm: plot updates per second", r["updates_per_s"], "/s",
                 f"target >= 10/s: {r['updates_per_s'] / 10:.2f} of it; page clock, 5 s")
    yield Figure("dashboard lcm: server frames per second", r["frames_per_s"], "/s",
                 "20/s by design (PUSH_S 50 ms)")
    yield Figure("dashboard lcm: a 50 ms timer's ticks per second", r["timer_per_s"], "/s",
                 "20/s when the browser's main thread gets the CPU")
    yield Figure("dashboard lcm: set w -> acknowledgement shown, median", statistics.median(acks),
                 "ms", f"of 5, max {max(acks):.0f} ms; page clock")
