"""The "lcm" runner of run-all / eval: every model leaves OUT/<model>.lcm, analysed from it.
Sampled controllers (fw-davbg) run as satmd-ctrl against rig-emu over LCM in lockstep in a
private namespace (satmd_tools.bus.lcm_run). The thesis reference models evaluate their
controller at every integration step, which cannot be another process: rig-emu runs them
in process and writes the same log (`rig-emu run --lcm-log`; run_info's transport says
"inproc"), as it does for a sampled model where no namespace can be made (meta["lcm_fallback"]).
"""

from __future__ import annotations

import os
import sys

from .. import binaries
from . import lcm_netns, lcm_run
from ..analysis import lcmlog, logcheck, rundata


def _logged_inproc(model, sets, config, out_dir):
    prefix = os.path.join(out_dir, model)
    binaries.rig_emu(["run", *binaries.emu_args(model, sets, config), "--out", prefix, "--quiet",
                      "--lcm-log", prefix + ".lcm"])
    return prefix + ".lcm"


def run_lcm(model: str, sets=(), config=None, out_dir: str = ".") -> rundata.RunData:
    os.makedirs(out_dir, exist_ok=True)
    mode, _ = lcm_run.ctl_config(model, sets, config)
    fallback = None
    doc = None
    if mode == "sampled":
        ok, why = lcm_netns.available()
        if ok:
            try:
                doc = lcm_run.run_loop(model, sets, config, out_dir)
            except lcm_run.LoopError as e:
                raise binaries.EmuError(f"lcm: {model}: {e}", 1) from None
            log = doc["log"]
        else:
            fallback = f"no private network namespace ({why}): ran in process"
            print(f"satmd: note: {model}: {fallback}", file=sys.stderr)
            log = _logged_inproc(model, sets, config, out_dir)
    else:
        log = _logged_inproc(model, sets, config, out_dir)
    run = lcmlog.load(log)
    logcheck.plausible(run, log)
    run = logcheck.require_complete(run, log, False)
    run.meta["log_path"] = log
    if doc is not None:
        run.meta["lcm_run"] = {k: doc.get(k) for k in ("wall_s", "sim_s", "transport",
                                                       "controller", "counters")}
        run.meta["wall_s"] = doc.get("wall_s", run.meta.get("wall_s"))
    if fallback:
        run.meta["lcm_fallback"] = fallback
    return run

