"""`./satmd dashboard` (and `./satmd live --web`): the live loop in a browser.

    ./satmd dashboard [--port 8022] [--name NS] [--can IFACE] [--sender ID]
    ./satmd dashboard --remote HOST:PORT [--port 8022]   the page here, the loop elsewhere
    ./satmd dashboard --serve-bridge [ADDR:]PORT [--name NS] [--can IFACE]   beside that loop

A web server on 127.0.0.1 only (tornado) serving one page: scrolling plots of the primary
displacement and acceleration, the damper command and its ON share, the law's w and the
automatic law's frequency estimate (uPlot from tools/web: the page needs no network); the
RMS per span as `analyze --follow` cuts it, the spectrum and FRM of the last span; the
controller's parameter table edited in place as the authorised sender, with each answer,
the operations (reinit, save, load, defaults, rearm) and the log of changes.

The loop's LCM is in the live namespace (satmd_tools.live); this server stays outside it and
runs a bridge inside (`ip netns exec NS python -m satmd_tools.live.dash_bridge`), talking to it
over the bridge's stdin / stdout; without a live loop the page says so and the server looks
for one every second. A loop on another machine: satmd_tools.live.dash_remote.
"""

from __future__ import annotations

import collections
import json
import os
import socket
import subprocess
import sys
import threading
import time

from .. import live
from ..params import paramtable
from .dash_remote import RemoteBridge, bridge_args, serve_bridge

HISTORY_S = 60.0
# The pages get the plot samples and the status points as one "frame" message every PUSH_S
# (20 a second, whatever the bridge's own rhythm: a bridge that fell behind and sent three
# batches at once still gives the pages an even stream); every other event goes at once.
PUSH_S = 0.05
# A bridge sends its heartbeat ({"ev": "bridge"}) every second, even when the loop's bus is
# silent: nothing at all from it for STALL_S and the page says the bridge is stuck.
STALL_S = 5.0


def _table() -> list:
    out = []
    for p in paramtable.params():
        out.append({"key": p.key, "alias": p.alias, "unit": p.unit, "type": p.type,
                    "values": list(p.values) if p.values else None, "default": p.default,
                    "range": p.range_text(), "online": p.online, "help": p.help,
                    "group": _group(p.key)})
    return out


GROUPS = (("loop", ("rate_hz", "stale_limit")), ("sensing", ("sense", "hp_", "relvel_")),
          ("law", ("law", "w_per_s")), ("damper command", ("cmd_",)),
          ("fail-safe and limits", ("failsafe", "_max_", "stuck_")), ("automatic law", ("auto_",)))


def _group(key: str) -> str:
    for name, pre in GROUPS:
        if any(key.startswith(x) or (x.startswith("_") and x in key) for x in pre):
            return name
    return "other"


