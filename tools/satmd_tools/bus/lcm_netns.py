"""Private network namespaces for LCM: no packet leaves loopback. Every satmd run and test
puts its processes in a fresh namespace (`unshare -n`) whose only interface is lo, with
multicast on and a route for 224.0.0.0/4, and uses URL (ttl=0).

    python -m satmd_tools.bus.lcm_netns -- CMD [ARG...]    # run CMD inside a fresh namespace

`available()`: whether one can be made here (root or CAP_SYS_ADMIN); else callers fall back
to memq:// or an in-process run.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

# ttl=0: never routed; a 4 MB receive buffer (the kernel cap here) so the logger rides out
# scheduling hiccups of a loaded machine without dropping messages
URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
ENV_FLAG = "SATMD_NETNS"


def inside() -> bool:
    """True in a namespace this module set up (lo multicast configured)."""
    return os.environ.get(ENV_FLAG) == "1"


_avail = None


def available():
    """(ok, reason): can `unshare -n` create a namespace with multicast on lo here?"""
    global _avail
    if _avail is None:
        if shutil.which("unshare") is None or shutil.which("ip") is None:
            _avail = (False, "unshare or ip not installed (util-linux, iproute2)")
        else:
            p = subprocess.run(["unshare", "-n", "sh", "-c", _SETUP], capture_output=True, text=True)
            _avail = (p.returncode == 0,
                      "ok" if p.returncode == 0 else
                      f"unshare -n failed: {(p.stderr or p.stdout).strip() or p.returncode}")
    return _avail


_SETUP = ("ip link set lo up && ip link set lo multicast on && "
          "ip route add 224.0.0.0/4 dev lo")


def setup_lo() -> None:
    """Configure lo of the current (fresh) namespace for LCM multicast."""
    subprocess.run(["sh", "-c", _SETUP], check=True, capture_output=True)


def command(argv) -> list:
    """The argv that runs `argv` inside a fresh namespace."""
    return ["unshare", "-n", sys.executable, "-m", "satmd_tools.bus.lcm_netns", "--fresh-netns",
            "--", *argv]


def env() -> dict:
    e = dict(os.environ)
    tools = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    e["PYTHONPATH"] = tools + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    return e


def run(argv, **kw) -> subprocess.CompletedProcess:
    """subprocess.run(argv) inside a fresh namespace (kw as for subprocess.run)."""
    return subprocess.run(command(argv), env=kw.pop("env", env()), **kw)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    fresh = bool(argv) and argv[0] == "--fresh-netns"
    if fresh:
        argv = argv[1:]
    if argv and argv[0] == "--":
        argv = argv[1:]
    if not argv:
        print("usage: python -m satmd_tools.bus.lcm_netns -- CMD [ARG...]", file=sys.stderr)
        return 2
    if not fresh:
        # never touch the network of the namespace we were started in: make a new one
        os.execvp("unshare", command(argv))
    try:
        setup_lo()
    except subprocess.CalledProcessError as e:
        print(f"lcm_netns: error: cannot configure lo for multicast: "
              f"{e.stderr.decode().strip() if e.stderr else e}", file=sys.stderr)
        return 1
    os.environ[ENV_FLAG] = "1"
    os.environ["LCM_DEFAULT_URL"] = URL
    os.execvp(argv[0], argv)
    return 1  # not reached


if __name__ == "__main__":
    sys.exit(main())
