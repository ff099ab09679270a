"""Running one sweep through a transport, returning its RunData.

A runner is `fn(model, sets, config, out_dir) -> RunData`; it leaves its artefacts in
out_dir named after the model. Transports:

  inproc  rig-emu alone, closed loop in one process: out_dir/<model>.npy + .json
  lcm     emulator and firmware as two processes over LCM, logged by satmd-logger:
          out_dir/<model>.lcm (satmd_tools.bus.lcm_transport)

`register_runner` lets another module add or replace a transport without touching the CLI.
`load` reads a run back from either kind of file.
"""

from __future__ import annotations

import json
import os

from ..analysis import logcheck, rundata
# re-exported: callers and tests use runner.rig_emu_path() etc.
from ..binaries import (ROOT, RUN_TIMEOUT_S, EmuError, build_dir, emu_args,  # noqa: F401
                        rig_emu, rig_emu_path)


def run_inproc(model: str, sets=(), config: str | None = None, out_dir: str = ".") -> rundata.RunData:
    prefix = os.path.join(out_dir, model)
    p = rig_emu(["run", *emu_args(model, sets, config), "--out", prefix, "--quiet"])
    run = rundata.load_npy_pair(prefix)
    # The last stdout line is the run's JSON; prefer it for wall/sim time if it parses.
    last = [ln for ln in p.stdout.splitlines() if ln.strip()]
    if last:
        try:
            run.meta.update(json.loads(last[-1]))
        except json.JSONDecodeError:
            pass
    return run


def run_lcm(model: str, sets=(), config: str | None = None, out_dir: str = ".") -> rundata.RunData:
    """lcm_transport.run_lcm, imported when first used (./satmd sweep on the default
    transport does not load the LCM modules)."""
    from ..bus import lcm_transport
    return lcm_transport.run_lcm(model, sets, config, out_dir)


RUNNERS = {"inproc": run_inproc, "lcm": run_lcm}


def register_runner(name: str, fn) -> None:
    RUNNERS[name] = fn


def get_runner(name: str):
    try:
        return RUNNERS[name]
    except KeyError:
        raise EmuError(f"unknown transport '{name}'; allowed: {', '.join(sorted(RUNNERS))}",
                       2) from None


def load(path: str, allow_gaps: bool = False, allow_partial: bool = False) -> rundata.RunData:
    """Load a run from any supported file (dispatch on extension / content): an
    lcm-logger log (allow_gaps: see lcmlog.load) or the rig-emu .npy/.json pair.
    An incomplete run (logcheck.completeness) is a RunDataError naming why, unless
    allow_partial: then meta["incomplete"] lists why."""
    from ..analysis import lcmlog
    if path.endswith(".lcm.gz"):  # run-all --compact's log (satmd_tools.analysis.compact)
        from ..analysis.compact import open_log
        with open_log(path) as plain:
            run = lcmlog.load(plain, allow_gaps=allow_gaps, allow_partial=allow_partial)
        run.source = path
    elif path.endswith(".lcm") or (os.path.isfile(path) and rundata.looks_like_lcm_log(path)):
        run = lcmlog.load(path, allow_gaps=allow_gaps, allow_partial=allow_partial)
    else:
        run = rundata.load_npy_pair(path)
    logcheck.plausible(run, path)
    return logcheck.require_complete(run, path, allow_partial)
