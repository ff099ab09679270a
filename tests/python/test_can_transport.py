"""The CAN transports on a host without CAN in its kernel (the VM tests are tests/can).

* --transport can-inproc: the in-process firmware fed through the codec sees quantised
  values only, and the indices barely move (the wire's resolution is finer than the ADC's);
* what CAN cannot carry is refused before the run with a clear message;
* no CAN in the kernel / no such interface is a one-line error, not a crash.
"""

import csv
import json
import os
import struct
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
BUILD = os.environ.get("SATMD_BUILD", os.path.join(ROOT, "build"))
EMU = os.path.join(BUILD, "bin", "rig-emu")
CTRL = os.path.join(BUILD, "bin", "satmd-ctrl")

from satmd_tools.analysis import frm  # noqa: E402


def need(exe):
    if not os.access(exe, os.X_OK):
        pytest.fail(f"{exe} not built (make build)")


def run(*args, timeout=120):
    return subprocess.run(list(args), capture_output=True, text=True, timeout=timeout)


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def indices(prefix):
    d = np.load(prefix + ".npy")
    with open(prefix + ".json") as f:
        j = json.load(f)
    a = frm.analyse(d[:, 1], d[:, 2], j["analysis_rate_hz"], j["k_Npm"], j["f_primary_hz"])
    return d, a.indices.I1, a.indices.I2


def test_can_inproc_quantises_and_keeps_the_indices(tmp_path):
    need(EMU)
    sets = ["--set", "excitation.duration_s=60"]
    for name, transport in (("plain", "inproc"), ("can", "can-inproc")):
        p = run(EMU, "run", "--model", "fw-davbg", *sets, "--transport", transport, "--quiet",
                "--out", str(tmp_path / name), *(["--can-log", str(tmp_path / "can.csv")] if name == "can" else []))
        assert p.returncode == 0, p.stderr
    d0, i1_0, i2_0 = indices(str(tmp_path / "plain"))
    d1, i1_1, i2_1 = indices(str(tmp_path / "can"))
    print(f"\ncan-inproc vs inproc (fw-davbg, 60 s): I1 {i1_1:.4f} vs {i1_0:.4f}, I2 {i2_1:.4f} vs {i2_0:.4f}; "
          f"{int((d0[:, 7] != d1[:, 7]).sum())} of {len(d0)} rows with another command")
    assert abs(i1_1 / i1_0 - 1) < 0.01 and abs(i2_1 / i2_0 - 1) < 0.01
    with open(tmp_path / "can.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 60 * 500
    for r in rows[::997]:
        # every logged value is on its signal's grid (DBC scales: 1e-4, 1e-8, 1e-3, 1e-4 and 1e-3 V)
        for k, step in (("accel_primary_mps2", 1e-4), ("lvdt_rel_m", 1e-8), ("accel_shaker_mps2", 1e-3),
                        ("force_N", 1e-4), ("cmd_V", 1e-3)):
            v = float(r[k])
            assert f32(round(v / step) / (1 / step)) == f32(v), (k, v)


def test_ideal_sensing_models_are_refused(tmp_path):
    need(EMU)
    p = run(EMU, "run", "--model", "ref-op", "--transport", "can-inproc", "--out", str(tmp_path / "x"))
    assert p.returncode == 2
    assert "controller.sense=accel" in p.stderr and "ref-op" in p.stderr
    assert p.stderr.startswith("rig-emu: error:") and p.stderr.count("\n") == 1


def test_missing_can_is_a_clear_error(tmp_path):
    need(EMU)
    need(CTRL)
    p = run(CTRL, "--can", "satmdnone0", "--mode", "lockstep")
    assert p.returncode == 1
    assert p.stderr.startswith("satmd-ctrl: error:")
    assert "CAN" in p.stderr or "satmdnone0" in p.stderr
    p = run(EMU, "run", "--model", "fw-davbg", "--can", "satmdnone0", "--out", str(tmp_path / "x"))
    assert p.returncode == 1
    assert p.stderr.startswith("rig-emu: error:") and ("CAN" in p.stderr or "satmdnone0" in p.stderr)
    # a bad option value names the option and its range
    p = run(EMU, "run", "--model", "fw-davbg", "--can", "vcan0", "--can-timeout", "-1", "--out", str(tmp_path / "x"))
    assert p.returncode == 2 and "--can-timeout" in p.stderr
