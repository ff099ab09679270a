"""The configuration over CAN with the real command line, on the host: the VM's guest steps
(tests/can/vcan_config.py: every entry set and read back, refusals with their reasons,
reinit, wrong and right sender, save -> controller restart -> the same configuration, a
corrupted block -> the defaults and its status, writes off, `./satmd config --can` runs)
against satmd-ctrl --can replay:IN,OUT over named pipes (the tool's `--can pipe:IN,OUT`),
checked by the same vcan_config.check() the VM run is held to. Only the transport differs
from the VM: no SocketCAN, no OP_PARAM (a replayed bus without samples has no steps)."""

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tests", "can"))
import vcan_config  # noqa: E402

BUILD = os.environ.get("SATMD_BUILD", os.path.join(ROOT, "build"))
CTRL = os.path.join(BUILD, "bin", "satmd-ctrl")


def test_guest_steps_over_pipes(tmp_path):
    if not os.path.exists(CTRL):
        pytest.fail(f"not built: {CTRL} (make build)")
    out = tmp_path / "res.json"
    env = dict(os.environ, SATMD_CAN_STATE=str(tmp_path / "counters.json"), TMPDIR=str(tmp_path))
    p = subprocess.run([sys.executable, os.path.join(ROOT, "tests", "can", "vcan_config.py"),
                        "--ctrl", CTRL, "--satmd", os.path.join(ROOT, "satmd"),
                        "--dir", str(tmp_path / "cfg"), "--out", str(out),
                        "--iface", f"pipe:{tmp_path / 'in'},{tmp_path / 'out'}"],
                       capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 0, p.stderr[-3000:]
    res = json.loads(out.read_text())
    vcan_config.check(res)
    assert len(res["get_all"]) == len(res["plan"]) > 40
