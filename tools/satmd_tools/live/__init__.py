"""`./satmd live` / `make live`: a real-time loop to tune by hand, in one named private
network namespace that the other commands join by themselves (README.md, "Over LCM").

rig-emu in real time against satmd-ctrl's fixed-rate loop over LCM, recorded by
satmd-logger (satmd_tools.bus.lcm_run), excited by a fixed sine (--freq) so that a
parameter change shows as a change of the steady RMS; or, with --can IFACE, over SocketCAN
(satmd_tools.live.live_can), IFACE moved into the namespace for the loop's lifetime. The
namespace is `satmd-live` ($SATMD_LIVE_NS): lo only, multicast on lo, nothing routed. While
it exists, `./satmd set`, `analyze --follow` and `log` re-run themselves inside it (join(),
join_can()); without one, outside a namespace, they refuse rather than multicast on the
host's network. lcm-spy opens beside the loop when there is a display.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from .. import binaries
from ..bus import lcm_netns

NAME_ENV = "SATMD_LIVE_NS"
DEFAULT_NAME = "satmd-live"
NETNS_DIR = "/run/netns"


class LiveError(RuntimeError):
    """The live namespace cannot be created, joined or stopped; the message says why."""


def name() -> str:
    return os.environ.get(NAME_ENV) or DEFAULT_NAME


def exists(ns: str | None = None) -> bool:
    return os.path.exists(os.path.join(NETNS_DIR, ns or name()))


STATE_DIR = "/run/satmd"


def _state_path(ns: str) -> str:
    return os.path.join(STATE_DIR, f"{ns}.json")


def _state(ns: str) -> dict | None:
    try:
        with open(_state_path(ns)) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def _alive(pid) -> bool:
    try:
        os.kill(int(pid), 0)
        return True
    except (OSError, TypeError, ValueError):
        return False


def _ip(*args) -> None:
    p = subprocess.run(["ip", *args], capture_output=True, text=True)
    if p.returncode != 0:
        raise LiveError(f"ip {' '.join(args)}: {(p.stderr or p.stdout).strip() or p.returncode}")


def create(ns: str, info: dict) -> None:
    """The named namespace with lo set up for LCM multicast, and its state file."""
    _ip("netns", "add", ns)
    try:
        _ip("netns", "exec", ns, "sh", "-c", lcm_netns._SETUP)
        os.makedirs(STATE_DIR, exist_ok=True)
        with open(_state_path(ns), "w") as fh:
            json.dump(info, fh)
    except (LiveError, OSError):
        delete(ns)
        raise


def delete(ns: str) -> None:
    if exists(ns):
        subprocess.run(["ip", "netns", "delete", ns], capture_output=True)
    try:
        os.remove(_state_path(ns))
    except OSError:
        pass


def child_env(ns: str) -> dict:
    e = lcm_netns.env()
    e.update({lcm_netns.ENV_FLAG: "1", "LCM_DEFAULT_URL": lcm_netns.URL, NAME_ENV: ns})
    return e


def inside_argv(ns: str, argv) -> list:
    return ["ip", "netns", "exec", ns, *argv]


def _rerun_inside(ns: str) -> None:
    """This ./satmd command line again, inside namespace ns (does not return)."""
    sys.stdout.flush()
    os.execvpe("ip", inside_argv(ns, [sys.executable, "-m", "satmd_tools.cli", *sys.argv[1:]]),
               child_env(ns))


def join(tool: str, explicit_url: bool = False) -> None:
    """Make sure this process talks to the live loop's network: return when it already is in
    a satmd namespace or the caller named its own LCM URL; re-run the command inside the live
    namespace when one exists (does not return); else LiveError."""
    if lcm_netns.inside() or explicit_url:
        return
    ns = name()
    if exists(ns):
        _rerun_inside(ns)
    raise LiveError(f"{tool}: no live loop (namespace '{ns}' does not exist): start one with "
                    f"`./satmd live` (or `make live`), or give --lcm-url; outside a private "
                    f"namespace satmd sends nothing (LCM multicast must stay on loopback)")


def join_can(tool: str, iface: str) -> None:
    """For the CAN tools: return when IFACE is visible here; re-run the command inside the
    live namespace when the live loop there holds IFACE (does not return); else LiveError."""
    if os.path.exists(os.path.join("/sys/class/net", iface)):
        return
    ns = name()
    st = _state(ns) if exists(ns) else None
    if st and st.get("can") == iface and not lcm_netns.inside():
        _rerun_inside(ns)
    raise LiveError(f"{tool}: no CAN interface '{iface}' here (create one: ip link add dev {iface} "
                    f"type vcan && ip link set {iface} up), and no live loop holds it")


def _can_in(ns: str, iface: str) -> None:
    """IFACE into the namespace, up (a vcan keeps its txqueuelen)."""
    if not os.path.exists(os.path.join("/sys/class/net", iface)):
        raise LiveError(f"--can {iface}: no such interface (create it: ip link add dev {iface} type vcan; "
                        f"ip link set {iface} txqueuelen 1000; ip link set {iface} up)")
    _ip("link", "set", iface, "netns", ns)
    _ip("netns", "exec", ns, "ip", "link", "set", iface, "up")


def _can_out(ns: str, iface: str) -> None:
    """IFACE back to the initial namespace (a vcan would vanish with the namespace), up."""
    if exists(ns):
        subprocess.run(["ip", "netns", "exec", ns, "ip", "link", "set", iface, "netns", "1"],
                       capture_output=True)
    subprocess.run(["ip", "link", "set", iface, "up"], capture_output=True)


def _check_free(ns: str) -> None:
    if not exists(ns):
        return
    st = _state(ns)
    if st and _alive(st.get("pid")):
        raise LiveError(f"a live loop is already running in namespace '{ns}' (pid {st['pid']}, "
                        f"model {st.get('model')}, since {st.get('started')}): stop it with "
                        f"Ctrl-C in its terminal or `./satmd live --stop`")
    delete(ns)  # left over from a loop that was killed


def loop_pids(ns: str, st: dict | None) -> list:
    """Every process of the loop: the `./satmd live` that owns it and all in the namespace."""
    pids = set()
    if st and _alive(st.get("pid")):
        pids.add(int(st["pid"]))
    if exists(ns):
        p = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True)
        pids.update(int(x) for x in p.stdout.split() if x.isdigit() and _alive(x))
    pids.discard(os.getpid())
    return sorted(pids)


def _what(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            argv = [a.decode(errors="replace") for a in fh.read().split(b"\0") if a]
    except OSError:
        argv = []
    return f"{os.path.basename(argv[0]) if argv else '?'} (pid {pid}: {' '.join(argv)[:120]})"


def _wait_gone(ns: str, st, timeout_s: float, settle_s: float = 0.5) -> list:
    """The loop's processes still there after timeout_s ([] once none is left and none
    came back within settle_s: something that keeps starting processes there is not gone)."""
    t_end = time.monotonic() + timeout_s
    while True:
        left = loop_pids(ns, st)
        if not left:
            time.sleep(settle_s)
            left = loop_pids(ns, st)
            if not left:
                return left
        if time.monotonic() >= t_end:
            return left
        time.sleep(0.1)


def _kill(pids, sig) -> None:
    for pid in pids:
        try:
            os.kill(pid, sig)
        except OSError:
            pass


def stop(ns: str, timeout_s: float = 10.0) -> int:
    """SIGTERM to the loop's owner (it stops rig, controller and logger and removes the
    namespace), SIGKILL to whatever still runs after timeout_s, then the namespace goes only
    when no process of the loop is left; exit 1 naming those that are."""
    st = _state(ns)
    if not exists(ns):
        print(f"satmd live: no live loop (namespace '{ns}' does not exist)")
        return 0
    left = loop_pids(ns, st)
    owner = int(st["pid"]) if st and _alive(st.get("pid")) else None
    _kill([owner] if owner else left, signal.SIGTERM)
    left = _wait_gone(ns, st, timeout_s)
    killed = []
    if left:
        killed = [_what(p) for p in left]
        _kill(left, signal.SIGKILL)
        left = _wait_gone(ns, st, 3.0)
    if left:
        print(f"satmd: error: live --stop: {len(left)} process(es) of the loop in namespace "
              f"'{ns}' still run after SIGTERM, {timeout_s:g} s and SIGKILL: "
              + "; ".join(_what(p) for p in left)
              + " (the namespace is kept so that they can be found: ip netns pids " + ns + ")",
              file=sys.stderr)
        return 1
    if st and st.get("can"):
        _can_out(ns, st["can"])
    delete(ns)
    if killed:
        print(f"satmd live: stopped the loop in namespace '{ns}' (SIGKILL after {timeout_s:g} s "
              f"for: {'; '.join(killed)})")
    else:
        print(f"satmd live: stopped the loop in namespace '{ns}'")
    return 0


class _Stop(Exception):
    """SIGTERM (from `./satmd live --stop`) or SIGINT to the loop's owner."""


