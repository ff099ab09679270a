"""The dashboard's bridge without a loop: its numpy Welch estimate equals scipy's (the bridge
runs in the VM's guest, which has no scipy), and its batched plot samples are the run's
every PLOT_HZ-th sample with the ON share of the last 0.5 s."""

import types

import numpy as np
import pytest

from satmd_tools.live import dash_bridge
from satmd_tools.analysis import frm


@pytest.mark.parametrize("nseg", [256, 1000, 4096])
def test_csd_equals_scipy(nseg):
    signal = pytest.importorskip("scipy.signal")
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=9000), rng.normal(size=9000)
    f, pxx, pyy, p = frm.welch_densities(x, y, 2000.0, nseg)  # what the bridge's spectrum uses
    f2, p2 = signal.csd(x, y, fs=2000.0, nperseg=nseg)
    assert np.allclose(f, f2) and np.allclose(p, p2, rtol=1e-9, atol=1e-15)
    assert np.allclose(pxx.real, signal.welch(x, fs=2000.0, nperseg=nseg)[1], rtol=1e-9)
    assert np.allclose(pyy.real, signal.welch(y, fs=2000.0, nperseg=nseg)[1], rtol=1e-9)


def test_batched_plot_samples_and_on_share():
    out = []
    tel = dash_bridge.Telemetry(lambda **ev: out.append(ev), span_s=100.0)
    rate, n = 2000.0, 4
    cmd_all = []
    for k in range(1000):  # 2 s of 4-sample frames, drained every 25 frames
        i0 = k * n
        t = [(i0 + j) / rate for j in range(n)]
        cmd = [10.0 if (i0 + j) % 3 == 0 else 0.0 for j in range(n)]
        cmd_all += cmd
        m = types.SimpleNamespace(n=n, first_index=i0, analysis_rate_hz=rate, t_s=t,
                                  x_m=[1e-6 * v for v in range(i0, i0 + n)], xd_mps=t,
                                  cmd_V=cmd, f_exc_hz=[24.0] * n, force_N=[1.0] * n)
        tel.truth(m)
        if k % 25 == 24:
            tel.flush()
    ts = [v for ev in out if ev["ev"] == "samples" for v in ev["t"]]
    shares = [v for ev in out if ev["ev"] == "samples" for v in ev["on_pct"]]
    acc = [v for ev in out if ev["ev"] == "samples" for v in ev["a_mps2"]]
    assert np.allclose(ts, np.arange(0, 4000, 8) / rate)  # every 8th sample: 250 Hz
    assert np.allclose(acc[1:], 1.0)  # d(t)/dt
    on = np.array(cmd_all) > 5
    i = 3000  # a sample 1.5 s in: the share over the 0.5 s (1000 samples) up to it
    assert shares[i // 8] == pytest.approx(100 * on[i - 1000:i + 1].mean(), abs=0.01)


def _truth_messages(n_msgs=1600, n=4, rate=2000.0, gap_at=700):
    """Encoded rig_truth messages of a 0.8 s-period signal (one index gap at gap_at)."""
    from satmd_tools.analysis import lcmlog
    lcmlog.load_types()
    from satmd.rig_truth import rig_truth
    out = []
    i0 = 0
    for k in range(n_msgs):
        if k == gap_at:
            i0 += 3 * n  # three frames lost
        m = rig_truth()
        m.utime, m.seq, m.first_index, m.analysis_rate_hz, m.n = 10 ** 15 + k, k, i0, rate, n
        t = [(i0 + j) / rate for j in range(n)]
        m.t_s = t
        m.force_N = [np.sin(7.0 * v) for v in t]
        m.x_m = [1e-5 * np.sin(2 * np.pi * 1.25 * v) * (1 + v) for v in t]
        m.xd_mps = [np.cos(3.0 * v) for v in t]
        m.xa_m = m.xad_mps = m.damper_force_N = [0.0] * n
        m.cmd_V = [10.0 if (i0 + j) % 5 < 2 else 0.0 for j in range(n)]
        m.f_exc_hz = [24.0] * n
        m.crc32 = 0
        out.append(m.encode())
        i0 += n
    return out, rig_truth


def _run(feed, raws, rig_truth):
    out = []
    tel = dash_bridge.Telemetry(lambda **ev: out.append(ev), span_s=0.25)
    tel.fingerprint, tel.decode_one = rig_truth._get_packed_fingerprint(), rig_truth.decode
    for k, data in enumerate(raws):
        feed(tel, data)
        if k % 25 == 24:
            tel.flush()
        if k == 1000:  # a change mid-batch ends the span there
            tel.changed_to({"key": "w_per_s", "old": 115.0, "new": 15.0, "sender": 1,
                            "request_id": 7, "step": 0, "source": "set"})
    tel.flush()
    return out


def test_raw_truth_batches_give_what_message_by_message_decoding_gives():
    """The bridge keeps rig_truth's bytes and decodes them per 50 ms flush (one struct.unpack
    per message, the plot samples in one pass): the spans
    (cut after the same messages, gaps counted), the spectrum and the plot samples equal
    those of the generated decoder called per message, as before."""
    raws, rig_truth = _truth_messages()
    # a message that is not a rig_truth (wrong fingerprint) amid them: dropped, the rest kept
    bad = b"\0" * 8 + raws[5][8:]

    def feed(tel, d):
        if d is raws[300]:
            tel.truth_raw(bad)
        tel.truth_raw(d)
    got = _run(feed, raws, rig_truth)
    ref = _run(lambda tel, d: tel.truth(rig_truth.decode(d)), raws, rig_truth)
    assert [e["ev"] for e in got] == [e["ev"] for e in ref]
    spans = [e for e in got if e["ev"] == "span"]
    assert len(spans) >= 12 and spans[-1]["gaps"] == 1
    for a, b in zip(got, ref):
        assert a.keys() == b.keys()
        for k in a:
            if isinstance(a[k], list) and all(isinstance(v, (int, float)) for v in a[k]):
                assert np.allclose(a[k], b[k], rtol=1e-12, atol=0), (a["ev"], k)
            elif isinstance(a[k], float):
                assert a[k] == pytest.approx(b[k], rel=1e-12, abs=1e-300), (a["ev"], k)
            else:
                assert a[k] == b[k], (a["ev"], k)


def test_raw_truth_costs_less_than_decoding_each_message():
    """Generous bound (the figure is in the printout): keeping the bytes and decoding them per
    flush costs less than the generated decoder per message (measured x1.7 less in all, the
    rest of the work per flush being the same for both)."""
    import time
    raws, rig_truth = _truth_messages(n_msgs=2000, gap_at=-1)
    best = {}
    # this thread's CPU time (not the process's: the test process has threads of its own,
    # pytest-xdist's and those earlier tests left, and a make test run measured 59 against
    # 62 ms with process_time, 0.95 where it is ~0.6 alone)
    for name, feed in (("raw", lambda tel, d: tel.truth_raw(d)),
                       ("decoded", lambda tel, d: tel.truth(rig_truth.decode(d)))):
        ts = []
        for _ in range(5):
            t0 = time.thread_time()
            _run(feed, raws, rig_truth)
            ts.append(time.thread_time() - t0)
        best[name] = min(ts)
    print(f"\ndash_bridge: 2000 rig_truth messages (4 s of a 500 Hz loop): {1e3 * best['raw']:.1f} ms "
          f"as raw batches, {1e3 * best['decoded']:.1f} ms decoded one by one")
    # less, not x1.7 less: beside make test's other lanes it measured 48 against 60 ms
    # (0.81) even in this thread's CPU time; the figure is in the printout (pytest -s)
    assert best["raw"] < best["decoded"], best