class Hub:
    """The bridge's events kept for new pages and sent to the open ones."""

    def __init__(self, ns: str, can: str | None, sender, remote=None):
        self.ns, self.can, self.sender = ns, can, sender
        self.remote = remote      # (host, port) of a --serve-bridge elsewhere, or None
        self.clients = set()
        self.loop = None
        self.proc = None
        self.state = "none"       # none: no live loop; starting; up; quiet
        self.why = ""
        self.samples = collections.deque()
        self.status = collections.deque()
        self.spans = collections.deque(maxlen=200)
        self.changes = collections.deque(maxlen=200)
        self.acks = collections.deque(maxlen=200)
        self.last_status = None
        self.spectrum = None
        self.config = None
        self.running = {}         # each entry's value when nothing was staged
        self.staged = set()
        self.next_cmd = 1
        self.lock = threading.Lock()
        self._new_frame()
        self.pushed = 0           # frame messages sent (the bench's count)
        self.last_rx = None       # monotonic time of the bridge's last line (None: no bridge)
        self.bridge = None        # the bridge's last heartbeat (its own figures)

    def _new_frame(self):
        self.frame_samples = {k: [] for k in ("t", "x_um", "a_mps2", "cmd_V", "on_pct")}
        self.frame_status = []

    # -- the bridge --------------------------------------------------------------------------
    def watch(self):
        """Thread: keep a bridge running while the live loop exists."""
        while True:
            if self.remote is not None:
                self._watch_remote()
                time.sleep(1.0)
                continue
            if not live.exists(self.ns):
                self._set_state("none", f"no live loop: namespace '{self.ns}' does not exist "
                                        f"(start one with `./satmd live`)")
                time.sleep(1.0)
                continue
            argv = [sys.executable, "-m", "satmd_tools.live.dash_bridge",
                    *bridge_args(self.ns, self.can, self.sender)]
            self._set_state("starting", f"connecting to the loop in namespace '{self.ns}'")
            self.proc = subprocess.Popen(live.inside_argv(self.ns, argv),
                                         env=live.child_env(self.ns), stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                         text=True, bufsize=1)
            err = []
            threading.Thread(target=lambda: err.extend(self.proc.stderr), daemon=True).start()
            self.send({"op": "get"})
            self._read_events(self.proc.stdout)
            self.proc.wait()
            tail = "".join(err).strip().splitlines()[-1:] if err else []
            self._set_state("none", "the live loop ended" + (f" ({tail[0]})" if tail else "")
                            if not live.exists(self.ns) else
                            f"the bridge exited {self.proc.returncode}" +
                            (f": {tail[0]}" if tail else ""))
            self.proc = None
            time.sleep(1.0)

    def _read_events(self, lines, where=None):
        """The bridge's JSON lines, each taken as an event until the stream ends (a line that
        is not JSON skipped); from a served bridge (`where`), its "waiting" lines shown as the
        state: the serving side has no live loop yet."""
        for line in lines:
            self.last_rx = time.monotonic()
            try:
                ev = json.loads(line)
            except ValueError:
                continue
            if where is not None and ev.get("ev") == "waiting":
                self._set_state("none", f"{where}: {ev.get('why')}")
                continue
            self._event(ev)
        self.last_rx = None

    def _watch_remote(self):
        """One connection to a bridge served elsewhere (--serve-bridge): its events until it
        closes."""
        host, port = self.remote
        try:
            conn = socket.create_connection((host, port), timeout=5)
        except OSError as e:
            self._set_state("none", f"no bridge at {host}:{port} ({e.strerror or e}): start "
                                    f"`./satmd dashboard --serve-bridge {port}` beside the loop")
            return
        conn.settimeout(None)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._set_state("starting", f"connected to the bridge at {host}:{port}, waiting for the loop")
        self.proc = RemoteBridge(conn)
        self.send({"op": "get"})
        try:
            self._read_events(self.proc.stdout, where=f"{host}:{port}")
        except OSError:  # reset by the other side (a forward with nothing behind it yet)
            self.last_rx = None
        self.proc.close()
        self.proc = None
        self._set_state("none", f"the bridge at {host}:{port} closed the connection (the loop "
                                f"ended?)")

    def send(self, cmd: dict) -> int:
        with self.lock:
            cid = self.next_cmd
            self.next_cmd += 1
        cmd = dict(cmd, cmd=cid)
        p = self.proc
        if p is None or p.poll() is not None:
            self._event({"ev": "ack", "cmd": cid, "op": cmd.get("op"), "key": cmd.get("key"),
                         "result": "no-loop", "reason": self.why or "no live loop"})
            return cid
        try:
            p.stdin.write(json.dumps(cmd) + "\n")
            p.stdin.flush()
        except (BrokenPipeError, OSError):
            pass
        return cid

    def _set_state(self, state, why):
        if (state, why) != (self.state, self.why):
            self._say(state, why)

    def _say(self, state, why):
        self.state, self.why = state, why
        self.broadcast({"ev": "state", "state": state, "why": why})

    def _t(self):
        """The run time of the newest sample (None before one)."""
        return self.samples[-1]["t"][-1] if self.samples and self.samples[-1]["t"] else None

    def _event(self, ev: dict):
        kind = ev.get("ev")
        now = time.time()
        with self.lock:
            if kind == "hello":
                self.samples.clear()
                self.status.clear()
                self.up_why = f"loop in namespace '{self.ns}' over {ev.get('bus')}"
                self._say("up", self.up_why)
            elif kind == "samples":
                if self.state != "up":  # (after a quiet spell: the hello's text again)
                    self._say("up", getattr(self, "up_why", self.why))
                self.samples.append(ev)
                while self.samples and ev["t"] and self.samples[0]["t"] and \
                        self.samples[0]["t"][-1] < ev["t"][-1] - HISTORY_S:
                    self.samples.popleft()
                for k, v in self.frame_samples.items():
                    v.extend(ev.get(k) or [])
                return
            elif kind == "status":
                ev["t"] = t = self._t()
                self.last_status = ev
                if t is not None:
                    self.status.append(ev)
                    while self.status and self.status[0]["t"] < t - HISTORY_S:
                        self.status.popleft()
                self.frame_status.append(ev)
                return
            elif kind == "span":
                self.spans.append(ev)
            elif kind == "spectrum":
                self.spectrum = ev
            elif kind == "change":
                ev["t"] = self._t()
                ev["wall"] = now
                self.changes.append(ev)
                if self.config:
                    for e in self.config["entries"]:
                        if e["key"] == ev["key"]:
                            e["value"] = ev["new"] if not isinstance(ev["new"], str) else e["value"]
            elif kind == "ack":
                ev["wall"] = now
                self.acks.append(ev)
                if ev.get("op") == "set" and ev.get("result") == "pending":
                    self.staged.add(ev.get("key"))
                if ev.get("op") in ("set", "reinit", "load", "defaults") and \
                        ev.get("result") in ("ok", "pending"):
                    threading.Thread(target=self.send, args=({"op": "get"},), daemon=True).start()
            elif kind == "config" and "entries" in ev:
                if not ev["pending"]:
                    self.running = {e["key"]: e["value"] for e in ev["entries"]}
                    self.staged = set()
                else:
                    self.staged |= {e["key"] for e in ev["entries"]
                                    if e["key"] in self.running and
                                    e["value"] != self.running[e["key"]]}
                ev["staged"] = sorted(self.staged)
                self.config = ev
            elif kind == "quiet":
                self._say("quiet", f"the loop's bus has been silent for {ev.get('s')} s (the "
                                   f"bridge runs)")
            elif kind == "bridge":
                self.bridge = ev
                if self.state == "stalled":  # it runs again
                    self._say("up", getattr(self, "up_why", self.why))
        if kind not in ("hello", "quiet"):
            self.broadcast(ev)

    async def push(self):
        """Every PUSH_S: the samples and status points since the last push, one message."""
        import asyncio
        loop = asyncio.get_running_loop()
        due = loop.time()
        while True:
            due += PUSH_S
            await asyncio.sleep(max(0.0, due - loop.time()))
            if due < loop.time() - PUSH_S:  # this process was starved: no catching up
                due = loop.time()
            self.check_stall()
            with self.lock:
                samples, status = self.frame_samples, self.frame_status
                if not samples["t"] and not status:
                    continue
                self._new_frame()
            if self.clients:
                self._send_all(json.dumps({"ev": "frame", "samples": samples, "status": status}))
                self.pushed += 1

    def check_stall(self, now=None):
        """A bridge connected and running says something every second (its heartbeat, even
        while the loop's bus is silent): nothing for STALL_S, and the page says it is stuck
        instead of showing the last plots as if they were live."""
        last = self.last_rx
        now = time.monotonic() if now is None else now
        if last is None or self.state not in ("up", "quiet") or now - last < STALL_S:
            return
        with self.lock:
            self._say("stalled", f"the bridge has sent nothing for {now - last:.0f} s: it is "
                                 f"stuck, or the machine with the loop is starved (its "
                                 f"heartbeat comes every second)")

    def snapshot(self) -> dict:
        with self.lock:
            return {"ev": "init", "state": self.state, "why": self.why,
                    "samples": list(self.samples), "status": list(self.status),
                    "last_status": self.last_status,
                    "spans": list(self.spans), "changes": list(self.changes),
                    "acks": list(self.acks), "spectrum": self.spectrum,
                    "config": self.config, "ns": self.ns, "can": self.can,
                    "bridge": self.bridge}

    def broadcast(self, ev: dict):
        if self.loop is None or not self.clients:
            return
        msg = json.dumps(ev)
        self.loop.call_soon_threadsafe(self._send_all, msg)

    def _send_all(self, msg):
        for c in list(self.clients):
            try:
                c.write_message(msg)
            except Exception:
                self.clients.discard(c)



