"""msgs/satmd.dbc as the wire's one description: the tools' reader (satmd_tools.bus.can_wire)
sees every message and signal as cantools does and packs / unpacks every message like it;
the C codec's database generated from it (tools/satmd_tools/bus/gen_wire.py ->
satmd/can_wire_db.h) holds the DBC's numbers; a DBC the C codec cannot pack is refused
with a one-line error naming the signal. (The C codec's frames against cantools:
test_can_codec.py, test_can_config_frames.py.)"""

import os
import random
import re
import subprocess
import sys

import pytest

from can_codec_lib import BUILD, DBC, ROOT

cantools = pytest.importorskip("cantools")
from satmd_tools.bus import can_wire, gen_wire  # noqa: E402

GEN = os.path.join(ROOT, "tools", "satmd_tools", "bus", "gen_wire.py")


@pytest.fixture(scope="module")
def ct():
    return cantools.database.load_file(DBC)


@pytest.fixture(scope="module")
def wire():
    return can_wire.load_db(DBC)


def test_reader_sees_every_message_and_signal_like_cantools(ct, wire):
    assert list(wire.messages) == [m.name for m in ct.messages]
    for m in ct.messages:
        w = wire.messages[m.name]
        assert (w.id, w.dlc, w.cycle_ms, w.data_id_base) == (
            m.frame_id, m.length, m.cycle_time or 0, m.dbc.attributes["E2EDataIDBase"].value)
        assert [s.name for s in w.signals] == [s.name for s in m.signals]
        for s in m.signals:
            x = w.signal(s.name)
            assert (x.start, x.length, x.signed, x.is_float, x.scale, x.offset) == (
                s.start, s.length, s.is_signed, s.is_float, s.scale, s.offset), (m.name, s.name)
            # cantools reads a range [0|0] as none
            rng = (0.0, 0.0) if s.minimum is None and s.maximum is None else (s.minimum, s.maximum)
            assert (x.minimum, x.maximum, x.unit) == (*rng, s.unit or ""), s.name
            assert x.is_mux == s.is_multiplexer
            assert x.mux == (s.multiplexer_ids[0] if s.multiplexer_ids else None)
            assert x.choices == {int(k): str(v) for k, v in (s.choices or {}).items()}
            assert x.comment == (s.comment or ""), (m.name, s.name)


def _raw(s, rng):
    if s.is_float:
        return struct_f32(rng.uniform(-1e6, 1e6))
    lo, hi = (-(1 << (s.length - 1)), (1 << (s.length - 1)) - 1) if s.signed else (0, s.mask)
    return rng.randint(lo, hi)


def struct_f32(x):
    import struct
    return struct.unpack("<f", struct.pack("<f", x))[0]


@pytest.mark.parametrize("name", [m for m in can_wire.load_db(DBC).messages])
def test_pack_and_unpack_every_message_like_cantools(ct, wire, name):
    rng = random.Random(name)
    m, cm = wire.messages[name], ct.get_message_by_name(name)
    for trial in range(200):
        counter = trial % 16
        raw = {s.name: _raw(s, rng) for s in m.signals
               if s.name not in can_wire.E2E and s.mux is None}
        mux = next((s for s in m.signals if s.is_mux), None)
        if mux:
            chosen = next(s for s in m.signals if s.mux == raw[mux.name] % 33)
            raw[mux.name] = chosen.mux
            raw[chosen.name] = _raw(chosen, rng)
        data = wire.pack(name, counter, raw)
        dec = cm.decode(data, scaling=False, decode_choices=False)
        assert dec.pop("Counter") == counter
        assert can_wire.crc8_p2(data, m.data_id_base + counter) == dec.pop("CRC")
        assert dec == raw
        assert wire.unpack(name, data) == (counter, raw)
        # cantools' encoding of the same values is the same payload
        assert cm.encode({**raw, "CRC": data[0], "Counter": counter}, scaling=False, strict=False) == data
        bad = bytearray(data)
        bad[rng.randrange(8)] ^= 1 << rng.randrange(8)
        assert wire.unpack(name, bytes(bad)) is None
    with pytest.raises(can_wire.WireError, match=rf"{name} \w+=.* outside"):
        wire.pack(name, 0, {next(s.name for s in m.signals if not s.is_float and
                                 s.name not in can_wire.E2E): 1 << 64})


