"""Running one sweep through a transport, returning its RunData.

A runner is `fn(model, sets, config, out_dir) -> RunData`; it leaves its artefacts in
out_dir named after the model. Transports:

  inproc  rig-emu alone, closed loop in one process: out_dir/<model>.npy + .json
  lcm     emulator and firmware as two processes over LCM, logged by lcm-logger:
          out_dir/<model>.lcm (registered by satmd_tools.lcm_transport when present)

`register_runner` lets another module add or replace a transport without touching the CLI.
"""

from __future__ import annotations

import json
import os
import subprocess
from . import rundata

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUN_TIMEOUT_S = 900


class EmuError(RuntimeError):
    """rig-emu refused or failed; `str()` is its one-line message, `status` its exit code."""

    def __init__(self, message: str, status: int = 2):
        super().__init__(message)
        self.status = status


def build_dir() -> str:
    """build/, or $SATMD_BUILD (a relative path is taken from the repository root)."""
    return os.path.join(ROOT, os.environ.get("SATMD_BUILD", "build"))


def rig_emu_path() -> str:
    """build/bin/rig-emu, or $SATMD_RIG_EMU (used by developers with their own build dir)."""
    exe = os.environ.get("SATMD_RIG_EMU")
    return os.path.join(ROOT, exe) if exe else os.path.join(build_dir(), "bin", "rig-emu")


def _error_line(stderr: str, status: int) -> str:
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    for ln in lines:
        if ln.startswith("rig-emu: error:"):
            return ln
    if lines:
        return f"rig-emu: error: {lines[-1]}"
    return f"rig-emu: error: exited with status {status} and no message"


def rig_emu(args, timeout_s: float = RUN_TIMEOUT_S) -> subprocess.CompletedProcess:
    exe = rig_emu_path()
    if not os.access(exe, os.X_OK):
        raise EmuError(f"rig-emu not found at '{exe}' (run `make build`, "
                       f"or set SATMD_RIG_EMU)", 2)
    try:
        p = subprocess.run([exe, *args], capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise EmuError(f"rig-emu: error: no result within {timeout_s:g} s "
                       f"(args: {' '.join(args)})", 1) from None
    if p.returncode != 0:
        raise EmuError(_error_line(p.stderr, p.returncode), p.returncode)
    return p


def emu_args(model: str, sets=(), config: str | None = None) -> list:
    a = ["--model", model]
    if config:
        a += ["--config", config]
    for s in sets:
        a += ["--set", s]
    return a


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


def _run_lcm_missing(model, sets=(), config=None, out_dir="."):
    raise EmuError("transport 'lcm' is not available in this build "
                   "(satmd_tools.lcm_transport missing); use --transport inproc", 2)


RUNNERS = {"inproc": run_inproc, "lcm": _run_lcm_missing}


def register_runner(name: str, fn) -> None:
    RUNNERS[name] = fn


def get_runner(name: str):
    if name == "lcm":
        try:  # the LCM transport registers itself on import
            from . import lcm_transport  # noqa: F401
        except ImportError:
            pass
    try:
        return RUNNERS[name]
    except KeyError:
        raise EmuError(f"unknown transport '{name}'; allowed: {', '.join(sorted(RUNNERS))}",
                       2) from None
