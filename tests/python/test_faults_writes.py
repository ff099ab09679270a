"""Every writer on a full disk: the write error is an error (exit status 1, the file named),
never a truncated file and exit 0. The disk is /dev/full, or a 64 KiB tmpfs mounted in a
private mount namespace (unshare -m; needs root)."""

import os
import shutil
import subprocess

import pytest

from conftest import ROOT
from satmd_tools.bus import lcm_netns, lcm_run
from satmd_tools.analysis import lcmlog, rundata
import log_writer

SHORT = ["--set", "excitation.duration_s=5"]
LOGGER = os.path.join(os.path.dirname(lcm_run.satmd_ctrl_path()), "satmd-logger")


def _tmpfs_cmd(d, argv):
    """argv run with a 64 KiB tmpfs on d (a private mount namespace)."""
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        pytest.fail("needs root and unshare(1) for a private mount namespace")
    inner = " ".join(f"'{a}'" for a in argv)
    return ["unshare", "-m", "sh", "-c", f"mount -t tmpfs -o size=64k tmpfs '{d}' && {inner}"]


def test_rig_emu_lcm_log_to_a_full_disk(rig_emu, tmp_path):
    # --lcm-log on /dev/full: before, exit 0 and the log silently lost
    p = subprocess.run([rig_emu, "run", "--model", "fw-davbg", *SHORT, "--out",
                        str(tmp_path / "r"), "--lcm-log", "/dev/full", "--quiet"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 1, p.stderr
    assert "--lcm-log /dev/full: write failed: No space left on device" in p.stderr


def test_rig_emu_lcm_log_on_a_filling_tmpfs(rig_emu, tmp_path):
    # the log fills a 64 KiB file system part way through the run
    d = tmp_path / "full"
    d.mkdir()
    p = subprocess.run(_tmpfs_cmd(d, [rig_emu, "run", "--model", "fw-davbg", *SHORT, "--out",
                                      str(tmp_path / "r"), "--lcm-log", f"{d}/r.lcm",
                                      "--quiet"]),
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 1, p.stderr
    assert f"--lcm-log {d}/r.lcm: write failed: No space left on device" in p.stderr


def test_rig_emu_npy_on_a_full_tmpfs(rig_emu, tmp_path):
    d = tmp_path / "full"
    d.mkdir()
    p = subprocess.run(_tmpfs_cmd(d, [rig_emu, "run", "--model", "fw-davbg", *SHORT, "--out",
                                      f"{d}/r", "--quiet"]),
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 1, p.stderr
    assert f"cannot write {d}/r.npy: No space left on device" in p.stderr


def test_rig_emu_can_log_to_a_full_disk(rig_emu, tmp_path):
    p = subprocess.run([rig_emu, "run", "--model", "fw-davbg", *SHORT, "--transport",
                        "can-inproc", "--out", str(tmp_path / "r"), "--can-log", "/dev/full",
                        "--quiet"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1, p.stderr
    assert "--can-log /dev/full: write failed: No space left on device" in p.stderr


def test_satmd_logger_to_a_full_disk(tmp_path):
    # satmd-logger writing to /dev/full while a controller publishes its status
    ok, why = lcm_netns.available()
    if not ok:
        pytest.fail(f"needs a private network namespace: {why}")
    script = (f"'{LOGGER}' /dev/full & L=$!; sleep 0.3; "
              f"'{lcm_run.satmd_ctrl_path()}' --mode lockstep --quiet --duration 0.5 "
              f"--status-hz 200; sleep 0.1; kill -TERM $L; wait $L; echo rc=$?")
    p = lcm_netns.run(["sh", "-c", script], capture_output=True, text=True, timeout=30)
    assert "rc=1" in p.stdout, (p.stdout, p.stderr)
    assert "satmd-logger: error: /dev/full: write failed: No space left on device" in p.stderr


def test_analyze_plot_on_a_full_tmpfs(tmp_path):
    # ./satmd analyze --plot into a full file system: exit 1 naming the plot
    import numpy as np
    n = 40000
    cols = {c: np.zeros(n) for c in lcmlog.TRUTH_COLUMNS}
    t = np.arange(n) / 2000.0
    cols.update(t_s=t, force_N=np.sin(2 * np.pi * (11 * t + 0.3 * t * t)),
                x_m=1e-6 * np.sin(2 * np.pi * (11 * t + 0.3 * t * t)))
    run = rundata.RunData("w", cols, 2000.0, 2e7, 23.0,
                          {"params": {"primary.freq_hz": 23.0}}, "synthetic")
    log = str(tmp_path / "w.lcm")
    log_writer.write_run(log, run)
    d = tmp_path / "full"
    d.mkdir()
    filler = f"dd if=/dev/zero of={d}/fill bs=1k count=64 2>/dev/null; "
    cmd = _tmpfs_cmd(d, [os.path.join(ROOT, "satmd"), "analyze", log, "--plot", f"{d}/x.png"])
    cmd[-1] = cmd[-1].replace("&& ", "&& " + filler, 1)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert "Traceback" not in p.stderr, p.stderr
    assert p.returncode == 1, (p.returncode, p.stderr)
    assert f"cannot write '{d}/x.png': No space left on device" in p.stderr, p.stderr
