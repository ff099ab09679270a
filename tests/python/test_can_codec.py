"""The C CAN codec (firmware/wire/src/can_codec.c) against msgs/satmd.dbc read by cantools.

Both directions for every message and signal (C encodes -> cantools decodes; cantools
encodes -> C decodes), the limits, the rounding, the INVALID marker, and the E2E
Profile 2 CRC against cantools.autosar.end_to_end. The codec is the shared library
build of the very source the firmware and the emulator compile (tests/can/CMakeLists.txt).
"""

import ctypes
import math
import os
import random

import pytest

from can_codec_lib import (COUNTER_NAMES, DBC, FIELDS, LIB, MSG_NAMES, N_MSG, OK, E_CRC,  # noqa: F401
                           E_DLC, E_REPEATED, E_SEQUENCE, E_UNKNOWN_ID, W_CLAMPED, W_INVALID,
                           Frame, Msg, Rx, Sample, SampleRx, c_decode, c_encode, c_values,
                           data_id, f32, is_scaled, load, random_values)

cantools = pytest.importorskip("cantools")
from cantools.autosar import end_to_end as e2e  # noqa: E402

@pytest.fixture(scope="module")
def lib():
    if not os.path.exists(LIB):
        pytest.fail(f"codec shared library not built: {LIB} (make build)")
    return load(LIB)


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(DBC)


# ---- the database itself -------------------------------------------------------------

def test_dbc_shape_matches_codec_table(lib, db):
    assert [m.name for m in sorted(db.messages, key=lambda m: m.frame_id)] == \
        [MSG_NAMES[i] for i in sorted(range(N_MSG), key=lambda i: lib.canc_msg_info(i).contents.id)]
    for i, name in enumerate(MSG_NAMES):
        info = lib.canc_msg_info(i).contents
        m = db.get_message_by_name(name)
        assert info.name.decode() == name
        assert m.frame_id == info.id and m.frame_id < 0x800 and not m.is_extended_frame
        assert m.length == 8
        assert m.dbc.attributes["E2EDataIDBase"].value == info.data_id_base
        assert (m.cycle_time or 0) == info.cycle_ms, name
        assert m.get_signal_by_name("CRC").start == 0 and m.get_signal_by_name("CRC").length == 8
        assert m.get_signal_by_name("Counter").start == 8 and m.get_signal_by_name("Counter").length == 4
        for s in m.signals:
            assert s.byte_order == "little_endian"
            if is_scaled(s) and not s.is_float:
                assert s.unit, f"{name}.{s.name} has no unit"
            if s.length >= 8:
                assert s.start % 8 == 0, f"{name}.{s.name} not byte aligned"
    # the resolutions the wire needs, at the rig's ranges
    acc = db.get_message_by_name("RIG_ACCEL").get_signal_by_name("accel_primary_mps2")
    assert acc.scale <= 1e-3 and acc.maximum >= 50  # rig-emu's accelerometer range: +/-50 m/s^2
    lv = db.get_message_by_name("RIG_LVDT").get_signal_by_name("lvdt_primary_m")
    assert lv.scale <= 1e-6 and lv.maximum >= 5e-3
    assert lib.canc_msg_info(N_MSG) is not None and not lib.canc_msg_info(N_MSG)  # NULL past the end


# ---- both directions, every message and signal -----------------------------------------

@pytest.mark.parametrize("idx", range(N_MSG), ids=MSG_NAMES)
def test_c_encode_cantools_decode(lib, db, idx):
    rng = random.Random(1000 + idx)
    dbm = db.get_message_by_name(MSG_NAMES[idx])
    for trial in range(300):
        counter = trial % 16
        vals = random_values(dbm, rng, idx_for_mux=trial % len(COUNTER_NAMES))
        st, f = c_encode(lib, idx, counter, vals)
        assert st == OK, (vals, st)
        payload = bytes(f.data)
        assert f.id == dbm.frame_id and f.dlc == 8
        assert e2e.check_profile2_crc(payload, data_id(db, dbm, counter)) is True
        dec = dbm.decode(payload, decode_choices=False)
        assert dec["Counter"] == counter
        for name, v in vals.items():
            sig = dbm.get_signal_by_name(name)
            if sig.is_float:
                assert dec[name] == v
            elif sig.scale != 1:
                # C rounds to the nearest raw value: cantools sees it within half a step
                # (plus the float32 input's own resolution, coarser than a step at the
                # top of the wide 24-bit ranges)
                tol = 0.5 * sig.scale * (1 + 1e-6) + 2 * math.ulp(f32(v)) * 2 ** 29
                assert abs(dec[name] - v) <= tol, (name, v, dec[name])
            else:
                assert dec[name] == v, name


