"""satmd_tools.study.executors: the embedded Dask cluster, the local process pool and the serial
executor return the same results for the same points; bad options are clear errors.
One Dask cluster (2 workers) for the whole module: starting one costs seconds."""

import math
import time

import pytest

from satmd_tools import api
from satmd_tools.study import executors

POINTS = [("ref-dbg", {"excitation.duration_s": 12.0, "tmd.beta": b})
          for b in (0.90, 0.94, 0.965, 1.0)]
TIMING = ("wall_s", "total_wall_s")


def _strip(d):
    return {k: v for k, v in d.items() if k not in TIMING}


@pytest.fixture(scope="module")
def dask_ex():
    t0 = time.perf_counter()
    ex = executors.make_executor("dask", workers=2)
    print(f"dask LocalCluster start {time.perf_counter() - t0:.2f} s")
    yield ex
    ex.close()


def _run(ex, fn, items):
    out = dict(ex.submit_all(fn, items))
    assert sorted(out) == list(range(len(items)))
    return [out[i] for i in range(len(items))]


def test_dask_local_serial_identical(rig_emu, dask_ex):
    walls = {}
    res = {}
    for name, make in (("dask", lambda: dask_ex),
                       ("local", lambda: executors.make_executor("local", workers=2)),
                       ("serial", lambda: executors.make_executor("serial"))):
        ex = make()
        t0 = time.perf_counter()
        res[name] = [_strip(d) for d in _run(ex, api.evaluate_item, POINTS)]
        walls[name] = time.perf_counter() - t0
        if ex is not dask_ex:
            ex.close()
    print("wall s for 4 points:", {k: round(v, 2) for k, v in walls.items()})
    assert res["dask"] == res["serial"]
    assert res["local"] == res["serial"]
    i1 = [d["I1"] for d in res["serial"]]
    assert len(set(i1)) == 4 and all(1.0 < v < 30.0 for v in i1)  # beta changes I1


def test_dask_is_loopback_without_dashboard(dask_ex):
    info = dask_ex.client.scheduler_info()
    assert info["address"].startswith("tcp://127.0.0.1:")
    assert len(info["workers"]) == 2
    assert all(w.startswith("tcp://127.0.0.1:") for w in info["workers"])
    assert all(v["nthreads"] == 1 for v in info["workers"].values())
    # dashboard_address=None: no Bokeh dashboard; the scheduler's plain HTTP endpoint
    # (health, metrics) stays, on the scheduler's host. Nothing listens beyond loopback:
    import os
    import psutil
    me = psutil.Process(os.getpid())
    procs = [me] + me.children(recursive=True)
    listening = [c.laddr for p in procs for c in p.net_connections("inet")
                 if c.status == psutil.CONN_LISTEN]
    assert listening and all(a.ip == "127.0.0.1" for a in listening), listening
    with pytest.raises(Exception):
        import urllib.request
        port = info["services"].get("dashboard", 8787)
        urllib.request.urlopen(f"http://127.0.0.1:{port}/status", timeout=5)  # 404: no Bokeh


def test_completion_order_and_indices(dask_ex):
    xs = [4.0, 9.0, 16.0, 25.0, 36.0]
    for ex in (dask_ex, executors.make_executor("serial")):
        assert dict(ex.submit_all(math.sqrt, xs)) == {i: math.sqrt(x) for i, x in
                                                      enumerate(xs)}


def test_error_in_fn_is_raised(dask_ex):
    with executors.make_executor("local", workers=1) as ex:
        with pytest.raises(ValueError, match="math domain"):
            list(ex.submit_all(math.sqrt, [1.0, -1.0]))
    with pytest.raises(ValueError, match="math domain"):
        list(dask_ex.submit_all(math.sqrt, [1.0, -1.0]))


def test_connect_to_existing_scheduler(dask_ex):
    addr = dask_ex.client.scheduler.address
    with executors.make_executor("dask", scheduler=addr) as ex:
        assert ex.workers == 2
        assert dict(ex.submit_all(math.sqrt, [9.0])) == {0: 3.0}
    # the embedded cluster is still usable after the second client closed
    assert dict(dask_ex.submit_all(math.sqrt, [4.0])) == {0: 2.0}


@pytest.mark.parametrize("kind,kw,needle", [
    ("threads", {}, "allowed dask, local, serial"),
    ("local", {"workers": 0}, "workers=0"),
    ("local", {"workers": 1.5}, "workers=1.5"),
    ("local", {"scheduler": "tcp://127.0.0.1:8786"}, "needs executor 'dask'"),
    ("dask", {"scheduler": "127.0.0.1:8786"}, "tcp://HOST:PORT"),
])
def test_bad_options(kind, kw, needle):
    with pytest.raises(executors.ExecutorError, match=needle):
        executors.make_executor(kind, **kw)


def test_package_zip_has_the_package(tmp_path):
    import zipfile
    z = executors.package_zip(str(tmp_path / "p.zip"))
    names = zipfile.ZipFile(z).namelist()
    assert "satmd_tools/api.py" in names and "satmd_tools/binaries.py" in names


TINY = {"study": {"name": "tiny", "model": "ref-dbg", "kind": "grid"},
        "set": {"excitation.duration_s": 12},
        "grid": {"tmd.beta": {"list": [0.93, 0.965]}, "damper.f_max": {"list": [100, 130]}}}


def test_study_dask_equals_local(rig_emu, dask_ex, tmp_path):
    t0 = time.perf_counter()
    a = api.study(TINY, executor=dask_ex, out=str(tmp_path / "dask"))
    t1 = time.perf_counter()
    b = api.study(TINY, executor="local", workers=2, out=str(tmp_path / "local"))
    t2 = time.perf_counter()
    print(f"tiny grid: dask {t1 - t0:.2f} s, local {t2 - t1:.2f} s")
    assert len(a) == len(b) == 4
    cols = [c for c in ("tmd.beta", "damper.f_max", "I1", "I2", "r_peak", "x_rms_m",
                        "x_peak_m", "a_rms_mps2", "a_peak_mps2", "sim_s") if c in a.columns]
    assert {"I1", "I2", "tmd.beta", "damper.f_max"} <= set(cols)
    key = ["tmd.beta", "damper.f_max"]
    a = a.sort_values(key).reset_index(drop=True)
    b = b.sort_values(key).reset_index(drop=True)
    assert a[cols].equals(b[cols])
    assert a["I1"].nunique() == 4
