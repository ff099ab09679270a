"""Where the built programs are, and calling rig-emu: the bottom layer of satmd_tools.

Imports nothing from the package, so every other module may use it. Developers with
their own build dir set $SATMD_BUILD (relative to the repository root), $SATMD_RIG_EMU
or $SATMD_CTRL.
"""

from __future__ import annotations

import math
import numbers
import os
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUN_TIMEOUT_S = 900


class EmuError(RuntimeError):
    """rig-emu refused or failed; `str()` is its one-line message, `status` its exit code."""

    def __init__(self, message: str, status: int = 2):
        super().__init__(message)
        self.status = status


class SetValueError(EmuError, ValueError):
    """A parameter value that cannot be written as `--set KEY=VALUE` text."""


# keys whose value is a file: made absolute, so any worker's directory reads the same file
PATH_KEYS = ("excitation.file",)


def set_text(key, v) -> str:
    """`KEY=VALUE` as rig-emu's --set takes it, the one rule for every caller (./satmd, the
    API, the persistent worker, studies): floats as repr (the shortest text that reads back
    as the same double), integers as integers, strings as they are. Bools, non-finite
    numbers and other types are refused with the key, the value and what is allowed."""
    if not isinstance(key, str) or not key.strip():
        raise SetValueError(f"parameter key {key!r}: expected a rig-emu key such as 'tmd.beta'")
    if isinstance(v, str):
        if key in PATH_KEYS and v:  # a persistent worker or a study worker may sit elsewhere
            v = os.path.abspath(v)
        return f"{key}={v}"
    if isinstance(v, numbers.Integral) and not isinstance(v, bool):
        return f"{key}={int(v)}"
    if isinstance(v, numbers.Real) and not isinstance(v, bool):
        if not math.isfinite(v):
            raise SetValueError(f"--set {key}={v!r}: not a finite number")
        return f"{key}={float(v)!r}"
    raise SetValueError(f"--set {key}={v!r}: a value must be a finite number or a string, "
                        f"not {type(v).__name__}")


def set_args(params) -> list:
    """["KEY=VALUE", ...] of a {key: value} dict (set_text for each)."""
    return [set_text(k, v) for k, v in (params or {}).items()]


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


def stall_probe_path() -> str:
    return os.path.join(build_dir(), "bin", "satmd-stall-probe")


def spool():
    """A file for a child process's stdout or stderr (Popen(stderr=spool())).

    Never give a long-running child a pipe that is read only when it exits: once the
    pipe's 64 KiB are full its next write blocks, and a controller blocked on stderr
    stops answering. A file takes everything; read it with spooled()."""
    return tempfile.TemporaryFile(mode="w+", encoding="utf-8", errors="replace")


def spooled(f) -> str:
    """Everything written to a spool() file so far ("" for None)."""
    if f is None:
        return ""
    f.flush()
    f.seek(0)
    return f.read()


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
