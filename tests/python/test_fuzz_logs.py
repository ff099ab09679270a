"""Property-based fuzzing of the log reader (hypothesis): a valid LCM log of a short run,
then cut, bytes overwritten, a record duplicated or a slice removed; reading it must give a
run or a RunDataError naming the problem (never another exception), and ./satmd analyze
on it must exit 0 or with a one-line error, never a traceback.

SATMD_FUZZ_EXAMPLES sets the number of mutants (make test: 60 in a few seconds; make fuzz:
thousands, with random mutants)."""

import os
import subprocess

import pytest
from conftest import ROOT, SATMD

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from satmd_tools.run import fastpath  # noqa: E402
from satmd_tools.analysis import lcmlog, rundata  # noqa: E402
import log_writer  # noqa: E402

EXAMPLES = int(os.environ.get("SATMD_FUZZ_EXAMPLES", "60"))
# make test's smoke run is repeatable (the same mutants every time); make fuzz explores
DERANDOMIZE = "SATMD_FUZZ_EXAMPLES" not in os.environ


@pytest.fixture(scope="module")
def valid_log(tmp_path_factory, rig_emu):
    d = tmp_path_factory.mktemp("fuzzlog")
    meta, cols = fastpath.run_columns("fw-davbg", {"excitation.duration_s": 2},
                                      series=rundata.COLUMNS)
    run = rundata.RunData("fw-davbg", cols, rate_hz=meta["analysis_rate_hz"],
                          k_Npm=meta["k_Npm"], f_primary_hz=meta["f_primary_hz"], meta=meta,
                          source="fuzz")
    path = str(d / "valid.lcm")
    log_writer.write_run(path, run, status={0: (3, 15.0)})
    with open(path, "rb") as fh:
        return fh.read()


mutation = st.one_of(
    st.tuples(st.just("cut"), st.floats(0.0, 1.0)),
    st.tuples(st.just("overwrite"), st.floats(0.0, 1.0), st.binary(min_size=1, max_size=16)),
    st.tuples(st.just("duplicate"), st.floats(0.0, 1.0), st.integers(1, 400)),
    st.tuples(st.just("remove"), st.floats(0.0, 1.0), st.integers(1, 400)),
)


def mutate(data: bytes, muts) -> bytes:
    b = bytearray(data)
    for m in muts:
        at = int(m[1] * len(b))
        if m[0] == "cut":
            del b[at:]
        elif m[0] == "overwrite":
            b[at:at + len(m[2])] = m[2]
        elif m[0] == "duplicate":
            b[at:at] = b[at:at + m[2]]
        else:
            del b[at:at + m[2]]
    return bytes(b)


