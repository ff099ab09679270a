"""The dashboard with its loop on another machine: `./satmd dashboard --serve-bridge
[ADDR:]PORT` there (serve_bridge: the bridge in the loop's namespace, one per connection),
`./satmd dashboard --remote HOST:PORT` here (the page's Hub reads that bridge through
RemoteBridge)."""

from __future__ import annotations

import json
import os
import signal
import socket
import sys
import time

from .. import live


def bridge_args(ns: str, can=None, sender=None) -> list:
    """The bridge's options for the loop in namespace ns (--can of a `live --can` loop)."""
    argv = []
    can = can or (live._state(ns) or {}).get("can")
    if can:
        argv += ["--can", can]
    if sender is not None:
        argv += ["--sender", str(sender)]
    return argv


class RemoteBridge:
    """A bridge on another machine, over one TCP connection: what Hub uses of a Popen."""

    def __init__(self, conn):
        self.conn = conn
        self.stdin = conn.makefile("w", encoding="utf-8", newline="\n")
        self.stdout = conn.makefile("r", encoding="utf-8", newline="\n")
        self.returncode = None

    def poll(self):
        return self.returncode

    def terminate(self):
        self.close()

    def close(self):
        self.returncode = 0
        for f in (self.stdin, self.stdout, self.conn):
            try:
                f.close()
            except OSError:
                pass


def _enter_netns(ns: str) -> None:
    """This process into the live loop's network namespace (setns(2), as `ip netns exec`
    does for the sockets; Python 3.11 has no os.setns)."""
    import ctypes
    libc = ctypes.CDLL(None, use_errno=True)
    fd = os.open(os.path.join(live.NETNS_DIR, ns), os.O_RDONLY)
    try:
        if libc.setns(fd, 0x40000000) != 0:  # CLONE_NEWNET
            e = ctypes.get_errno()
            raise OSError(e, f"setns into namespace '{ns}': {os.strerror(e)}")
    finally:
        os.close(fd)


def _bridge_child(conn, ns: str, argv) -> int:
    """The forked bridge: in the namespace, the connection as its stdin / stdout."""
    try:
        _enter_netns(ns)
        sys.stderr = os.fdopen(os.dup(2), "w", buffering=1)  # line by line: it ends with _exit
        os.environ.update(live.child_env(ns))
        os.dup2(conn.fileno(), 0)
        os.dup2(conn.fileno(), 1)
        conn.close()
        from . import dash_bridge
        return dash_bridge.main(argv) or 0
    except BaseException as e:  # never back into the parent's accept loop
        print(f"satmd dashboard: bridge: {type(e).__name__}: {e}", file=sys.stderr, flush=True)
        return 1


def serve_bridge(addr: str, port: int, ns: str, can=None, sender=None) -> int:
    """--serve-bridge: for each connection (one at a time), the bridge inside the live
    namespace with the connection as its stdin / stdout (a line {"ev": "waiting"} every
    second while there is no loop). The bridge's modules are imported here once and each
    bridge is a fork that enters the namespace: it starts at once (on the test VM's CPU a
    fresh interpreter took minutes to import numpy and LCM)."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # no BLAS threads to fork with
    from . import dash_bridge
    dash_bridge.preload()
    srv = socket.socket()
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind((addr, port))
    srv.listen(1)
    print(f"satmd dashboard: bridge for a remote page on {addr}:{port} (loop namespace "
          f"'{ns}'; on the page's machine: ./satmd dashboard --remote HOST:{port}; Ctrl-C "
          f"ends it)", flush=True)
    try:
        while True:
            conn, peer = srv.accept()
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            try:
                while not live.exists(ns):
                    conn.sendall(json.dumps({"ev": "waiting", "why": f"no live loop: namespace "
                                             f"'{ns}' does not exist"}).encode() + b"\n")
                    time.sleep(1.0)
            except OSError:
                conn.close()
                continue
            argv = bridge_args(ns, can, sender)
            sys.stdout.flush()
            sys.stderr.flush()
            pid = os.fork()
            if pid == 0:
                srv.close()
                os._exit(_bridge_child(conn, ns, argv))
            conn.close()  # the bridge holds it: it ends when the page's side closes, or here
            while os.waitpid(pid, os.WNOHANG)[0] == 0:  # when the loop has ended (its
                st = live._state(ns)                      # namespace or owner gone)
                if not live.exists(ns) or (st and not live._alive(st.get("pid"))):
                    os.kill(pid, signal.SIGTERM)
                    for _ in range(30):
                        time.sleep(0.1)
                        if os.waitpid(pid, os.WNOHANG)[0] != 0:
                            break
                    else:
                        os.kill(pid, signal.SIGKILL)
                        os.waitpid(pid, 0)
                    break
                time.sleep(0.5)
            print(f"satmd dashboard: bridge for {peer[0]}:{peer[1]} ended", flush=True)
    except KeyboardInterrupt:
        return 0
