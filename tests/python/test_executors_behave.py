"""Executors that behave: a script piped to `python -` (or without an `if __name__` guard)
works on every executor; Ctrl-C prints one line saying what is stored and a rerun resumes;
a separately started `dask scheduler` with two `dask worker` processes on 127.0.0.1 runs a
study through `./satmd study --scheduler` to the same table as the local pool.
Sweeps are 20 s (about 0.1-0.3 s each)."""

import os
import signal
import socket
import subprocess
import sys
import time

import pandas as pd
import pytest

from satmd_tools.study import executors

from conftest import ROOT, SATMD, run_satmd

TOOLS = os.path.join(ROOT, "tools")
BIN = os.path.dirname(sys.executable)
INDEX_COLUMNS = ["point", "key", "tmd.beta", "I1", "I2", "r_peak", "x_rms_m", "a_rms_mps2"]

SCRIPT = """
from satmd_tools import api
df = api.study({{"study": {{"name": "stdin", "model": "ref-op", "kind": "grid"}},
                "set": {{"excitation.duration_s": 20}},
                "grid": {{"tmd.beta": {{"list": [0.9, 0.95, 1.0]}}}}}},
               executor="{ex}", workers=2, out="{out}", progress=False)
print("rows", len(df), *df["I1"].round(6).tolist())
"""


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = TOOLS
    return env


def test_default_executor_is_the_local_pool_on_one_machine():
    assert executors.default_kind() == "local"
    assert executors.default_kind("tcp://127.0.0.1:8786") == "dask"
    with executors.make_executor(workers=1) as ex:
        assert ex.kind == "local"


@pytest.mark.parametrize("ex", ["local", "dask", "serial"])
def test_script_on_stdin_without_guard_works(rig_emu, tmp_path, ex):
    p = subprocess.run([sys.executable, "-"], input=SCRIPT.format(ex=ex, out=tmp_path / "o"),
                       capture_output=True, text=True, timeout=300, cwd=str(tmp_path),
                       env=_env())
    assert p.returncode == 0, p.stderr[-2000:]
    out = p.stdout.split()
    assert out[:2] == ["rows", "3"], p.stdout
    assert float(out[3]) < float(out[2])  # beta 0.95 beats 0.9 for ref-op
    assert len(p.stderr.splitlines()) <= 2, p.stderr[-2000:]  # no page of tracebacks


GRID = """
[study]
name = "ctrl-c"
model = "ref-op"
kind = "grid"
batch = 2
[set]
"excitation.duration_s" = {dur}
[grid]
"tmd.beta" = {{ linspace = [0.85, 1.0, {n}] }}
"""


@pytest.mark.parametrize("ex", ["local", "dask"])
def test_ctrl_c_prints_one_line_and_resumes(rig_emu, tmp_path, ex):
    f = tmp_path / "s.toml"
    # 24 points of 200 s, run 2 at a time (one Parquet part per pair: 12 parts, ~3 s of CPU
    # in all, interrupted and resumed). The Ctrl-C goes out once 2 parts are stored, polled
    # every 50 ms: 4-6 rows were stored when it landed on a loaded machine (load 11), so 9+
    # pairs are still to run. (48 and 96 points took 2x and 4x the CPU for the same
    # assertions; 40 points of 40 s once ran 36 of 40 to the end before the Ctrl-C arrived:
    # exit 0.)
    n_points = 24
    f.write_text(GRID.format(dur=200, n=n_points))
    out = tmp_path / "out"
    p = subprocess.Popen([SATMD, "study", str(f), "--out", str(out), "--executor", ex,
                          "--workers", "2", "--quiet"], cwd=ROOT, env=_env(),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    parts = out / "parts"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120 and len(list(parts.glob("part-*.parquet"))) < 2:
        time.sleep(0.05)
    assert p.poll() is None, "the study ended before it could be interrupted"
    os.killpg(p.pid, signal.SIGINT)  # what the terminal does: the whole process group
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, stderr[-3000:]
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, stderr[-3000:]
    assert lines[0].startswith("satmd study: interrupted: ") and "rerun to resume" in lines[0]
    n = int(lines[0].split("interrupted: ")[1].split()[0])
    assert 2 <= n < n_points
    stored = sum(len(pd.read_parquet(x)) for x in parts.glob("part-*.parquet"))
    assert stored == n
    # the rerun runs only the rest
    r = run_satmd("study", str(f), "--out", str(out), "--executor", "local", "--quiet")
    assert r.returncode == 0, r.stderr
    assert f"{n} from the store" in r.stdout


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture()
def external_cluster(tmp_path):
    """`dask scheduler` and two `dask worker` processes on 127.0.0.1 (no dashboards). Each
    worker without a nanny: the worker is the `dask worker` process itself, not a second
    process it spawns (two fewer Pythons importing distributed, ~0.7 s of CPU each)."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    dask = os.path.join(BIN, "dask")
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], env=_env(), cwd=str(tmp_path),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)]
    for i in range(2):
        procs.append(subprocess.Popen(
            [dask, "worker", addr, "--host", "127.0.0.1", "--nworkers", "1", "--nthreads",
             "1", "--no-dashboard", "--no-nanny", "--name", f"w{i}"], env=_env(), cwd=str(tmp_path),
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
    from distributed import Client
    try:
        c = Client(addr, timeout=60)
        c.wait_for_workers(2, timeout=120)
        assert len(c.scheduler_info()["workers"]) == 2
        c.close()
        yield addr
    finally:
        # Client.shutdown(): the scheduler closes its workers, then itself, and all three
        # exit in ~1 s. A SIGTERM to the three at once raced the workers' goodbye against
        # the scheduler's exit: one or two processes sometimes sat out the 20 s wait below
        # (a 40 s teardown in make test-unit).
        try:
            with Client(addr, timeout=10) as c:
                c.shutdown()
        except Exception:
            pass
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_study_through_external_scheduler_equals_local(rig_emu, tmp_path, external_cluster):
    f = tmp_path / "g.toml"
    f.write_text(GRID.format(dur=20, n=8).replace('"ctrl-c"', '"external"'))
    ext = run_satmd("study", str(f), "--out", str(tmp_path / "ext"), "--scheduler",
                    external_cluster, "--quiet")
    assert ext.returncode == 0, ext.stderr
    loc = run_satmd("study", str(f), "--out", str(tmp_path / "loc"), "--executor", "local",
                    "--quiet")
    assert loc.returncode == 0, loc.stderr
    a = pd.read_parquet(tmp_path / "ext" / "results.parquet")
    b = pd.read_parquet(tmp_path / "loc" / "results.parquet")
    assert len(a) == len(b) == 8
    pd.testing.assert_frame_equal(a[INDEX_COLUMNS], b[INDEX_COLUMNS])  # bit for bit