HERE = os.path.dirname(os.path.abspath(__file__))
PAGE = os.path.join(HERE, "dashboard_page.html")
# uPlot, pinned in tools/web/package.json and installed there by scripts/bootstrap.sh
VENDOR = os.path.join(os.path.dirname(os.path.dirname(HERE)), "web", "node_modules", "uplot", "dist")


class DashError(RuntimeError):
    pass


def make_app(hub: Hub):
    import tornado.web
    import tornado.websocket
    if not os.path.exists(os.path.join(VENDOR, "uPlot.iife.min.js")):
        raise DashError(f"{VENDOR}/uPlot.iife.min.js missing: run scripts/bootstrap.sh "
                        f"(npm ci in tools/web: the pinned uplot package)")
    table = json.dumps(_table())

    class Page(tornado.web.RequestHandler):
        def get(self):
            with open(PAGE) as fh:
                html = fh.read()
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.write(html.replace("__TABLE__", table).replace("__NS__", hub.ns))

    class Ws(tornado.websocket.WebSocketHandler):
        def check_origin(self, origin):
            # only this server's own page (a page from elsewhere must not drive the rig)
            host = self.request.headers.get("Host", "")
            return origin in (f"http://{host}",)

        def open(self):
            hub.clients.add(self)
            self.write_message(json.dumps(hub.snapshot()))

        def on_message(self, message):
            try:
                c = json.loads(message)
            except ValueError:
                return
            if c.get("op") in ("get", "set", "save", "load", "defaults", "reinit", "rearm"):
                cid = hub.send({k: c.get(k) for k in ("op", "key", "value")})
                self.write_message(json.dumps({"ev": "sent", "cmd": cid, "tag": c.get("tag")}))

        def on_close(self):
            hub.clients.discard(self)

    return tornado.web.Application([
        (r"/", Page),
        (r"/ws", Ws),
        (r"/vendor/(.*)", tornado.web.StaticFileHandler, {"path": VENDOR}),
    ])


