"""make bench: the executor table of docs/studies.md, one 40-point study grid (GRID) through
run_study on serial, local, dask (an embedded LocalCluster) and an external `dask scheduler`
+ `dask worker`s on 127.0.0.1: the wall time of each, cluster start included, and whether its
indices equal serial's. The table alone (a few minutes; compare on an idle machine):

    python -m satmd_tools.bench.bench_executors
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

from . import Figure, free_port

WORKERS = 2
GRID = {"study": {"name": "executor table", "model": "fw-davbg", "kind": "grid"},
        "set": {"excitation.duration_s": 200},
        "grid": {"tmd.beta": {"list": [0.83, 0.86, 0.89, 0.92]},
                 "controller.w_per_s": {"list": [0, 5, 10, 15, 20, 30, 40, 60, 80, 115]}}}
COMPARED = ["key", "I1", "I2", "r_peak", "x_rms_m", "x_peak_m", "a_rms_mps2"]


class ExternalCluster:
    """`dask scheduler` + WORKERS `dask worker` processes on 127.0.0.1, no dashboards."""

    def __init__(self, workers: int = WORKERS):
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        dask = os.path.join(os.path.dirname(sys.executable), "dask")
        from ..study.executors import _worker_env   # the package first on PYTHONPATH
        env = dict(os.environ, **_worker_env())
        quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                     start_new_session=True)
        self.procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port",
                                        str(self.port), "--no-dashboard"], **quiet)]
        for i in range(workers):
            self.procs.append(subprocess.Popen(
                [dask, "worker", self.address, "--host", "127.0.0.1", "--nworkers", "1",
                 "--nthreads", "1", "--no-dashboard", "--name", f"w{i}"], **quiet))
        from distributed import Client
        with Client(self.address, timeout=60) as c:
            c.wait_for_workers(workers, timeout=120)

    def close(self):
        for p in self.procs[::-1]:
            p.terminate()
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def executor_table(workers: int = WORKERS):
    """[(name, wall_s, identical to serial)] for the 40-point grid."""
    from ..study import load, run_study
    spec = load(GRID)
    rows, ref = [], None
    for name in ("serial", "local", "dask", "external"):
        with tempfile.TemporaryDirectory(prefix="satmd-bench-ex-") as tmp:
            t0 = time.perf_counter()
            cluster = ExternalCluster(workers) if name == "external" else None
            try:
                df = run_study(spec, "dask" if cluster else name, out=tmp,
                               workers=None if name == "serial" or cluster else workers,
                               scheduler=cluster.address if cluster else None,
                               progress=False)
            finally:
                if cluster:
                    cluster.close()
            wall = time.perf_counter() - t0
        table = df[COMPARED].reset_index(drop=True)
        ref = table if ref is None else ref
        rows.append((name, wall, bool(table.equals(ref))))
    return rows


def bench_executor_table():
    rows = executor_table()
    local = next(w for n, w, _ in rows if n == "local")
    for name, wall, same in rows:
        yield Figure(f"40-point grid, {name}", wall, "s",
                     f"x{wall / local:.2f} of local; indices {'identical' if same else 'DIFFER'}")


if __name__ == "__main__":
    for f in bench_executor_table():
        print(f.line())
