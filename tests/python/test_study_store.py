"""Study results: Parquet parts written as runs finish, a killed study resumed to the same
table without running a point twice, the CSV export, executors giving the same table, the
progress display and `./satmd study` end to end. Short sweeps (20 s) keep it quick."""

import io
import os
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd

from conftest import ROOT, run_satmd
from satmd_tools.study import run_study, store
from satmd_tools.study import spec as S
from satmd_tools.study.progress import Progress

TIMING = ["wall_s", "total_wall_s"]

GRID = '''[study]
name = "resume grid"
model = "fw-davbg"
kind = "grid"
[set]
"excitation.duration_s" = 20
[grid]
"tmd.beta" = { linspace = [0.84, 0.9, 4] }
"controller.w_per_s" = [0, 15, 60]
'''

# A child that runs the study serially, one part per row, logs every evaluation it
# completes, and SIGKILLs itself once KILL rows are on disk (KILL 0: never).
CHILD = textwrap.dedent('''
    import os, signal, sys
    sys.path.insert(0, os.path.join(sys.argv[1], "tools"))
    from satmd_tools.study import evaluate, run_study, store
    study, out, kill, log = sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5]

    def counted(model, params):
        d = evaluate.local_evaluate_point(model, params)
        with open(log, "a") as fh:
            fh.write("1\\n")
        return d

    def on_flush(self, path):
        if kill and len(self.part_files()) >= kill:
            os.kill(os.getpid(), signal.SIGKILL)

    store.Store.on_flush = on_flush
    df = run_study(study, "serial", out, batch=1, evaluate=counted, progress=False)
    print(df.attrs["n_evaluated"], df.attrs["n_skipped"])
''')


def _child(tmp_path, out, kill, run=0):
    study = tmp_path / "grid.toml"
    study.write_text(GRID)
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    log = tmp_path / f"{os.path.basename(out)}-{run}.log"
    p = subprocess.run([sys.executable, str(script), ROOT, str(study), str(out), str(kill),
                        str(log)], capture_output=True, text=True, timeout=120)
    n_logged = len(log.read_text().split()) if log.exists() else 0
    return p, n_logged


def _same(a: pd.DataFrame, b: pd.DataFrame):
    pd.testing.assert_frame_equal(a.drop(columns=TIMING), b.drop(columns=TIMING))


def test_killed_study_resumes_to_the_same_table(rig_emu, tmp_path):
    n_points = 12
    full, n_full = _child(tmp_path, tmp_path / "full", kill=0)
    assert full.returncode == 0, full.stderr
    assert full.stdout.split() == [str(n_points), "0"] and n_full == n_points

    killed, n_first = _child(tmp_path, tmp_path / "resumed", kill=5)
    assert killed.returncode == -9                     # SIGKILL, half-way
    parts = sorted(os.listdir(tmp_path / "resumed" / "parts"))
    assert len(parts) == 5 and n_first == 5            # five rows stored, five runs done
    assert not (tmp_path / "resumed" / "results.parquet").exists()

    again, n_second = _child(tmp_path, tmp_path / "resumed", kill=0, run=1)
    assert again.returncode == 0, again.stderr
    assert again.stdout.split() == [str(n_points - 5), "5"]
    assert n_first + n_second == n_points              # no point ran twice
    st = store.Store(str(tmp_path / "resumed"))
    assert len(st.stored()) == n_points == st.stored()["key"].nunique()
    a = pd.read_parquet(tmp_path / "full" / "results.parquet")
    b = pd.read_parquet(tmp_path / "resumed" / "results.parquet")
    _same(a, b)
    assert list(a["point"]) == list(range(n_points))


