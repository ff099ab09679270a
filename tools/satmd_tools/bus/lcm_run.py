"""One closed loop over LCM: satmd-logger, satmd-ctrl and rig-emu as three processes, in a
private network namespace (`run_loop()` enters one itself). The controller is configured
from the model as the in-process link configures the core (`rig-emu ctl-config`); the bus
is logged by satmd-logger (lcm-logger drops messages under load) to OUT/<model>.lcm.

    python -m satmd_tools.bus.lcm_run --model fw-davbg --out out [--set K=V]... [--realtime]
           [--ctrl-arg ARG]... [--rig-arg ARG]... [--at-set SECONDS KEY=VALUE[,KEY=VALUE]]

The last stdout line is rig-emu's run JSON plus "log", "controller" (satmd-ctrl's exit
summary) and "actions" (the online changes made and their answers).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time

from .. import binaries
from . import lcm_netns
from ..binaries import logger_path, satmd_ctrl_path  # noqa: F401 (lcm_run.satmd_ctrl_path)
from .launcher import LoopError, controller_sets, controller_summary, pin, rt_prefix, run_three
from .launcher import ctl_config  # noqa: F401 (lcm_run.ctl_config)


def lcm_bin(name: str) -> str:
    import lcm
    return os.path.join(os.path.dirname(os.path.dirname(lcm.__file__)), "bin", name)


def _inside(model, sets, config, out_dir, realtime, ctrl_args, rig_args, at_set, quiet):
    os.makedirs(out_dir, exist_ok=True)
    prefix = os.path.join(out_dir, model)
    log = prefix + ".lcm"
    ctl_sets = controller_sets(model, sets, ctrl_args, config)
    if at_set and not any(a.startswith("--allow-writes") for a in ctrl_args):
        # the online changes are this tool's: writes from the operator's sender id only
        from ..params.sender import sender_id
        ctrl_args = [*ctrl_args, f"--allow-writes={sender_id()}"]
    # SCHED_FIFO where permitted (else silently normal, noted in ctrl_status.rt_note): on a
    # loaded 2-core machine it decides whether the loop keeps its rate; logger above
    # controller above rig, so nothing that must keep up waits for the integrator.
    # Real time only: a lockstep rig computes as fast as it can, so at SCHED_FIFO rig and
    # controller held their CPU 95 % of each second and the kernel's real-time throttling
    # stopped every SCHED_FIFO task on it for the rest, a real-time loop beside included
    # (a clean-clone make test: one 100 ms stall of the flood test's rig and controller
    # while the doc-test's lane ran lockstep loops). Lockstep needs no priority: its
    # results do not depend on timing.
    ctrl = [*pin("loop"), satmd_ctrl_path(), "--mode", "fixed" if realtime else "lockstep",
            "--rt", "on" if realtime else "off", "--prio", "55", *ctl_sets,
            # real time: the rig's clock plays the ADC's, so the controller's ticks are
            # phase-locked 150 us after its frames (each tick takes a fresh sample)
            *(["--align-us", "150"] if realtime else []), *ctrl_args]
    rig = [*pin("loop"), *(rt_prefix(50) if realtime else []), binaries.rig_emu_path(), "run", *binaries.emu_args(model, sets, config), "--out",
           prefix, "--transport", "lcm", "--quiet",
           # lockstep: rig_truth in batches of 10 frames (40 samples, 50 Hz): fewer
           # datagrams per frame (measured 23x -> 30x real time on liblcm's receive path);
           # real time keeps one batch per frame for live views
           *(["--realtime"] if realtime else ["--truth-frames", "10"]),
           *rig_args]
    actions = []

    def online_changes():  # --at-set: `./satmd set` at its time from the rig's start
        t0 = time.monotonic()

        def fire(what, at_s):
            cmd = [sys.executable, "-m", "satmd_tools.cli", "set", *what.split(",")]
            p = subprocess.run(cmd, capture_output=True, text=True, env=lcm_netns.env())
            actions.append({"at_s": at_s, "wall_s": time.monotonic() - t0, "set": what,
                            "status": p.returncode, "answer": (p.stdout + p.stderr).strip()})
        timers = [threading.Timer(at_s, fire, (what, at_s)) for at_s, what in at_set]
        for t in timers:
            t.start()
        return lambda: [t.join() for t in timers]

    # satmd-logger, not lcm-logger: same file format, but lcm-logger dispatches from
    # LCM's default 30-message queue and drops messages on a loaded machine
    ran = run_three([*pin("logger"), *rt_prefix(60), logger_path(), log], ctrl, rig,
                    started=online_changes)
    doc = ran.doc
    doc.update(log=log, controller=controller_summary(ran.ctrl_err),
               controller_status=ran.ctrl_status, actions=actions)
    if not quiet:
        print(f"lcm_run: {model}: {doc.get('sim_s', 0):.1f} s simulated in "
              f"{doc.get('wall_s', 0):.2f} s wall over LCM; log {log}", file=sys.stderr)
    return doc


def run_loop(model, sets=(), config=None, out_dir=".", realtime=False, ctrl_args=(),
             rig_args=(), at_set=(), quiet=True) -> dict:
    """Run the loop (in a fresh namespace unless already in one); returns the JSON doc."""
    if lcm_netns.inside():
        return _inside(model, list(sets), config, out_dir, realtime, list(ctrl_args),
                       list(rig_args), list(at_set), quiet)
    ok, why = lcm_netns.available()
    if not ok:
        raise LoopError(f"cannot create a private network namespace for LCM ({why}); "
                        f"two processes over LCM need one (no packet may leave loopback)")
    argv = [sys.executable, "-m", "satmd_tools.bus.lcm_run", "--model", model, "--out", out_dir]
    for s in sets:
        argv += ["--set", s]
    if config:
        argv += ["--config", config]
    if realtime:
        argv.append("--realtime")
    for a in ctrl_args:
        argv.append(f"--ctrl-arg={a}")
    for a in rig_args:
        argv.append(f"--rig-arg={a}")
    for t, w in at_set:
        argv += ["--at-set", str(t), w]
    p = lcm_netns.run(argv, capture_output=True, text=True, timeout=binaries.RUN_TIMEOUT_S + 60)
    lines = [ln for ln in p.stdout.splitlines() if ln.strip()]
    if p.returncode != 0 or not lines:
        err = [ln for ln in p.stderr.splitlines() if ln.strip()]
        raise LoopError(err[-1] if err else f"lcm_run exited {p.returncode}")
    return json.loads(lines[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m satmd_tools.bus.lcm_run")
    ap.add_argument("--model", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--config")
    ap.add_argument("--realtime", action="store_true")
    ap.add_argument("--ctrl-arg", action="append", default=[])
    ap.add_argument("--rig-arg", action="append", default=[])
    ap.add_argument("--at-set", nargs=2, action="append", default=[], metavar=("S", "K=V"))
    ap.add_argument("--verbose", action="store_true")
    a = ap.parse_args(argv)
    try:
        doc = run_loop(a.model, a.set, a.config, a.out, a.realtime, a.ctrl_arg, a.rig_arg,
                       [(float(t), w) for t, w in a.at_set], quiet=not a.verbose)
    except (LoopError, binaries.EmuError) as e:
        print(str(e) if str(e).startswith(("rig-emu", "lcm")) else f"lcm_run: error: {e}",
              file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # stopped (live --stop, Ctrl-C): the finally above ended the loop
        return 130
    print(json.dumps(doc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