@pytest.mark.parametrize("idx", range(N_MSG), ids=MSG_NAMES)
def test_cantools_encode_c_decode(lib, db, idx):
    rng = random.Random(2000 + idx)
    dbm = db.get_message_by_name(MSG_NAMES[idx])
    for trial in range(300):
        counter = (trial * 7) % 16
        vals = random_values(dbm, rng, idx_for_mux=trial % len(COUNTER_NAMES))
        vals.update(CRC=0, Counter=counter)
        if "reserved" in [s.name for s in dbm.signals]:
            vals["reserved"] = 0
        payload = bytearray(dbm.encode(vals, strict=True))
        payload = e2e.apply_profile2_crc(bytes(payload), data_id(db, dbm, counter))
        st, m = c_decode(lib, payload, dbm.frame_id)
        assert st == OK
        assert m.msg == idx and m.counter == counter
        dec = dbm.decode(bytes(payload), decode_choices=False)
        got = c_values(m)
        for name in vals:
            if name in ("CRC", "Counter", "reserved"):
                continue
            sig = dbm.get_signal_by_name(name)
            if sig.is_float:
                assert got[name] == f32(dec[name])
            elif sig.scale != 1:
                # same raw value; C's float result is the float nearest to it (<= 1 ulp)
                want = f32(dec[name])
                assert got[name] == pytest.approx(want, rel=1.2e-7, abs=1e-30), name
            else:
                assert got[name] == dec[name], name


# ---- limits, rounding, INVALID --------------------------------------------------------------

SCALED = [("RIG_ACCEL", 1, "two", "a", "accel_primary_mps2"), ("RIG_ACCEL", 1, "two", "b", "accel_aux_mps2"),
          ("RIG_LVDT", 2, "two", "a", "lvdt_primary_m"), ("RIG_LVDT", 2, "two", "b", "lvdt_rel_m"),
          ("RIG_EXC", 3, "two", "a", "accel_shaker_mps2"), ("RIG_EXC", 3, "two", "b", "force_N"),
          ("CTRL_CMD", 0, "cmd", "cmd_V", "cmd_V")]


def base_vals(name):
    return {"RIG_ACCEL": {"accel_primary_mps2": 0.0, "accel_aux_mps2": 0.0},
            "RIG_LVDT": {"lvdt_primary_m": 0.0, "lvdt_rel_m": 0.0},
            "RIG_EXC": {"accel_shaker_mps2": 0.0, "force_N": 0.0},
            "CTRL_CMD": {"cmd_V": 0.0, "seq": 0, "mode": 0, "flags": 0}}[name].copy()


@pytest.mark.parametrize("case", SCALED, ids=[c[4] for c in SCALED])
def test_limits_and_saturation(lib, db, case):
    name, idx, _, _, sig_name = case
    dbm = db.get_message_by_name(name)
    sig = dbm.get_signal_by_name(sig_name)
    for value, want_st, want in [(sig.maximum, OK, sig.maximum), (sig.minimum, OK, sig.minimum),
                                 (sig.maximum * 1.5 + 1, W_CLAMPED, sig.maximum),
                                 (sig.minimum * 1.5 - 1, W_CLAMPED, sig.minimum)]:
        vals = base_vals(name)
        vals[sig_name] = f32(value)
        st, f = c_encode(lib, idx, 5, vals)
        assert st == want_st, (sig_name, value)
        dec = dbm.decode(bytes(f.data), decode_choices=False)
        assert dec[sig_name] == pytest.approx(want, rel=1e-7, abs=1e-12), (sig_name, value)
        # and the cantools encode of the limit value is the same payload
        if want_st == OK:
            vals[sig_name] = value  # the exact DBC limit (its float32 may lie just outside)
            vals.update(CRC=0, Counter=5)
            ct = e2e.apply_profile2_crc(dbm.encode(vals, strict=True), data_id(db, dbm, 5))
            assert bytes(ct) == bytes(f.data)
    # NaN / Inf -> the INVALID marker -> NaN
    for bad in (math.nan, math.inf, -math.inf):
        vals = base_vals(name)
        vals[sig_name] = bad
        st, f = c_encode(lib, idx, 1, vals)
        assert st == W_INVALID
        dec = dbm.decode(bytes(f.data), decode_choices=True)
        assert str(dec[sig_name]) == "INVALID"
        st, m = c_decode(lib, bytes(f.data), dbm.frame_id)
        assert st == W_INVALID and math.isnan(c_values(m)[sig_name])
    # cantools encodes the INVALID choice to the same frame
    vals = base_vals(name)
    vals[sig_name] = "INVALID"
    vals.update(CRC=0, Counter=1)
    ct = e2e.apply_profile2_crc(dbm.encode(vals, strict=True), data_id(db, dbm, 1))
    assert bytes(ct) == bytes(f.data)