def test_csv_equals_parquet_and_executors_agree(rig_emu, tmp_path):
    spec = S.parse_text(GRID.replace("4] }", "2] }").replace("0, 15, 60", "0, 60"), "g.toml")
    serial = run_study(spec, "serial", tmp_path / "serial", csv=True, progress=False)
    local = run_study(spec, "local", tmp_path / "local", workers=2, progress=False)
    assert len(serial) == 4 and serial["error"].isna().all()
    _same(serial, local)                               # the process pool, the same table
    csv = store.read_csv(serial.attrs["paths"]["csv"])
    pq = pd.read_parquet(serial.attrs["paths"]["parquet"])
    assert list(csv.columns) == list(pq.columns)
    for c in pq.columns:
        if pd.api.types.is_numeric_dtype(pq[c]) and pq[c].notna().any():
            assert np.array_equal(csv[c].to_numpy(float), pq[c].to_numpy(float),
                                  equal_nan=True), c  # all 17 digits
        else:
            assert csv[c].fillna("").astype(str).tolist() == \
                pq[c].fillna("").astype(str).tolist(), c
    row = pq.iloc[0]
    for col in ("key", "model", "seed", "tmd.beta", "damper.f_max", "I1", "I2", "x_rms_m",
                "version", "git_commit", "wall_s"):
        assert col in pq.columns
    assert row["model"] == "fw-davbg" and row["version"] == "0.1.0" and 2 < row["I1"] < 20


def test_a_larger_grid_reuses_the_rows_of_a_smaller_one(rig_emu, tmp_path):
    small = S.parse_text(GRID.replace("{ linspace = [0.84, 0.9, 4] }", "[0.86]")
                         .replace("0, 15, 60", "0"), "s.toml")
    big = S.parse_text(GRID.replace("{ linspace = [0.84, 0.9, 4] }", "[0.86, 0.88]")
                       .replace("0, 15, 60", "0"), "b.toml")
    run_study(small, "serial", tmp_path, progress=False)
    df = run_study(big, "serial", tmp_path, progress=False)
    assert (df.attrs["n_skipped"], df.attrs["n_evaluated"]) == (1, 1)


def test_progress_lines():
    out = io.StringIO()
    p = Progress(20, "g", stream=out, tty=False, every=5)
    p.skip(5)
    for _ in range(15):
        p.step(best="I1 3.1")
    p.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 3 and lines[-1].startswith("g: 20/20 (100 %), 5 stored")
    assert "runs/s" in lines[0] and "ETA" in lines[0] and "best I1 3.1" in lines[0]
    tty = io.StringIO()
    p = Progress(4, "g", stream=tty, tty=True)
    p.step()
    p.close()
    text = tty.getvalue()
    assert text.startswith("\r\x1b[K[") and "#" in text and "ETA" in text and text.endswith("\n")


def test_cli_study_end_to_end(rig_emu, tmp_path):
    study = tmp_path / "cli.toml"
    study.write_text(GRID.replace("{ linspace = [0.84, 0.9, 4] }", "[0.86, 0.9]")
                     .replace("0, 15, 60", "15"))
    p = run_satmd("study", str(study), "--out", str(tmp_path / "o"), "--executor", "local",
                  "--workers", "2", "--csv")
    assert p.returncode == 0, p.stderr
    assert "best (I1): tmd.beta=" in p.stdout and "wrote " in p.stdout
    assert "resume grid: 2/2 (100 %)" in p.stderr       # progress: plain lines, not a tty
    assert (tmp_path / "o" / "results.csv").exists()
    bad = tmp_path / "bad.toml"
    bad.write_text(GRID.replace('"tmd.beta"', '"tmd.bta"'))
    p = run_satmd("study", str(bad))
    assert p.returncode == 2
    assert p.stderr.startswith(f"satmd: error: {bad}:8: [grid] \"tmd.bta\"")
    p = run_satmd("study", str(study), "--out", str(tmp_path / "o"), "--report", "--quiet")
    assert p.returncode == 0 and "2 from the store" in p.stdout


def test_a_failed_run_is_a_row_and_is_retried_on_the_rerun(rig_emu, tmp_path):
    from satmd_tools.study.evaluate import local_evaluate_point
    spec = S.parse_text(GRID.replace("{ linspace = [0.84, 0.9, 4] }", "[0.86, 0.9]")
                        .replace("0, 15, 60", "0"), "f.toml")

    def flaky(model, params):
        if params["tmd.beta"] == 0.9:
            raise OSError("no space left on device")
        return local_evaluate_point(model, params)
    first = run_study(spec, "serial", tmp_path, evaluate=flaky, progress=False)
    assert first["error"].tolist()[0] is None and "no space" in first["error"].tolist()[1]
    assert np.isnan(first["I1"][1])
    again = run_study(spec, "serial", tmp_path, progress=False)
    assert (again.attrs["n_skipped"], again.attrs["n_evaluated"]) == (1, 1)
    assert again["error"].isna().all() and again["I1"][0] == first["I1"][0]
