"""`./satmd live --can IFACE`: the live loop over SocketCAN, run inside the live namespace.

    python -m satmd_tools.live.live_can --iface vcan0 --model fw-davbg --out DIR [--set K=V]...
           [--ctrl-arg ARG]...

rig-emu --can-realtime on IFACE against satmd-ctrl --can IFACE (--mode lockstep --rt on),
and satmd-logger on the namespace's LCM, where the rig also publishes run_info and
rig_truth (--can-lcm) for `analyze --follow` and `log`. The last stdout line is rig-emu's
run JSON plus "log" and "controller" (satmd-ctrl's exit summary).
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from .. import binaries
from ..bus import lcm_netns
from ..binaries import logger_path, satmd_ctrl_path
from ..bus.launcher import LoopError, controller_sets, controller_summary, rt_prefix, run_three


def run(iface: str, model: str, sets, out_dir: str, ctrl_args=()) -> dict:
    os.makedirs(out_dir, exist_ok=True)
    prefix = os.path.join(out_dir, model)
    log = prefix + ".lcm"
    ctl_sets = controller_sets(model, sets, ctrl_args, over="over CAN")
    # SCHED_FIFO for rig and logger only with a second CPU: on one (the test VM) a FIFO rig
    # that keeps up with the wall clock runs into the kernel's RT throttling and stalls the
    # controller for tens of ms (measured: controller lost after 1.5 s); satmd-ctrl itself
    # is FIFO 55 (--rt on) either way
    rt = rt_prefix if (os.cpu_count() or 1) > 1 else (lambda prio: [])
    ctrl = [satmd_ctrl_path(), "--can", iface, "--mode", "lockstep", "--rt", "on", "--prio", "55",
            "--exit-on-last", *ctl_sets, *ctrl_args]
    rig = [*rt(50), binaries.rig_emu_path(), "run", *binaries.emu_args(model, sets, None),
           "--out", prefix, "--quiet", "--can", iface, "--can-realtime", "--can-sync-us", "1000",
           "--can-lcm", os.environ.get("LCM_DEFAULT_URL", lcm_netns.URL)]
    # the controller's stderr stays beside the run (prefix.ctrl.err); rig-emu waits for
    # CTRL_STATUS on the bus
    ran = run_three([*rt(60), logger_path(), log], ctrl, rig, ctrl_err_path=prefix + ".ctrl.err",
                    ctrl_stdout=True, where=f" (controller: {prefix}.ctrl.err)")
    report = [ln for ln in ran.ctrl_out.splitlines() if ln.startswith("{")]
    doc = ran.doc
    doc.update(log=log, controller=controller_summary(ran.ctrl_err),
               controller_can=json.loads(report[-1])["can"] if report else None)
    return doc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m satmd_tools.live.live_can")
    ap.add_argument("--iface", required=True)
    ap.add_argument("--model", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--ctrl-arg", action="append", default=[], help="one more satmd-ctrl argument")
    a = ap.parse_args(argv)
    try:
        doc = run(a.iface, a.model, a.set, a.out, a.ctrl_arg)
    except (LoopError, binaries.EmuError) as e:
        print(f"live_can: error: {e}", file=sys.stderr)
        return 1
    print(json.dumps(doc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
