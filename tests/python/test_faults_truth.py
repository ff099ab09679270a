"""Logs that cannot lie (issue 17, row 3): a rig-emu log whose truth samples were changed
by a flipped bit, forged with absurd values (CRC valid), or lost a few records is refused
by `./satmd analyze` with one line naming what, which value and the bound; an old
(wire version 1, no CRC) log still reads, with a warning.

Before the fix (base d5370f9): one bit of an x sample flipped -> exit 0 with I1 changed;
x = 1e30 -> I1 1.35e32; a force of 1e9 N -> I1 0.00056; 1-4 truth records missing -> exit
0, no warning."""

import subprocess

import lcm
import pytest
from conftest import last_json, run_satmd

from satmd_tools.analysis import lcmlog
from satmd_tools.run import runner
import log_writer

DUR = 10


@pytest.fixture(scope="module")
def log(rig_emu, tmp_path_factory):
    d = tmp_path_factory.mktemp("truth")
    subprocess.run([rig_emu, "run", "--model", "fw-davbg", "--set",
                    f"excitation.duration_s={DUR}", "--out", str(d / "r"), "--quiet",
                    "--lcm-log", str(d / "r.lcm")], check=True, timeout=120)
    return str(d / "r.lcm")


def _events(path):
    return [(ev.timestamp, ev.channel, bytes(ev.data)) for ev in lcm.EventLog(path, "r")]


def _write(path, events):
    w = lcm.EventLog(path, "w", overwrite=True)
    for ts, ch, data in events:
        w.write_event(ts, ch, data)
    w.close()
    return str(path)


def _analyze(*args):
    p = run_satmd("analyze", *args, "--json", "--plot", "none")
    assert "Traceback" not in p.stderr, p.stderr
    return p


