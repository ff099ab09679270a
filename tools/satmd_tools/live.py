"""`./satmd live` / `make live`: a real-time loop to tune by hand, in one named private
network namespace that the other commands join by themselves.

    ./satmd live [--model fw-davbg] [--freq 24] [--duration 600] [--spy auto|on|off]
                 [--set KEY=VALUE ...] [--out DIR] [--can IFACE]
    ./satmd live --stop

The loop is rig-emu in real time against satmd-ctrl's fixed-rate loop over LCM, with
satmd-logger recording it (satmd_tools.lcm_run), excited by a fixed sine (--freq) so that a
parameter change shows as a change of the steady RMS. It runs in the network namespace
`satmd-live` ($SATMD_LIVE_NS): lo only, multicast on lo, nothing routed
(satmd_tools.lcm_netns). While it exists, `./satmd set`, `./satmd analyze --follow` and
`./satmd log` started from any terminal re-run themselves inside it (join()); without a live
loop and outside a namespace they refuse rather than multicast on the host's network.
lcm-spy opens beside the loop when a display is there ($DISPLAY; on a machine without one,
run the command under `xvfb-run -a`).

With --can IFACE the loop runs over SocketCAN instead (satmd_tools.live_can: rig-emu
--can-realtime against satmd-ctrl --can, the rig's run_info / rig_truth still on the
namespace's LCM for analyze --follow and the logger). IFACE (vcan0, or an adapter's can0) is
moved into the namespace for the loop's lifetime and back afterwards, so CAN tools from
another terminal reach it through `ip netns exec satmd-live ...`; `./satmd set --can IFACE`
joins by itself (join_can()).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from . import binaries, lcm_netns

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


def join(tool: str, explicit_url: bool = False) -> None:
    """Make sure this process talks to the live loop's network: return when it already is in
    a satmd namespace or the caller named its own LCM URL; re-run the command inside the live
    namespace when one exists (does not return); else LiveError."""
    if lcm_netns.inside() or explicit_url:
        return
    ns = name()
    if exists(ns):
        argv = [sys.executable, "-m", "satmd_tools.cli", *sys.argv[1:]]
        sys.stdout.flush()
        os.execvpe("ip", inside_argv(ns, argv), child_env(ns))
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
        argv = [sys.executable, "-m", "satmd_tools.cli", *sys.argv[1:]]
        sys.stdout.flush()
        os.execvpe("ip", inside_argv(ns, argv), child_env(ns))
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


def stop(ns: str) -> int:
    st = _state(ns)
    if not exists(ns):
        print(f"satmd live: no live loop (namespace '{ns}' does not exist)")
        return 0
    if st and _alive(st.get("pid")):
        os.kill(int(st["pid"]), signal.SIGINT)
        for _ in range(100):
            if not _alive(st["pid"]):
                break
            time.sleep(0.1)
    if st and st.get("can"):
        _can_out(ns, st["can"])
    delete(ns)
    print(f"satmd live: stopped the loop in namespace '{ns}'")
    return 0


def _spy(ns: str, mode: str):
    if mode == "off" or (mode == "auto" and not os.environ.get("DISPLAY")):
        return None
    jar = os.path.join(binaries.build_dir(), "satmd-lcmtypes.jar")
    from .lcm_spy import spy_command
    return subprocess.Popen(inside_argv(ns, spy_command(jar)), env=child_env(ns),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _loop_argv(a) -> list:
    sets = [f"excitation.kind=sine", f"excitation.freq_hz={a.freq!r}",
            f"excitation.duration_s={a.duration!r}", *a.set]
    if a.can:
        argv = [sys.executable, "-m", "satmd_tools.live_can", "--iface", a.can, "--model", a.model,
                "--out", a.out]
    else:
        argv = [sys.executable, "-m", "satmd_tools.lcm_run", "--realtime", "--verbose",
                "--model", a.model, "--out", a.out]
    for s in sets:
        argv += ["--set", s]
    # `./satmd set` / `./satmd config` from another terminal write as the operator's
    # sender id ($SATMD_SENDER, default 1): satmd-ctrl takes writes from it only
    argv.append(f"--ctrl-arg=--allow-writes={a.writer}")
    return argv


def _summary(out: str, a) -> None:
    lines = [ln for ln in (out or "").splitlines() if ln.strip()]
    try:
        doc = json.loads(lines[-1])
    except (IndexError, ValueError):
        return
    c = doc.get("counters", {}).get("controller", {})
    print(f"satmd live: ended after {doc.get('sim_s', 0):.1f} s; commands applied "
          f"{c.get('commands_applied', '-')}; log {doc.get('log')} "
          f"(`./satmd analyze {doc.get('log')}` gives the RMS per setting)")


def cmd_live(a) -> int:
    ns = a.name or name()
    try:
        if a.stop:
            return stop(ns)
        from .sender import SenderError, sender_id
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
    spy = None
    try:
        over = f" over CAN {a.can}" if a.can else ""
        setcmd = f"./satmd set --can {a.can} w=30" if a.can else "./satmd set w=30"
        print(f"satmd live: {a.model} in real time{over}, sine {a.freq:g} Hz for {a.duration:g} s, in "
              f"network namespace '{ns}'; from another terminal:\n"
              f"  {setcmd:<28} change the running loop (writes allowed "
              f"from sender {a.writer} only)\n"
              f"  ./satmd analyze --follow     RMS per span, live\n"
              f"  ./satmd log FILE.lcm         record the bus\n"
              f"  ./satmd live --stop          end it (or Ctrl-C here)", flush=True)
        spy = _spy(ns, a.spy)
        p = subprocess.Popen(inside_argv(ns, _loop_argv(a)), env=child_env(ns),
                             stdout=subprocess.PIPE, text=True)
        try:
            out, _ = p.communicate()
            _summary(out, a)
            return p.returncode
        except KeyboardInterrupt:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
            return 0
    finally:
        if spy is not None:
            spy.terminate()
        if a.can:
            _can_out(ns, a.can)
        delete(ns)


def cmd_log(a) -> int:
    """`./satmd log FILE.lcm`: satmd-logger on the live loop's bus until Ctrl-C."""
    try:
        join("log", explicit_url=bool(a.lcm_url))
    except LiveError as e:
        print(f"satmd: error: {e}", file=sys.stderr)
        return 1
    from .lcm_run import logger_path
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
    p.add_argument("--stop", action="store_true", help="stop the running live loop")
    p.add_argument("--allow-writes", dest="writer", default=None, metavar="ID",
                   help="the sender id whose writes satmd-ctrl takes (default $SATMD_SENDER "
                        "or 1, what `./satmd set` sends)")
    p.set_defaults(fn=cmd_live)
    q = sub.add_parser("log", help="record the live loop's bus (satmd-logger) until Ctrl-C")
    q.add_argument("file", help="output .lcm file")
    q.add_argument("--lcm-url", default=None, help="LCM provider (default: the live loop's)")
    q.set_defaults(fn=cmd_log)
