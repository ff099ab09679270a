"""The dashboard measured in a real browser: Debian's chromium, headless, driven by selenium
through chromium-driver (tests/lcm/test_dashboard.py, tests/can/vcan_dashboard.py, bench).

    with browser() as d:
        m = open_page(d, url)              # page load to the first plot update
        r = rates(d, 3.0)                  # plot updates, server frames, a timer's ticks /s
        a = set_value(d, "w_per_s", 15)    # the controller's answer as the page shows it

Times are on the page's own clock (performance.now()); selenium's polling only waits.
"""

from __future__ import annotations

import contextlib
import os
import time

CHROMIUM, DRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


class ProbeError(AssertionError):
    pass


def available() -> str | None:
    """None when chromium and chromium-driver are there, else what is missing."""
    if not (os.access(CHROMIUM, os.X_OK) and os.access(DRIVER, os.X_OK)):
        return ("needs Debian's chromium and chromium-driver (scripts/debian-packages.txt; "
                "scripts/bootstrap.sh installs them)")
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "needs selenium (tools/requirements.txt)"
    return None


@contextlib.contextmanager
def browser(size="1600,1250"):
    missing = available()
    if missing:
        raise ProbeError(missing)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    o = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              f"--window-size={size}", "--no-proxy-server"):
        o.add_argument(a)
    o.binary_location = CHROMIUM
    d = webdriver.Chrome(service=Service(DRIVER), options=o)
    d.set_script_timeout(10)
    try:
        yield d
    finally:
        d.quit()


def until(d, js, timeout_s, what):
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        v = d.execute_script(js)
        if v:
            return v
        time.sleep(0.1)
    state = d.execute_script("return window.satmd && window.satmd.state")
    banner = d.execute_script("const b = document.getElementById('banner'); return b && b.textContent")
    raise ProbeError(f"{what}: not within {timeout_s} s (page state {state}, banner '{banner}')")


def open_page(d, url, timeout_s=30.0) -> dict:
    """Load url; wait for the loop's first plot update. load_s: from the request to it
    (wall clock, includes the bridge's start when the page is the first); setup_ms: the
    page's own script set-up."""
    t0 = time.monotonic()
    d.get(url)
    until(d, "return window.satmd && window.satmd.state === 'up' && window.satmd.updates > 0",
          timeout_s, "the first plot update")
    return {"load_s": time.monotonic() - t0,
            "setup_ms": d.execute_script("return window.satmd.loadedMs")}


def rates(d, seconds=3.0) -> dict:
    """Over `seconds` of the page's clock: plot updates (redraws showing new rig time),
    frame messages from the server, ticks of a 50 ms timer (20 a second when the page's
    main thread gets the CPU it asks for: below that the browser itself was starved), and
    rig seconds shown per second."""
    d.execute_script("if (!window.__ticks) { window.__ticks = 0; "
                     "setInterval(() => window.__ticks++, 50); }")
    js = ("const s = window.satmd; return [s.updates, s.frames, window.__ticks, s.tMax, "
          "performance.now()]")
    n0, f0, k0, t0, w0 = d.execute_script(js)
    time.sleep(seconds)
    n1, f1, k1, t1, w1 = d.execute_script(js)
    dt = (w1 - w0) / 1e3
    return {"updates_per_s": (n1 - n0) / dt, "frames_per_s": (f1 - f0) / dt,
            "timer_per_s": (k1 - k0) / dt, "rig_s_per_s": ((t1 or 0) - (t0 or 0)) / dt,
            "seconds": dt, "load": os.getloadavg()[0], "cpus": os.cpu_count() or 1}


def set_value(d, key, value, timeout_s=10.0, expect="accepted") -> dict:
    """Type value into key's field and Enter; wait for the answer the page shows (starting
    with `expect`). ms: from the page's send to the answer shown, on the page's clock."""
    el = d.find_element("css selector", f"input[data-key='{key}']")
    el.clear()
    d.execute_script("delete window.satmd.ackMs[arguments[0]]", key)
    el.send_keys(f"{value}\n")
    text = until(d, f"const a = document.querySelector(\"tr[data-key='{key}'] .ans\");"
                    f"return window.satmd.ackMs['{key}'] !== undefined && a && "
                    f"a.textContent.startsWith('{expect}') && a.textContent", timeout_s,
                 f"the answer to {key} = {value}")
    return {"text": text, "ms": d.execute_script(f"return window.satmd.ackMs['{key}']")}


SPANS_JS = """return Array.from(document.querySelectorAll('#spans-body tr')).reverse()
  .map(r => [Number(r.dataset.w), Number(r.dataset.xrms), r.className === 'changed'])"""


def spans(d) -> list:
    """[(w, x rms [um], a change ended the previous span)] of the RMS table, oldest first."""
    return d.execute_script(SPANS_JS)


def wait_spans(d, w, n, timeout_s):
    return until(d, SPANS_JS.replace("return ", "const s = ") +
                 f"; return s.filter(r => r[0] === {w}).length >= {n} && s", timeout_s,
                 f"{n} spans at w = {w}")