@pytest.mark.parametrize("case", SCALED, ids=[c[4] for c in SCALED])
def test_rounding_to_nearest_like_cantools(lib, db, case):
    """Values a quarter step either side of the middle between two raw values land on the
    nearer one, in C and in cantools alike (exact ties are not representable for these
    decimal scales in float; C breaks them to even)."""
    name, idx, _, _, sig_name = case
    dbm = db.get_message_by_name(name)
    sig = dbm.get_signal_by_name(sig_name)
    rng = random.Random(7)
    lo, hi = int(round(sig.minimum / sig.scale)), int(round(sig.maximum / sig.scale))
    # float32 resolves a 5 % step fraction only below ~2^18 raw steps; beyond that (the
    # outer part of the 24-bit ranges, far past the rig's sensors) the float input
    # itself is coarser than the wire
    lim = min(hi - 1, 2 ** 18)
    raws = [-lim, -2, -1, 0, 1, 2, lim - 1] + [rng.randint(-lim, lim - 1) for _ in range(200)]
    if lo == 0:
        raws = [r for r in raws if r >= 0] + [hi - 1]
    for raw in raws:
        for frac, want in ((0.25, raw), (0.45, raw), (0.55, raw + 1), (0.75, raw + 1)):
            v = f32((raw + frac) * sig.scale)
            vals = base_vals(name)
            vals[sig_name] = v
            st, f = c_encode(lib, idx, 0, vals)
            assert st == OK
            got_raw = dbm.decode(bytes(f.data), decode_choices=False, scaling=False)[sig_name]
            assert got_raw == want, (sig_name, raw, frac, v)
            vals.update(CRC=0, Counter=0)
            ct = dbm.encode(vals, strict=True)
            assert dbm.decode(ct, scaling=False, decode_choices=False)[sig_name] == want


def test_ties_break_to_even(lib, db):
    # cmd_V step 1 mV: 0.0005 V is not a float tie, but 2.5 raw steps of a power-of-two
    # value are: use the encoder's arithmetic directly through values whose product is exact.
    dbm = db.get_message_by_name("CTRL_CMD")
    for v, want_raw in ((0.0025, 2), (0.0035, 4)):
        # v * 1000 in float is 2.5 / 3.5 exactly only if v*1000 rounds there; check the premise
        if f32(f32(v) * 1000.0) not in (2.5, 3.5):
            continue
        vals = base_vals("CTRL_CMD")
        vals["cmd_V"] = f32(v)
        _, f = c_encode(lib, 0, 0, vals)
        assert dbm.decode(bytes(f.data), scaling=False)["cmd_V"] == want_raw


# ---- E2E Profile 2 against cantools -----------------------------------------------------------

def test_e2e_profile2_crc_matches_cantools(lib):
    rng = random.Random(3)
    for _ in range(2000):
        payload = bytes(rng.randrange(256) for _ in range(8))
        did = rng.randrange(256)
        assert lib.canc_e2e_p2_crc(payload, 8, did) == e2e.compute_profile2_crc(payload, did)
    # a published check value of CRC-8/AUTOSAR: "123456789" -> 0xDF (here with the data ID
    # as the last byte: bytes 1.. of "?12345678" + "9")
    assert lib.canc_e2e_p2_crc(b"?12345678", 9, ord("9")) == 0xDF