def _defines(text):
    return dict(re.findall(r"^#define (\w+) (.+)$", text, re.M))


def test_generated_database_holds_the_dbcs_numbers(ct, tmp_path):
    out = tmp_path / "satmd" / "can_wire_db.h"
    subprocess.run([sys.executable, GEN, DBC, str(out)], check=True)
    built = os.path.join(BUILD, "firmware", "wire", "gen", "satmd", "can_wire_db.h")
    assert open(built).read() == out.read_text(), "the build's header is not the DBC's (make build)"
    d = _defines(out.read_text())
    for m in ct.messages:
        assert int(d[f"CANC_ID_{m.name}"].rstrip("u"), 16) == m.frame_id
        for s in m.signals:
            if s.name in ("CRC", "Counter") or s.multiplexer_ids:
                continue
            p = f"CANC_{m.name}_{s.name}_"
            assert int(d[p + "AT"].rstrip("u")) * 8 + int(d[p + "SHIFT"].rstrip("u")) == s.start
            if s.scale != 1 and not s.is_float:
                inv = float(d[p + "INV"].rstrip("f"))
                assert inv * s.scale == pytest.approx(1, rel=1e-12)
                assert int(d[p + "RAW_MAX"].rstrip("L")) == round(s.maximum / s.scale)
                assert int(d[p + "RAW_MIN"].strip("()L")) == round(s.minimum / s.scale)
    counters = [s.name for s in ct.get_message_by_name("CTRL_COUNTERS").signals if s.multiplexer_ids]
    assert re.findall(r'X\("(\w+)"\)', out.read_text()) == counters
    assert out.read_text().count("CANC_CNT_") == len(counters) + 1


@pytest.mark.parametrize("edit, what", [
    ((" SG_ mode : 12|4@1+", " SG_ mode : 13|4@1+"), "CTRL_CMD.mode: 4 bits at bit 13"),
    ((" SG_ seq : 32|24@1+", " SG_ seq : 33|24@1+"), "CTRL_CMD.seq: 24 bits at bit 33"),
    (("(0.001,0) [0|10]", "(0.003,0) [0|10]"), "CTRL_CMD.cmd_V: scale 0.003 is not 1/N"),
    (("BO_ 128 CTRL_CMD: 8 CTRL", "BO_ 128 CTRL_CMD: 6 CTRL"), "CTRL_CMD: DLC other than 8"),
])
def test_generator_refuses_what_the_codec_cannot_pack(tmp_path, edit, what):
    text = open(DBC).read()
    assert edit[0] in text
    bad = tmp_path / "bad.dbc"
    bad.write_text(text.replace(edit[0], edit[1], 1))
    r = subprocess.run([sys.executable, GEN, str(bad), str(tmp_path / "x.h")],
                       capture_output=True, text=True)
    assert r.returncode == 1 and not (tmp_path / "x.h").exists()
    assert len(r.stderr.strip().splitlines()) == 1 and what in r.stderr, r.stderr


def test_a_scale_change_in_the_dbc_reaches_the_c_constants(tmp_path):
    text = open(DBC).read().replace("(0.001,0) [0|10]", "(0.01,0) [0|10]", 1)
    d = _defines(gen_wire.generate(can_wire.load_db(_write(tmp_path, text)), "x.dbc"))
    assert (d["CANC_CTRL_CMD_cmd_V_INV"], d["CANC_CTRL_CMD_cmd_V_RAW_MAX"]) == ("100.0f", "1000L")


def _write(tmp_path, text):
    p = tmp_path / "changed.dbc"
    p.write_text(text)
    return str(p)


def test_the_wires_table_crc_is_e2e_profile_2():
    """can_wire.crc8_p2 (by table; the tools' one CRC, the dashboard bridge's too) against
    cantools' own Profile 2 CRC on random payloads and Data IDs."""
    from cantools.autosar import end_to_end as e2e
    rng = random.Random(3)
    for _ in range(2000):
        data, did = bytes(rng.randrange(256) for _ in range(8)), rng.randrange(256)
        assert can_wire.crc8_p2(data, did) == e2e.compute_profile2_crc(data, did)
