"""Broken and hostile run files given to `./satmd analyze`: never a clean number from a
broken record, never a traceback, memory bounded by the file (each test injects one fault).

The logs are written with log_writer.write_run (a 40 s chirp 11 -> 35 Hz through a 23 Hz
oscillator) and then cut, stripped or edited event by event."""

import json
import resource

import lcm
import numpy as np
import pytest

from conftest import last_json, run_satmd
from test_frm import FN_HZ, M_KG, sdof_sweep

from satmd_tools.analysis import lcmlog, rundata
import log_writer

DUR = 40.0
PARAMS = {"primary.mass": M_KG, "primary.freq_hz": FN_HZ, "excitation.kind": "chirp",
          "excitation.f_start": 11.0, "excitation.f_stop": 35.0, "excitation.duration_s": DUR}


@pytest.fixture(scope="module")
def sweep():
    f, x, k = sdof_sweep(0.05, dur_s=DUR)
    cols = {c: np.zeros(f.size) for c in lcmlog.TRUTH_COLUMNS}
    cols.update(t_s=np.arange(f.size) / 2000.0, force_N=f, x_m=x)
    return rundata.RunData("sdof", cols, 2000.0, k, FN_HZ, {"params": dict(PARAMS)}, "synthetic")


@pytest.fixture(scope="module")
def good_log(sweep, tmp_path_factory):
    log = str(tmp_path_factory.mktemp("logs") / "good.lcm")
    log_writer.write_run(log, sweep)
    return log


def _types():
    return {c.__name__: c for c in lcmlog.load_types().values()}


def _events(log):
    return [(ev.timestamp, ev.channel, ev.data) for ev in lcm.EventLog(log, "r")]


def _write(path, events):
    w = lcm.EventLog(path, "w", overwrite=True)
    for ts, ch, data in events:
        w.write_event(ts, ch, data)
    w.close()
    return path


def _edit(good, path, kind, fn):
    """Copy good to path, passing each decoded message of kind through fn (returns the
    message, a list of messages, or None to drop it)."""
    cls = _types()[kind]
    fp = cls._get_packed_fingerprint()
    out = []
    for ts, ch, data in _events(good):
        if data[:8] != fp:
            out.append((ts, ch, data))
            continue
        r = fn(cls.decode(data))
        for m in (r if isinstance(r, list) else [] if r is None else [r]):
            # a writer's wrong value, not a corruption: sealed with its CRC as rig-emu would
            out.append((ts, ch, log_writer.seal(m) if hasattr(m, "crc32") else m.encode()))
    return _write(path, out)


def _analyze(*args):
    p = run_satmd("analyze", *args, "--plot", "none")
    assert "Traceback" not in p.stderr, p.stderr
    return p


def _refused(p, *parts):
    assert p.returncode == 2, (p.returncode, p.stdout[-300:], p.stderr)
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    for part in parts:
        assert part in p.stderr, p.stderr


# ---- incomplete logs --------------------------------------------------------------

def test_complete_log_analyses(good_log):
    p = _analyze(good_log, "--json")
    assert p.returncode == 0, p.stderr
    assert "incomplete" not in last_json(p.stdout)