# ---- rejection and the receiver's counters ---------------------------------------------------

def sync_frame(lib, seq, counter=None):
    st, f = c_encode(lib, 4, seq & 15 if counter is None else counter, {"seq": seq, "sync_flags": 0})
    return f


def test_every_single_bit_error_is_caught(lib):
    f = sync_frame(lib, 12345)
    for byte in range(8):
        for bit in range(8):
            g = Frame(id=f.id, dlc=8)
            for i in range(8):
                g.data[i] = f.data[i]
            g.data[byte] ^= 1 << bit
            st, _ = c_decode(lib, bytes(g.data), g.id)
            assert st == E_CRC, (byte, bit)


def test_rx_rejects_and_counts(lib):
    rx = Rx()
    lib.canc_rx_init(ctypes.byref(rx), 3)
    m = Msg()

    def feed(f):
        return lib.canc_rx_accept(ctypes.byref(rx), ctypes.byref(f), ctypes.byref(m))

    assert feed(sync_frame(lib, 0)) == OK
    assert feed(sync_frame(lib, 1)) == OK
    assert feed(sync_frame(lib, 1)) == E_REPEATED           # stale counter
    assert feed(sync_frame(lib, 3)) == OK                   # one lost
    bad = sync_frame(lib, 4)
    bad.data[0] ^= 0xFF
    assert feed(bad) == E_CRC
    short = sync_frame(lib, 4)
    short.dlc = 5
    assert feed(short) == E_DLC
    unknown = sync_frame(lib, 4)
    unknown.id = 0x1AB
    assert feed(unknown) == E_UNKNOWN_ID
    assert feed(sync_frame(lib, 12)) == E_SEQUENCE          # jump of 9 > max_delta 3: resync
    assert feed(sync_frame(lib, 13)) == OK
    c = rx.counters
    assert (c.rx_ok, c.rx_repeated, c.rx_lost, c.rx_crc, c.rx_dlc, c.rx_unknown_id, c.rx_sequence) == \
        (4, 1, 1, 1, 1, 1, 1)
    # counters are per message: another identifier has its own alive counter
    st, f = c_encode(lib, 1, 13, {"accel_primary_mps2": 1.0, "accel_aux_mps2": 2.0})
    assert feed(f) == OK


def test_sample_assembly(lib):
    s = Sample(seq=77, sync_flags=1, have=0)
    s.accel.a, s.accel.b = 1.25, -2.5
    s.lvdt.a, s.lvdt.b = 1e-3, -2e-4
    s.exc.a, s.exc.b = 10.0, 29.43
    frames = (Frame * 4)()
    assert lib.canc_encode_sample(ctypes.byref(s), frames) == OK
    assert [f.id for f in frames] == [0x101, 0x102, 0x103, 0x104]
    srx = SampleRx()
    lib.canc_sample_init(ctypes.byref(srx))
    out = Sample()
    m = Msg()
    done = []
    for f in frames:
        assert lib.canc_decode(ctypes.byref(f), ctypes.byref(m)) == OK
        done.append(lib.canc_sample_feed(ctypes.byref(srx), ctypes.byref(m), ctypes.byref(out)))
    assert done == [False, False, False, True]
    assert (out.seq, out.sync_flags, out.have) == (77, 1, 7)
    assert (out.accel.a, out.accel.b, out.exc.a) == (1.25, -2.5, 10.0)
    assert out.lvdt.a == f32(1e-3) and out.exc.b == f32(29.43)
    # a SYNC whose ACCEL went missing: incomplete, the missing channels are NaN
    s.seq = 78
    lib.canc_encode_sample(ctypes.byref(s), frames)
    for f in frames[1:]:
        lib.canc_decode(ctypes.byref(f), ctypes.byref(m))
        lib.canc_sample_feed(ctypes.byref(srx), ctypes.byref(m), ctypes.byref(out))
    assert out.have == 6 and math.isnan(out.accel.a) and out.lvdt.a == f32(1e-3)
    assert (srx.complete, srx.incomplete) == (1, 1)