def serve(port: int, ns: str, can=None, sender=None, remote=None) -> int:
    import asyncio  # here, not at the top: --serve-bridge (the loop's machine) needs neither

    import tornado.httpserver
    hub = Hub(ns, can, sender, remote)
    app = make_app(hub)

    async def main():
        hub.loop = asyncio.get_running_loop()
        server = tornado.httpserver.HTTPServer(app)
        server.listen(port, address="127.0.0.1")  # loopback only
        threading.Thread(target=hub.watch, daemon=True).start()
        pusher = asyncio.ensure_future(hub.push())  # noqa: F841 (runs until the server ends)
        where = (f"the bridge at {remote[0]}:{remote[1]}" if remote else
                 f"loop namespace '{ns}'{', CAN ' + can if can else ''}")
        print(f"satmd dashboard: http://127.0.0.1:{port}/ ({where}; Ctrl-C ends it)", flush=True)
        await asyncio.Event().wait()

    try:
        asyncio.run(main())
    except KeyboardInterrupt:
        pass
    finally:
        if hub.proc is not None:
            hub.proc.terminate()
    return 0


def cmd_dashboard(a) -> int:
    if lcm_inside():
        print("satmd: error: dashboard: run it outside the live namespace (it starts its own "
              "bridge inside)", file=sys.stderr)
        return 2
    try:
        paramtable.params()
    except paramtable.TableError as e:
        print(f"satmd: error: dashboard: {e}", file=sys.stderr)
        return 1
    try:
        if a.serve_bridge is not None:
            addr, port = _addr_port(a.serve_bridge, "--serve-bridge", "127.0.0.1")
            try:
                return serve_bridge(addr, port, a.name or live.name(), a.can, a.sender)
            except OSError as e:
                print(f"satmd: error: dashboard: --serve-bridge {addr}:{port}: {e.strerror or e}",
                      file=sys.stderr)
                return 1
        remote = _addr_port(a.remote, "--remote", None) if a.remote else None
        return serve(a.port, a.name or live.name(), a.can, a.sender, remote)
    except ValueError as e:
        print(f"satmd: error: dashboard: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"satmd: error: dashboard: 127.0.0.1:{a.port}: {e.strerror or e}", file=sys.stderr)
        return 1
    except DashError as e:
        print(f"satmd: error: dashboard: {e}", file=sys.stderr)
        return 1


def _addr_port(text: str, opt: str, default_host):
    """'HOST:PORT' or 'PORT' (with default_host) -> (host, port); ValueError naming opt."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host = default_host
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        want = "[ADDR:]PORT" if default_host else "HOST:PORT"
        raise ValueError(f"{opt} {text!r}: give {want} with a port 1 .. 65535")
    return host, int(port)


def lcm_inside() -> bool:
    from ..bus import lcm_netns
    return lcm_netns.inside()


def add_parser(sub) -> None:
    p = sub.add_parser("dashboard", help="the live loop in a browser: plots, RMS per span, "
                                         "the configuration (http://127.0.0.1:PORT)")
    p.add_argument("--port", type=int, default=8022, help="TCP port on 127.0.0.1 (default 8022)")
    p.add_argument("--name", default=None, help="the live namespace (default $SATMD_LIVE_NS or "
                                                "satmd-live)")
    p.add_argument("--can", default=None, metavar="IFACE",
                   help="configuration over CAN IFACE (a `live --can IFACE` loop)")
    p.add_argument("--sender", default=None, metavar="ID",
                   help="the sender id its writes carry (default $SATMD_SENDER or 1)")
    p.add_argument("--remote", default=None, metavar="HOST:PORT",
                   help="the loop runs on another machine: talk to the bridge that `./satmd "
                        "dashboard --serve-bridge PORT` serves there (e.g. through an ssh tunnel)")
    p.add_argument("--serve-bridge", default=None, metavar="[ADDR:]PORT",
                   help="no page here: serve the loop's bridge on ADDR:PORT (default address "
                        "127.0.0.1) for a `./satmd dashboard --remote` elsewhere")
    p.set_defaults(fn=cmd_dashboard)


def main(argv=None) -> int:
    """`python -m satmd_tools.live.dashboard ...`: the same command without the rest of the CLI's
    imports (what the test VM's guest runs beside its real-time loop)."""
    import argparse
    ap = argparse.ArgumentParser(prog="python -m satmd_tools.live.dashboard")
    add_parser(ap.add_subparsers(dest="cmd", required=True))
    a = ap.parse_args(["dashboard", *(sys.argv[1:] if argv is None else argv)])
    return a.fn(a)


if __name__ == "__main__":
    sys.exit(main())