@settings(max_examples=EXAMPLES, deadline=None, derandomize=DERANDOMIZE, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(muts=st.lists(mutation, min_size=1, max_size=3))
def test_mutated_log_reads_or_refuses(valid_log, tmp_path, muts):
    path = tmp_path / "mutant.lcm"
    path.write_bytes(mutate(valid_log, muts))
    try:
        run = lcmlog.load(str(path))
    except rundata.RunDataError as e:
        assert str(e)  # a reason
        return
    assert len(run["x_m"]) > 0


@pytest.mark.parametrize("seed", range(3))
def test_analyze_on_mutants_never_tracebacks(valid_log, tmp_path, seed):
    import random
    rnd = random.Random(seed)
    b = bytearray(valid_log)
    for _ in range(8):
        i = rnd.randrange(len(b))
        b[i] = rnd.randrange(256)
    path = tmp_path / f"m{seed}.lcm"
    path.write_bytes(bytes(b[: rnd.randrange(len(b) // 2, len(b))]))
    p = subprocess.run([SATMD, "analyze", str(path), "--plot", "none"], capture_output=True,
                       text=True, cwd=ROOT, timeout=120)
    assert "Traceback" not in p.stderr, p.stderr[-2000:]
    if p.returncode != 0:
        assert p.stderr.strip(), "a refusal must say why"


# ---- single-bit flips (issue 17, row 3) ------------------------------------------------
# Any one bit of the log flipped (or one byte overwritten): ./satmd analyze's reading must
# refuse it or give exactly the original run. "Exactly": the analysed columns bit for bit,
# k_Npm, the rates, the parameters and the model, from which the indices follow. Before
# the CRC-32 of rig_truth / run_info and the plausibility checks (d5370f9), a flipped bit
# in a truth sample read as a valid run with another I1 (27 of 200 random byte flips).
FLIPS = {"executions": 0, "refused": 0, "same": 0, "changed": 0}


@pytest.fixture(scope="module")
def baseline(valid_log, tmp_path_factory):
    from satmd_tools.run import runner
    path = tmp_path_factory.mktemp("flipbase") / "valid.lcm"
    path.write_bytes(valid_log)
    return runner.load(str(path))


def _same_run(a, b) -> bool:
    return (a.model == b.model and a.k_Npm == b.k_Npm and a.rate_hz == b.rate_hz and
            a.f_primary_hz == b.f_primary_hz and a.meta.get("params") == b.meta.get("params")
            and all(np.array_equal(a.columns[c], b.columns[c]) for c in rundata.COLUMNS))


def check_flipped(data: bytes, baseline, path) -> str:
    """'refused', or 'same' (read, the same run); raises AssertionError if read as
    another run."""
    from satmd_tools.run import runner
    path.write_bytes(data)
    FLIPS["executions"] += 1
    try:
        run = runner.load(str(path))
    except rundata.RunDataError as e:
        assert str(e) and "\n" not in str(e)
        FLIPS["refused"] += 1
        return "refused"
    if not _same_run(run, baseline):
        FLIPS["changed"] += 1
        raise AssertionError("a mutated log read as another run without an error")
    FLIPS["same"] += 1
    return "same"


import numpy as np  # noqa: E402

flip = st.one_of(st.tuples(st.just("bit"), st.floats(0.0, 1.0), st.integers(0, 7)),
                 st.tuples(st.just("byte"), st.floats(0.0, 1.0), st.integers(0, 255)))


@settings(max_examples=EXAMPLES, deadline=None, derandomize=DERANDOMIZE, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(f=flip)
def test_single_bit_flip_never_reads_as_another_run(valid_log, baseline, tmp_path, f):
    b = bytearray(valid_log)
    at = min(len(b) - 1, int(f[1] * len(b)))
    if f[0] == "bit":
        b[at] ^= 1 << f[2]
    else:
        b[at] = f[2]
    check_flipped(bytes(b), baseline, tmp_path / "flip.lcm")


def test_every_bit_of_a_truth_record_flipped(valid_log, baseline, tmp_path):
    # one rig_truth record (its event header and payload) and the final run_info's last
    # 64 bytes, one bit of each byte (make fuzz: all 8) flipped alone: every one refused
    # or the same run
    import lcm
    fp = lcmlog.by_name(lcmlog.load_types(), "rig_truth")._get_packed_fingerprint()
    at = valid_log.index(fp, len(valid_log) // 2)       # a truth payload mid-log
    start = valid_log.rindex(b"\xed\xa1\xda\x01", 0, at)  # its event's sync word
    end = valid_log.index(b"\xed\xa1\xda\x01", at)
    spans = [range(start, end), range(len(valid_log) - 64, len(valid_log))]
    seen = {"refused": 0, "same": 0}
    for i in (i for r in spans for i in r):
        for bit in (range(8) if not DERANDOMIZE else (i % 8,)):
            b = bytearray(valid_log)
            b[i] ^= 1 << bit
            seen[check_flipped(bytes(b), baseline, tmp_path / "flip.lcm")] += 1
    assert seen["refused"] > 0.9 * sum(seen.values()), seen
    del lcm


def test_flip_counts_reported():
    # runs last in this module: the figures for the report (make fuzz: thousands)
    print(f"\nbit-flip harness: {FLIPS['executions']} executions, {FLIPS['refused']} refused, "
          f"{FLIPS['same']} read as the same run, {FLIPS['changed']} read as another run")
    assert FLIPS["changed"] == 0
