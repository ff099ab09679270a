"""Where the built programs are, and calling rig-emu: the bottom layer of satmd_tools.

Imports nothing from the package, so every other module may use it. Developers with
their own build dir set $SATMD_BUILD (relative to the repository root), $SATMD_RIG_EMU
or $SATMD_CTRL.
"""

from __future__ import annotations

import os
import subprocess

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


def satmd_ctrl_path() -> str:
    return os.environ.get("SATMD_CTRL", os.path.join(build_dir(), "bin", "satmd-ctrl"))


def logger_path() -> str:
    return os.path.join(build_dir(), "bin", "satmd-logger")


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
