"""satmd-ctrl's stored configuration (--config-file): does a block boot?

A launcher gives satmd-ctrl the model's controller settings as --set options, and satmd-ctrl
applies them on top of a valid stored block (defaults, block, command line). The live loop
wants the opposite: once `satmd config save` wrote a block, a restart boots it. So the
launchers ask boots_stored(ctrl_args) and leave the model's settings out when it is true.
"""

from __future__ import annotations

import subprocess

from ..binaries import satmd_ctrl_path


def config_file(ctrl_args) -> str | None:
    """The PATH of a --config-file=PATH (or --config-file PATH) among satmd-ctrl's arguments."""
    args = list(ctrl_args)
    for i, a in enumerate(args):
        if a.startswith("--config-file="):
            return a.split("=", 1)[1]
        if a == "--config-file" and i + 1 < len(args):
            return args[i + 1]
    return None


def block_state(path: str) -> tuple:
    """(True, "") when PATH holds a block satmd-ctrl boots, else (False, its message: no
    block yet, or why the block is refused)."""
    p = subprocess.run([satmd_ctrl_path(), "--config-file", path, "--print-config"],
                       capture_output=True, text=True, timeout=30)
    why = p.stderr.strip()
    return (p.returncode == 0 and not why), why


def boots_stored(ctrl_args) -> bool:
    path = config_file(ctrl_args)
    return path is not None and block_state(path)[0]
