"""Host side of the VM's dashboard step (tests/can/vcan_guest.sh step 6): the guest runs
`./satmd live --can vcan0` and `./satmd dashboard --serve-bridge` (the loop's bridge, as on a
bench PC); this machine runs the page's server, `./satmd dashboard --remote` to the bridge
through qemu's forwarded loopback port (scripts/vm/vm.sh run --hostfwd; restrict=on: nothing
else goes in or out), and a real browser on it (headless chromium through selenium,
satmd_tools.live.dash_probe).

    drive(host_port, share, artifact) -> writes share/dashboard.json, touches share/dash_done

It waits for the guest to reach the step, loads the page, measures the plot update rate and
the server's frames on the page's clock, waits for spans at w = 115, sets w_per_s = 15 from
the page (over CAN: OP_CONFIG from the bridge in the guest's live namespace), records the
answer shown and its time, waits for spans at w = 15 and saves a screenshot. Every figure
and any failure go to dashboard.json; tests/can/test_vcan.py asserts on them.
"""

import json
import os
import shutil
import socket
import subprocess
import time
import traceback
import urllib.request


def _wait(path_or_fn, timeout_s, what):
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if (os.path.exists(path_or_fn) if isinstance(path_or_fn, str) else path_or_fn()):
            return
        time.sleep(0.5)
    raise TimeoutError(f"{what}: not within {timeout_s:g} s")


def _serves(url):
    try:
        with urllib.request.urlopen(url, timeout=3) as r:
            return r.status == 200
    except OSError:
        return False


def _free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def drive(host_port, share, artifact, reach_s=400.0, vm_alive=lambda: True):
    out = {"ok": False, "host_port": host_port}
    page_port = _free_port()
    url = f"http://127.0.0.1:{page_port}/"
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    server = None
    try:
        # the page's server here, to the guest's bridge (it retries every second until the
        # guest serves it)
        with open(os.path.join(share, "dash_host_server.log"), "w") as log:
            server = subprocess.Popen([os.path.join(root, "satmd"), "dashboard", "--port", str(page_port),
                                       "--remote", f"127.0.0.1:{host_port}"], stdout=log,
                                      stderr=subprocess.STDOUT, cwd=root)
        # the guest reaches step 6 after the others (a few minutes under TCG)
        t_end = time.monotonic() + reach_s
        while not os.path.exists(os.path.join(share, "dash_started")):
            if time.monotonic() > t_end or not vm_alive():
                raise TimeoutError("the guest did not reach the dashboard step")
            time.sleep(0.5)
        t0 = time.monotonic()
        _wait(lambda: _serves(url), 60, f"the page at {url}")
        out["serve_s"] = time.monotonic() - t0
        from satmd_tools.live import dash_probe as dp
        with dp.browser() as d:
            out["page_after_s"] = time.monotonic() - t0  # from the guest's loop start (seen here)
            page = dp.open_page(d, url, timeout_s=180)
            out.update(load_s=page["load_s"], setup_ms=page["setup_ms"])
            out["rates"] = dp.rates(d, 3.0)
            out["state"] = d.execute_script("return window.satmd.state")
            # the guest's bridge's own figures (its heartbeat: batches/s, ms per batch, CPU)
            out["bridge"] = d.execute_script("return window.satmd.bridge || null")
            # the waits for spans scale with the guest's rig speed (2 s spans; on a host shared
            # with other loads the guest's rig ran at 0.15-0.5 s per s, where 60 s held 2-3
            # spans): they bound a hang, not the VM's speed
            span_wall = 2.0 / max(0.05, out["rates"]["rig_s_per_s"])
            wait = lambda n: min(240.0, max(60.0, 1.5 * (n + 1) * span_wall))
            dp.wait_spans(d, 115, 2, wait(2))
            before = [x for w, x, _ in dp.spans(d)[1:] if w == 115]
            ack = dp.set_value(d, "w_per_s", 15, timeout_s=20)
            out["ack"] = ack
            out["config_note"] = d.find_element("id", "cfg-note").text  # the table's read time
            dp.wait_spans(d, 15, 3, wait(3))
            spans = dp.spans(d)
            first15 = next(i for i, s in enumerate(spans) if s[0] == 15)
            after = [x for w, x, _ in spans[first15 + 1:] if w == 15]
            out.update(spans=spans, x_rms_before_um=sum(before) / len(before),
                       x_rms_after_um=sum(after) / len(after),
                       change_marked=bool(spans[first15][2]),
                       log=d.find_element("id", "log").text,
                       header_w=d.find_element("id", "h-w").text)
            shot = os.path.join(share, "dashboard_can.png")
            d.save_screenshot(shot)
            os.makedirs(os.path.dirname(artifact), exist_ok=True)
            shutil.copy(shot, artifact)
            out["screenshot"] = artifact
            out["bridge_end"] = d.execute_script("return window.satmd.bridge || null")
        out["ok"] = True
    except Exception as e:  # everything into the results: the test names it
        out["error"] = f"{type(e).__name__}: {e}"
        out["traceback"] = traceback.format_exc()[-2000:]
    finally:
        if server is not None:
            server.terminate()
            try:
                server.wait(timeout=5)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()
        with open(os.path.join(share, "dashboard.json"), "w") as f:
            json.dump(out, f, indent=1, default=str)
        with open(os.path.join(share, "dash_done"), "w") as f:
            f.write("done\n")
    return out