def _refused(p, *parts):
    assert p.returncode == 2, (p.returncode, p.stdout[-300:], p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    for part in parts:
        assert part in lines[0], lines[0]
    return lines[0]


def _truth_at(events, k):
    """(event index, decoded message) of the k-th rig_truth record."""
    cls = lcmlog.by_name(lcmlog.load_types(), "rig_truth")
    idx = [i for i, e in enumerate(events) if e[1] == "SATMD_TRUTH"]
    return idx[k], cls.decode(events[idx[k]][2])


def test_fresh_log_analyses_to_eval(log):
    a = _analyze(log)
    assert a.returncode == 0, a.stderr
    e = run_satmd("eval", "--model", "fw-davbg", "--set", f"excitation.duration_s={DUR}",
                  "--json")
    ja, je = last_json(a.stdout), last_json(e.stdout)
    assert ja["I1"] == je["I1"] and ja["I2"] == je["I2"], (ja, je)
    assert "wire version 1" not in a.stderr


def test_one_flipped_bit_in_a_truth_sample_is_refused(log, tmp_path):
    ev = _events(log)
    i, m = _truth_at(ev, 4000)
    data = bytearray(ev[i][2])
    # x_m[0]'s exponent: a sample of ~1e-5 m becomes ~1e+5 m... or any other: one bit
    x_at = 8 + 8 + 8 + 8 + 4 + 2 * 8 * m.n
    data[x_at] ^= 0x40
    ev[i] = (ev[i][0], ev[i][1], bytes(data))
    bad = _write(tmp_path / "flip.lcm", ev)
    line = _refused(_analyze(bad), "1 of 5000 rig_truth batches fail their CRC-32",
                    f"seq {m.seq}, samples {m.first_index} .. {m.first_index + 3}",
                    "--allow-partial")
    assert "the log is corrupt" in line
    # --allow-partial: the batch dropped, its 4 samples interpolated, said in a warning
    p = _analyze(bad, "--allow-partial")
    assert p.returncode == 0, p.stderr
    assert "1 truth batches failed their CRC-32" in p.stderr


@pytest.mark.parametrize("col,value,bound", [
    ("x_m", 1e30, "allowed: |x_m| <= 0.05 (10 x sensors.lvdt_table_range_m = 0.005 m)"),
    ("x_m", -1.98, "allowed: |x_m| <= 0.05 (10 x sensors.lvdt_table_range_m = 0.005 m)"),
    ("force_N", 1e9, "allowed: |force_N| <= 161.6 (excitation.amplitude_n = 160 N)"),
    ("cmd_V", 11.0, "allowed: 0 <= cmd_V <= 10 (the amplifier's 0 .. 10 V)"),
])
def test_absurd_value_with_a_valid_crc_is_implausible(log, tmp_path, col, value, bound):
    ev = _events(log)
    i, m = _truth_at(ev, 3000)
    vals = list(getattr(m, col))
    vals[1] = value
    setattr(m, col, vals)
    ev[i] = (ev[i][0], ev[i][1], log_writer.seal(m))  # a writer that wrote it: CRC valid
    bad = _write(tmp_path / "absurd.lcm", ev)
    _refused(_analyze(bad), "implausible: rig_truth." + col, f"at sample {m.first_index + 1}",
             bound)


@pytest.mark.parametrize("drop", [[2500], [2500, 2501, 2502, 2503], [4999]],
                         ids=["one", "four", "last"])
def test_missing_truth_records_are_an_error_unless_allow_partial(log, tmp_path, drop):
    ev = _events(log)
    gone = {_truth_at(ev, k)[0] for k in drop}
    bad = _write(tmp_path / "lossy.lcm", [e for j, e in enumerate(ev) if j not in gone])
    n = 4 * len(drop)
    what = (f"{n} samples missing at the end" if drop == [4999] else
            f"{n} of 20000 samples missing in 1 gaps")
    _refused(_analyze(bad), "incomplete", what, "--allow-partial")
    p = _analyze(bad, "--allow-partial")
    assert p.returncode == 0, p.stderr
    assert "incomplete run" in p.stderr and what in p.stderr


def test_stiffness_disagreeing_with_the_parameters_is_implausible(log, tmp_path):
    cls = lcmlog.by_name(lcmlog.load_types(), "run_info")
    ev = []
    for ts, ch, data in _events(log):
        if ch == "SATMD_RUN":
            m = cls.decode(data)
            m.k_Npm *= 1.01
            data = log_writer.seal(m)
        ev.append((ts, ch, data))
    bad = _write(tmp_path / "k.lcm", ev)
    _refused(_analyze(bad), "implausible: k_Npm = ", "disagrees with the run's parameters",
             "19839878.8 N/m")


def test_corrupt_run_info_is_skipped_and_said(log, tmp_path):
    ev = _events(log)
    i = max(j for j, e in enumerate(ev) if e[1] == "SATMD_RUN")  # the final one
    data = bytearray(ev[i][2])
    data[len(data) // 2] ^= 0x01
    ev[i] = (ev[i][0], ev[i][1], bytes(data))
    _refused(_analyze(_write(tmp_path / "ri.lcm", ev)), "incomplete", "no end record",
             "1 run_info records failed their CRC-32")


def test_version_1_log_still_reads_with_a_warning(log, tmp_path):
    """A log of wire version 1 (before the CRC): the same numbers, and a warning."""
    import sys
    sys.path.insert(0, lcmlog.types_dir())
    from satmd_v1.rig_truth import rig_truth as truth_v1
    from satmd_v1.run_info import run_info as info_v1
    types = lcmlog.load_types()
    cur = {c.__name__: c for c in types.values()}
    ev = []
    for ts, ch, data in _events(log):
        name = {"SATMD_TRUTH": "rig_truth", "SATMD_RUN": "run_info"}.get(ch)
        if name:
            m, old = cur[name].decode(data), (truth_v1 if name == "rig_truth" else info_v1)()
            for f in old.__slots__:
                setattr(old, f, getattr(m, f))
            data = old.encode()
        ev.append((ts, ch, data))
    v1 = _write(tmp_path / "v1.lcm", ev)
    a, b = _analyze(v1), _analyze(log)
    assert a.returncode == 0, a.stderr
    assert last_json(a.stdout)["I1"] == last_json(b.stdout)["I1"]
    assert "log of wire version 1 (rig_truth, run_info without CRC-32): its integrity " \
           "cannot be checked" in a.stderr
    assert runner.load(v1).meta["wire_version"] == 1 and runner.load(log).meta["wire_version"] == 2
