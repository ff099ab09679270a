"""The closed loop's three processes, started and torn down in one place: satmd-logger,
satmd-ctrl and rig-emu (lcm_run over LCM, live_can over SocketCAN).

    ran = run_three(logger_argv, ctrl_argv, rig_argv, what="over CAN")
    ran.doc, ran.ctrl_err, ran.ctrl_out    rig-emu's run JSON; satmd-ctrl's stderr, stdout

Start order: logger, controller, 0.3 s, the rig. The children write to files, never to a
pipe read only at the end (a controller blocked on a full stderr pipe stops answering);
only rig-emu's stdout is a pipe. Every child gets PR_SET_PDEATHSIG. Teardown, whatever
happened: rig and controller SIGTERM, 0.3 s for the last messages, the logger SIGINT, each
SIGKILLed after 5 s (the logger after LOGGER_STOP_S) and waited for: when run_three returns
or raises, no child of it runs.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass

from .. import binaries

SETTLE_S = 0.3     # logger subscribed and controller on the bus before the rig starts
# the logger's stop ends with an fsync of the whole log: on a disk busy with a build beside
# that can take seconds, and a SIGKILL then would lose what it was writing ("satmd-logger
# exited -9" in one clean-clone make test; a likely cause, not a reproduced one)
LOGGER_STOP_S = 30.0


class LoopError(RuntimeError):
    """A process of the loop failed; the message says which and why."""


def ctl_config(model, sets=(), config=None):
    """('sampled'|'continuous', ['--set', 'k=v', ...]) for satmd-ctrl, from rig-emu."""
    p = binaries.rig_emu(["ctl-config", *binaries.emu_args(model, sets, config)], timeout_s=30)
    mode, args = "sampled", []
    for ln in p.stdout.splitlines():
        ln = ln.strip()
        if ln.startswith("# controller.mode="):
            mode = ln.split("=", 1)[1]
        elif ln and not ln.startswith("#"):
            args += ["--set", ln]
    return mode, args


def controller_sets(model, sets, ctrl_args, config=None, over="as a separate process"):
    """satmd-ctrl's --set arguments for the model (none when it boots a stored
    configuration, which boots as it was saved); LoopError for a continuous controller."""
    mode, ctl_sets = ctl_config(model, sets, config)
    from ..params.ctrl_store import boots_stored
    if mode != "sampled":
        raise LoopError(f"model '{model}' has a continuous controller (evaluated at the "
                        f"integration rate): it cannot run {over}")
    return [] if boots_stored(ctrl_args) else ctl_sets


_rt = {}  # priority -> whether SCHED_FIFO at it is permitted


def rt_prefix(prio: int) -> list:
    """["chrt", "-f", prio] when SCHED_FIFO at prio is permitted here (RLIMIT_RTPRIO may
    allow some priorities and not others; SATMD_LCM_RT=0: never), else []."""
    if os.environ.get("SATMD_LCM_RT", "1") == "0":
        return []
    if prio not in _rt:
        try:
            _rt[prio] = subprocess.run(["chrt", "-f", str(prio), "true"],
                                       capture_output=True).returncode == 0
        except OSError:
            _rt[prio] = False
    return ["chrt", "-f", str(prio)] if _rt[prio] else []


def pin(role: str) -> list:
    """CPU placement: rig and controller share one CPU, the logger gets another.

    A lockstep round trip is two wake-ups (rig and controller read the udpm socket
    themselves, not through liblcm's receive thread and pipe); on this VM a wake-up on
    the same CPU is a context switch, across CPUs an inter-processor interrupt: measured
    78x vs 54x real time (round trip 17 vs 30 us; with liblcm's receive path 62 vs
    114 us). The logger never sleeps on the socket (it drains it every millisecond), so
    the loop's sends raise no interrupt on its CPU. SATMD_LCM_PIN=0 turns placement off."""
    n = os.cpu_count() or 1
    if n < 2 or os.environ.get("SATMD_LCM_PIN", "1") == "0" or shutil.which("taskset") is None:
        return []
    return ["taskset", "-c", str(n - 1 if role == "loop" else 0)]


def die_with_parent():
    """preexec_fn: SIGTERM the child when this launcher dies, so no loop process outlives
    an interrupted run (Linux PR_SET_PDEATHSIG); and the stop signals at their default
    action: one ignored here (a launcher started in the background by a non-interactive
    shell has SIGINT ignored) stays ignored across the exec, and a child that stops on the
    default action (rig-emu) or traps it (sh cannot trap a signal ignored on entry) would
    run on to the SIGKILL. (satmd-ctrl and satmd-logger block theirs for a signalfd, and a
    blocked signal is queued even when ignored.)"""
    import ctypes
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def stop(p, sig, timeout_s=5.0, resend_s=1.0):
    """Signal a child and wait for it, the signal sent again every resend_s; SIGKILL when it
    has not ended after timeout_s. Again, because one signal can be lost: a SIGINT that
    reaches a child still between fork and exec is taken by the handler copied from this
    Python process and gone after the exec, and on a machine at load 7-11 a child started
    0.6 s before may not have reached its exec yet; the logger would then run on to the
    SIGKILL ("satmd-logger exited -9", seen at that load; this is a likely cause, not a
    reproduced one). The loop's programs read their stop signals from a signalfd, so a
    second one changes nothing."""
    if p is None or p.poll() is not None:
        return
    t_end = time.monotonic() + timeout_s
    while True:
        p.send_signal(sig)
        try:
            p.wait(timeout=max(0.0, min(resend_s, t_end - time.monotonic())))
            return
        except subprocess.TimeoutExpired:
            if time.monotonic() >= t_end:
                break
    p.kill()
    p.wait()


def start(argv, stdout=subprocess.DEVNULL, stderr=None, **kw):
    """One child of the loop: dies with this process (PR_SET_PDEATHSIG)."""
    return subprocess.Popen(argv, stdout=stdout, stderr=stderr, preexec_fn=die_with_parent, **kw)


@dataclass
class Ran:
    doc: dict
    ctrl_err: str
    ctrl_out: str
    ctrl_status: int | None


def _error_of(err: str, status: int) -> str:
    msg = [ln for ln in err.splitlines() if ln.startswith("rig-emu: error")]
    return msg[-1] if msg else f"rig-emu exited {status}: {err.strip()[-400:]}"


def run_three(logger_argv, ctrl_argv, rig_argv, *, ctrl_err_path=None, ctrl_stdout=False,
              started=None, where="") -> Ran:
    """Run the loop to the rig's end (module docstring). ctrl_err_path: satmd-ctrl's stderr
    into that file (kept), else a temporary one; ctrl_stdout: keep its stdout too.
    started(): called once the rig runs; what it returns is called after the rig ended
    well. where: appended to a rig failure's message (e.g. where the controller's log is)."""
    for exe in (binaries.satmd_ctrl_path(), binaries.rig_emu_path(), binaries.logger_path()):
        if not os.access(exe, os.X_OK):
            raise LoopError(f"'{exe}' not found (run `make build`)")
    procs = {}
    logger_err, ctrl_out_f = binaries.spool(), binaries.spool() if ctrl_stdout else None
    ctrl_err_f = open(ctrl_err_path, "w+") if ctrl_err_path else binaries.spool()
    try:
        procs["logger"] = start(logger_argv, stderr=logger_err)
        procs["ctrl"] = start(ctrl_argv, stdout=ctrl_out_f or subprocess.DEVNULL,
                              stderr=ctrl_err_f)
        time.sleep(SETTLE_S)
        for name, p, f in (("satmd-logger", procs["logger"], logger_err),
                           ("satmd-ctrl", procs["ctrl"], ctrl_err_f)):
            if p.poll() is not None:
                raise LoopError(f"{name} exited: {binaries.spooled(f).strip()[-400:]}")
        procs["rig"] = start(rig_argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        after = started() if started else None
        out, err = procs["rig"].communicate(timeout=binaries.RUN_TIMEOUT_S)
        if after:
            after()
        if procs["rig"].returncode != 0:
            raise LoopError(_error_of(err, procs["rig"].returncode) + where)
        doc = json.loads([ln for ln in out.splitlines() if ln.strip()][-1])
    finally:
        stop(procs.get("rig"), signal.SIGTERM)
        stop(procs.get("ctrl"), signal.SIGTERM)
        time.sleep(SETTLE_S)  # the last messages reach the logger
        stop(procs.get("logger"), signal.SIGINT, timeout_s=LOGGER_STOP_S)
        running = [f"{n} (pid {p.pid})" for n, p in procs.items() if p.poll() is None]
        if running:  # stop() waits for each one: this is a bug, not a slow child
            raise LoopError(f"still running after the teardown: {', '.join(running)}")
    logger = procs["logger"]
    if logger.returncode != 0:  # a write error (disk full ...): the log is incomplete
        msg = [ln for ln in binaries.spooled(logger_err).splitlines() if "error" in ln]
        raise LoopError(msg[-1] if msg else f"satmd-logger exited {logger.returncode}")
    ran = Ran(doc, binaries.spooled(ctrl_err_f), binaries.spooled(ctrl_out_f),
              procs["ctrl"].returncode)
    ctrl_err_f.close()
    return ran


def controller_summary(ctrl_err: str) -> str:
    """satmd-ctrl's exit summary line ("... stopped ..."), else the end of its stderr."""
    summary = [ln for ln in ctrl_err.splitlines() if "stopped" in ln]
    return summary[-1] if summary else ctrl_err.strip()[-400:]