def test_log_cut_in_half_is_incomplete(good_log, tmp_path):
    # the file cut in half (a disk full, a copy interrupted)
    cut = tmp_path / "cut.lcm"
    data = open(good_log, "rb").read()
    cut.write_bytes(data[: len(data) // 2])
    _refused(_analyze(str(cut)), "incomplete", "no end record", "of the 40 s sweep",
             "--allow-partial")


def test_logger_killed_no_end_record(good_log, tmp_path):
    # the logger killed before the rig's final run_info
    ev = _events(good_log)
    log = _write(str(tmp_path / "killed.lcm"), ev[:-1])
    _refused(_analyze(log), "incomplete: no end record (the final run_info)")


def test_rig_aborted_at_17_s(sweep, tmp_path):
    # the rig stopped at 17 s of a 40 s sweep (it wrote its final run_info at 17 s)
    n = int(17.0 * 2000)
    cut = rundata.RunData("sdof", {c: v[:n] for c, v in sweep.columns.items()}, 2000.0,
                          sweep.k_Npm, FN_HZ, {"params": dict(PARAMS)}, "synthetic")
    log = str(tmp_path / "aborted.lcm")
    log_writer.write_run(log, cut)
    _refused(_analyze(log), "the samples cover t = 0 .. 16.9995 s of the 40 s sweep 11 -> 35 Hz")
    p = _analyze(log, "--allow-partial", "--json")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    # covered: 11 Hz .. f(17 s - one 8192-sample segment) = 19.3 Hz, r = 0.5 .. 0.84
    assert d["band"][0] == 0.5 and 0.8 < d["band"][1] < 0.86, d["band"]
    assert d["band_requested"] == [0.5, 1.5] and d["incomplete"]
    assert "incomplete run" in p.stderr
    assert d["I1"] < 4.0                # the resonance (r = 1) is not in the covered band


def test_final_counters_disagree_with_the_samples(good_log, tmp_path):
    # the final run_info says the rig reached 60 s, the samples end at 40 s
    def later(m):
        if m.is_final:
            m.sim_s = 60.0
        return m
    log = _edit(good_log, str(tmp_path / "counters.lcm"), "run_info", later)
    _refused(_analyze(log), "the counters say the rig reached t = 60 s, the samples end at "
                            "t = 39.9995 s")


def test_no_start_record(good_log, tmp_path):
    # the logger started after the rig's first run_info and first batches
    cls = _types()["run_info"]
    fp = cls._get_packed_fingerprint()
    ev = _events(good_log)
    first_info = next(i for i, e in enumerate(ev) if e[2][:8] == fp)
    log = _write(str(tmp_path / "late.lcm"), ev[first_info + 1 + 50:])
    _refused(_analyze(log), "no start record", "the samples start at index 200")


# ---- overlapping truth batches ----------------------------------------------------

def test_overlapping_truth_batches_are_refused_not_overwritten(good_log, tmp_path):
    # every 100th batch sent again 2 samples later with other values (overlaps 2 batches)
    def twice(m):
        if m.seq % 100 != 50:
            return m
        o = _types()["rig_truth"].decode(m.encode())
        o.first_index += 2
        o.x_m = [v * 30.0 for v in o.x_m]
        return [m, o]
    log = _edit(good_log, str(tmp_path / "overlap.lcm"), "rig_truth", twice)
    _refused(_analyze(log), "incomplete: 200 truth batches overlap others (800 samples")
    p = _analyze(log, "--allow-partial", "--json")
    assert p.returncode == 0, p.stderr
    good = last_json(_analyze(good_log, "--json").stdout)
    d = last_json(p.stdout)
    assert d["I1"] == good["I1"]          # the first-written batches kept, nothing overwritten


def test_exact_repeats_are_still_dropped_quietly(good_log, tmp_path):
    def twice(m):
        return [m, m] if m.seq % 100 == 50 else m
    log = _edit(good_log, str(tmp_path / "repeat.lcm"), "rig_truth", twice)
    assert lcmlog.load(log).meta["log"]["truth_duplicates_dropped"] == 200
    assert _analyze(log).returncode == 0


# ---- corrupt records and fields ---------------------------------------------------

@pytest.mark.parametrize("field_at, name", [(20, "channel length"), (24, "data length")])
def test_corrupt_record_length_is_skipped_not_a_crash(good_log, tmp_path, field_at, name):
    # one record's channel or data length set to 2^31-1: before, liblcm's reader crashed
    # (SIGSEGV, exit 139)
    import struct
    data = bytearray(open(good_log, "rb").read())
    at = data.find(b"\xed\xa1\xda\x01", len(data) // 2)
    data[at + field_at:at + field_at + 4] = struct.pack(">i", 0x7FFFFFFF)
    log = tmp_path / "len.lcm"
    log.write_bytes(bytes(data))
    _refused(_analyze(str(log)), "incomplete: 1 corrupt records (", "bytes) skipped")
    p = _analyze(str(log), "--allow-partial", "--json")
    assert p.returncode == 0, p.stderr
    assert last_json(p.stdout)["incomplete"]



@pytest.mark.parametrize("value, shown", [("abc", "'abc'"), (None, "None"), (-3.0, "-3.0"),
                                          ("NaN", "'NaN'"), ([23], "[23]")])
def test_primary_freq_hz_wrong_type_or_range(good_log, tmp_path, value, shown):
    # run_info.params_json's primary.freq_hz a string, null, negative, a list
    def bad(m):
        p = json.loads(m.params_json)
        p["primary.freq_hz"] = value
        m.params_json = json.dumps(p)
        return m
    log = _edit(good_log, str(tmp_path / "f.lcm"), "run_info", bad)
    _refused(_analyze(log), f"params['primary.freq_hz'] = {shown}; allowed: a finite number > 0")


def test_params_json_not_an_object_or_nested_too_deep(good_log, tmp_path):
    for text, part in [("[1, 2]", "run_info.params_json = [1, 2]; allowed: a JSON object"),
                       ("[" * 100000 + "]" * 100000, "run_info.params_json is not JSON")]:
        def bad(m, text=text):
            m.params_json = text
            return m
        _refused(_analyze(_edit(good_log, str(tmp_path / "p.lcm"), "run_info", bad)), part)


def test_huge_first_index_is_an_error_not_an_allocation(good_log, tmp_path):
    # one batch claims first_index 2^40: the series would need 8 TB
    def far(m):
        if m.seq == 1234:
            m.first_index = 1 << 40
        return m
    log = _edit(good_log, str(tmp_path / "far.lcm"), "rig_truth", far)
    p = run_satmd("analyze", log, "--plot", "none")
    _refused(p, "rig_truth.first_index spans 1099511627780 samples", "allowed for a")
    # the same in this process: memory stays within the file's size
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(rundata.RunDataError):
        lcmlog.load(log)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000  # kB


def test_negative_first_index_and_nan_samples(good_log, tmp_path):
    def neg(m):
        if m.seq == 10:
            m.first_index = -4
        return m
    _refused(_analyze(_edit(good_log, str(tmp_path / "neg.lcm"), "rig_truth", neg)),
             "rig_truth.first_index (smallest) = -4; allowed: a whole number >= 0")

    def nan(m):
        if m.seq == 10:
            m.x_m = [float("nan")] * m.n
        return m
    _refused(_analyze(_edit(good_log, str(tmp_path / "nan.lcm"), "rig_truth", nan)),
             "rig_truth.x_m = nan at sample 40 (4 such); allowed: finite numbers")


def test_bad_run_info_numbers(good_log, tmp_path):
    def bad(m):
        m.k_Npm = float("inf")
        return m
    _refused(_analyze(_edit(good_log, str(tmp_path / "k.lcm"), "run_info", bad)),
             "run_info: k_Npm = inf; allowed: a finite number > 0")

    def rate(m):
        if m.seq == 7:
            m.analysis_rate_hz = 1e300
        return m
    _refused(_analyze(_edit(good_log, str(tmp_path / "r.lcm"), "rig_truth", rate)),
             "rig_truth.analysis_rate_hz = 1e+300; allowed: a finite number > 0 and <= 1e+09")


def _pair(tmp_path, meta, arr=None):
    prefix = tmp_path / "run"
    if arr is None:
        t = np.arange(40000) / 2000.0
        arr = np.zeros((t.size, 8))
        arr[:, 0] = t
    np.save(str(prefix) + ".npy", arr)
    (tmp_path / "run.json").write_text(json.dumps(meta))
    return str(prefix) + ".npy"


def test_npy_pair_fields_checked(tmp_path):
    base = {"model": "m", "k_Npm": 2e7, "analysis_rate_hz": 2000.0,
            "params": {"primary.freq_hz": 23.0}}
    for change, part in [({"k_Npm": "big"}, "k_Npm = 'big'; allowed: a finite number > 0"),
                         ({"params": {"primary.freq_hz": None}},
                          "params['primary.freq_hz'] = None"),
                         ({"params": "x"}, "params = 'x'; allowed: an object"),
                         ({"warnings": 5}, "warnings = 5; allowed: a list of strings"),
                         ({"analysis_rate_hz": 0}, "analysis_rate_hz = 0; allowed")]:
        npy = _pair(tmp_path, {**base, **change})
        _refused(_analyze(npy), part)


def test_npy_header_claiming_more_than_the_file(tmp_path):
    # a .npy whose header says 10^12 rows: an error, no allocation
    npy = _pair(tmp_path, {"k_Npm": 2e7, "params": {"primary.freq_hz": 23.0}})
    raw = open(npy, "rb").read()
    raw = raw.replace(b"(40000, 8)", b"(999999999999, 8)".ljust(10))
    header_len = int.from_bytes(raw[8:10], "little")
    body = raw[10:10 + header_len]
    body = body.replace(b"(40000, 8), }", b"(999999999999, 8), }")[:header_len].ljust(
        header_len, b" ")
    open(npy, "wb").write(raw[:10] + body[:-1] + b"\n" + raw[10 + header_len:])
    _refused(_analyze(npy), f"cannot read '{npy}'")


def test_plot_path_under_a_file(good_log, tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    p = run_satmd("analyze", good_log, "--plot", str(f / "sub" / "x.png"))
    assert "Traceback" not in p.stderr and p.returncode == 2
    assert p.stderr.strip().splitlines()[-1].endswith(f"'{f}' is not a directory"), p.stderr


def test_a_directory_is_called_a_directory(tmp_path):
    d = tmp_path / "adir.lcm"
    d.mkdir()
    _refused(_analyze(str(d)), "is a directory")
    assert "no such file" not in _analyze(str(d)).stderr