def _on_signal(signum, _frame):
    raise _Stop(signal.Signals(signum).name)


def _spy(ns: str, mode: str):
    if mode == "off" or (mode == "auto" and not os.environ.get("DISPLAY")):
        return None
    jar = os.path.join(binaries.build_dir(), "satmd-lcmtypes.jar")
    from .lcm_spy import spy_command
    return subprocess.Popen(inside_argv(ns, spy_command(jar)), env=child_env(ns),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _loop_argv(a) -> list:
    sets = ["excitation.kind=sine", f"excitation.freq_hz={a.freq!r}",
            f"excitation.duration_s={a.duration!r}", *a.set]
    if a.can:
        argv = [sys.executable, "-m", "satmd_tools.live.live_can", "--iface", a.can, "--model", a.model,
                "--out", a.out]
    else:
        argv = [sys.executable, "-m", "satmd_tools.bus.lcm_run", "--realtime", "--verbose",
                "--model", a.model, "--out", a.out]
    for s in sets:
        argv += ["--set", s]
    # `./satmd set` / `./satmd config` from another terminal write as the operator's
    # sender id ($SATMD_SENDER, default 1): satmd-ctrl takes writes from it only
    argv.append(f"--ctrl-arg=--allow-writes={a.writer}")
    # the store `config save` writes and the next start boots
    argv.append(f"--ctrl-arg=--config-file={a.config_file}")
    return argv


def _config_file(a) -> str:
    return os.path.abspath(a.config_file or os.path.join(a.out, "ctrl.cfg"))


def _summary(out: str, a) -> None:
    lines = [ln for ln in (out or "").splitlines() if ln.strip()]
    try:
        doc = json.loads(lines[-1])
    except (IndexError, ValueError):
        return
    c = doc.get("counters", {}).get("controller", {})
    n = c.get("commands_applied")
    n = f"{n:.0f}" if isinstance(n, (int, float)) else "-"
    print(f"satmd live: ended after {doc.get('sim_s', 0):.1f} s; commands applied {n}; "
          f"log {doc.get('log')} "
          f"(`./satmd analyze {doc.get('log')}` gives the RMS per setting)")


def cmd_live(a) -> int:
    ns = a.name or name()
    try:
        if a.stop:
            return stop(ns, a.stop_timeout)
        from ..params.sender import SenderError, sender_id
        try:
            a.writer = sender_id(a.writer)
        except SenderError as e:
            raise LiveError(f"--allow-writes: {e}") from None
        if not lcm_netns.available()[0]:
            raise LiveError(f"cannot create network namespaces here ({lcm_netns.available()[1]})")
        _check_free(ns)
        create(ns, {"pid": os.getpid(), "model": a.model, "out": a.out, "can": a.can,
                    "started": time.strftime("%Y-%m-%d %H:%M:%S")})
        if a.can:
            try:
                _can_in(ns, a.can)
            except LiveError:
                delete(ns)
                raise
    except LiveError as e:
        print(f"satmd: error: live: {e}", file=sys.stderr)
        return 1
    a.config_file = _config_file(a)
    # SIGTERM (live --stop) and SIGINT end the loop the same way, also when this was started
    # with SIGINT ignored (a non-interactive shell's `&`): the children then get the default
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    spy = web = None
    try:
        over = f" over CAN {a.can}" if a.can else ""
        setcmd = f"./satmd set --can {a.can} w=30" if a.can else "./satmd set w=30"
        print(f"satmd live: {a.model} in real time{over}, sine {a.freq:g} Hz for {a.duration:g} s, in "
              f"network namespace '{ns}'; from another terminal:\n"
              f"  {setcmd:<28} change the running loop (writes allowed "
              f"from sender {a.writer} only)\n"
              f"  ./satmd analyze --follow     RMS per span, live\n"
              f"  ./satmd log FILE.lcm         record the bus\n"
              f"  ./satmd config get|set|save  the controller's configuration "
              f"(store {a.config_file})\n"
              f"  ./satmd dashboard            plots, spans and configuration in a browser\n"
              f"  ./satmd live --stop          end it (or Ctrl-C here)", flush=True)
        from ..params.ctrl_store import block_state
        ok, why = block_state(a.config_file)
        if ok:
            print(f"satmd live: the controller boots the configuration saved in "
                  f"{a.config_file} (not the model's controller settings; delete the file to "
                  f"start from those)", flush=True)
        elif os.path.exists(a.config_file):
            print(f"satmd live: {why}", flush=True)
        spy = _spy(ns, a.spy)
        p = None
        try:
            p = subprocess.Popen(inside_argv(ns, _loop_argv(a)), env=child_env(ns),
                                 stdout=subprocess.PIPE, text=True)
            if a.web is not None:
                web = _web(ns, a)
            out, _ = p.communicate()
            _summary(out, a)
            return p.returncode
        except (_Stop, KeyboardInterrupt):
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # one stop at a time
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            if p is not None:
                _end(p)
            return 0
    finally:
        for q in (web, spy):
            if q is not None:
                _end(q, sig=signal.SIGTERM, timeout_s=3)
        if a.can:
            _can_out(ns, a.can)
        delete(ns)


def _end(p, sig=signal.SIGINT, timeout_s=10.0) -> None:
    """Stop a child: sig (the loop's runner stops its three processes on SIGINT), SIGTERM,
    then SIGKILL."""
    for s_, t in ((sig, timeout_s), (signal.SIGTERM, 3.0)):
        if p.poll() is not None:
            return
        try:
            p.send_signal(s_)
            p.wait(timeout=t)
            return
        except subprocess.TimeoutExpired:
            pass
    p.kill()
    p.wait()


def _web(ns: str, a):
    """`./satmd live --web [PORT]`: the dashboard beside the loop (satmd_tools.live.dashboard)."""
    argv = [sys.executable, "-m", "satmd_tools.cli", "dashboard", "--port", str(a.web),
            "--name", ns]
    if a.can:
        argv += ["--can", a.can]
    return subprocess.Popen(argv, env=dict(os.environ, **lcm_netns.env()))


def cmd_log(a) -> int:
    """`./satmd log FILE.lcm`: satmd-logger on the live loop's bus until Ctrl-C."""
    join("log", explicit_url=bool(a.lcm_url))
    from ..bus.lcm_run import logger_path
    argv = [logger_path(), a.file]
    env = dict(os.environ, **({"LCM_DEFAULT_URL": a.lcm_url} if a.lcm_url else {}))
    try:
        return subprocess.call(argv, env=env)
    except KeyboardInterrupt:
        return 0


def add_parsers(sub) -> None:
    p = sub.add_parser("live", help="a real-time loop to tune by hand (set/analyze --follow "
                                    "join it from other terminals)")
    p.add_argument("--model", default="fw-davbg", help="a sampled model (default fw-davbg)")
    p.add_argument("--freq", type=float, default=24.0, help="excitation sine [Hz] (default 24)")
    p.add_argument("--duration", type=float, default=600.0, help="run length [s] (default 600)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="rig-emu parameter override (repeatable)")
    p.add_argument("--out", default="out/live", help="log and series folder (default out/live)")
    p.add_argument("--spy", choices=("auto", "on", "off"), default="auto",
                   help="lcm-spy beside the loop (auto: when $DISPLAY is set)")
    p.add_argument("--name", default=None, help=f"namespace name (default ${NAME_ENV} or "
                                               f"{DEFAULT_NAME})")
    p.add_argument("--can", default=None, metavar="IFACE",
                   help="run the loop over SocketCAN on IFACE (e.g. vcan0) instead of LCM")
    p.add_argument("--stop", action="store_true", help="stop the running live loop (SIGTERM, "
                   "SIGKILL after --stop-timeout; exit 1 naming what still runs)")
    p.add_argument("--stop-timeout", type=float, default=10.0, metavar="S",
                   help="with --stop: seconds before SIGKILL (default 10)")
    p.add_argument("--config-file", default=None, metavar="PATH",
                   help="satmd-ctrl's stored configuration: `config save` writes it, the next "
                        "start boots it (default OUT/ctrl.cfg, i.e. out/live/ctrl.cfg)")
    p.add_argument("--web", nargs="?", type=int, const=8022, default=None, metavar="PORT",
                   help="serve the dashboard on http://127.0.0.1:PORT (default 8022) "
                        "beside the loop")
    p.add_argument("--allow-writes", dest="writer", default=None, metavar="ID",
                   help="the sender id whose writes satmd-ctrl takes (default $SATMD_SENDER "
                        "or 1, what `./satmd set` sends)")
    p.set_defaults(fn=cmd_live)
    q = sub.add_parser("log", help="record the live loop's bus (satmd-logger) until Ctrl-C")
    q.add_argument("file", help="output .lcm file")
    q.add_argument("--lcm-url", default=None, help="LCM provider (default: the live loop's)")
    q.set_defaults(fn=cmd_log)
