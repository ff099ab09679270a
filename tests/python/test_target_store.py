"""The board's configuration store under qemu: the mps2hil image (the Cortex-M port
over the replay board) with its flash sector emulated in RAM (erased 0xFF, programming
only clears bits) and kept in satmd_store.bin in qemu's working directory between runs,
so a second qemu run of the same image in the same directory is a reboot.

The configuration requests reach the image as OP_CONFIG frames in the replay (encoded
with the DBC by satmd_tools.bus.can_wire), answered CTRL_CONFIG_ACK (msgs/satmd.dbc); the
image takes writes from sender 1 only (SATMD_WRITER_ID), GETs come from sender 3. The
store's state is read from CTRL_COUNTERS (store_boot, store_fallbacks, config_saves,
store_write_failures) and from the replay board's "# store" test entry
(firmware/port/cortexm/mps2_hil/board_mps2_store.c).

Shown: save -> reboot -> exactly the saved configuration, every table entry, and the
loop runs on it; a block that is corrupt, of another format version or written by a
build with another parameter table is refused at boot, the product configuration runs
and the board reports the status and the fallback; a write that fails (programmed
without its erase) is answered as failed, counted, and the next boot falls back.
"""
import re
import struct
import subprocess
import zlib

import pytest

from satmd_tools.bus import can_wire
from test_target import ARM, BUILD, QEMU, ROOT, built  # noqa: F401 (fixture)

STORE = "satmd_store.bin"
SECTOR = 4096
OP_GET, OP_SET, OP_SAVE, OP_LOAD, OP_DEFAULTS, OP_REINIT = 0, 1, 2, 3, 4, 5
R_OK, R_PENDING, R_WRITE, R_UNKNOWN, R_RANGE, R_STORE, R_SENDER = 0, 1, 2, 3, 4, 5, 9
WRITER, READER = 1, 3
# changes of run 1: online entries apply at once, the others are staged until REINIT
ONLINE = {"w_per_s": 42.5, "cmd_on_V": 8.25, "cmd_passive_V": 4.5}
STAGED = {"stale_limit": 7.0, "auto_alpha": 0.25, "hp_order": 3.0, "auto_lambda": 0.999}
DB = can_wire.load_db(str(ROOT / "msgs" / "satmd.dbc"))
COUNTER = {m.group(1): int(m.group(2)) for m in re.finditer(
    r"SG_ (\w+) m(\d+) :", (ROOT / "msgs" / "satmd.dbc").read_text())}


def f32bits(x):
    return struct.unpack("<I", struct.pack("<f", x))[0]


@pytest.fixture(scope="module")
def table(built):  # noqa: F811
    """the parameter table's keys in index order, and the product's numeric values"""
    out = subprocess.run([str(BUILD / "bin" / "satmd-ctrl"), "--product", "--print-config"],
                         capture_output=True, text=True, check=True, timeout=60).stdout
    keys, product = [], {}
    for line in out.split():
        k, v = line.split("=", 1)
        keys.append(k)
        try:
            product[k] = f32bits(float(v))
        except ValueError:
            pass  # an enumeration's name
    return keys, product


@pytest.fixture(scope="module")
def frames(built):  # noqa: F811
    return subprocess.run([str(BUILD / "bin" / "satmd-hil-frames")], capture_output=True,
                          text=True, check=True, timeout=60).stdout


def requests(reqs, start=0):
    """OP_CONFIG lines of the replay for (op, index, value, sender); tokens and alive
    counters in turn from start (a repeated alive counter is refused by the node)"""
    out = []
    for k, (op, index, value, sender) in enumerate(reqs, start):
        can_id, data = can_wire.encode(DB, can_wire.Frame(
            "OP_CONFIG", k % 16, op, index, sender, 1 + k % 15, value))
        out.append(f"(0.000000) vcan0 {can_id:03X}#{data.hex().upper()}")
    return out


def get_all(n):
    return [(OP_GET, i, 0.0, READER) for i in range(n)]


def run(d, lines, tail=""):
    (d / "hil_frames.log").write_text("".join(ln + "\n" for ln in lines) + tail)
    r = subprocess.run(QEMU[:-3] + ["-kernel", str(ARM / "satmd-mps2hil.elf")], cwd=d,
                       stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    out = {"acks": [], "writes": [], "store": [], "cmds": [], "counters": {}}
    for ln in r.stdout.splitlines():
        w = ln.split()
        if ln.startswith("311#"):
            f = can_wire.decode(DB, 0x311, bytes.fromhex(ln[4:]))
            assert f is not None, ln
            out["acks"].append((f.first, f.second, f.sender, f.token, f32bits(f.value)))
        elif ln.startswith("201#"):
            d8 = bytes.fromhex(ln[4:])
            out["counters"][d8[2]] = int.from_bytes(d8[4:8], "little")
        elif ln.startswith("# store-write "):
            out["writes"].append(dict(kv.split("=") for kv in w[2:]))
        elif ln.startswith("# store "):
            out["store"].append(dict(kv.split("=") for kv in w[2:]))
        elif ln.startswith("080#"):
            d8 = bytes.fromhex(ln[4:])
            out["cmds"].append((int.from_bytes(d8[2:4], "little") * 1e-3, d8[7]))
    return out


def counters(r, *names):
    return tuple(r["counters"].get(COUNTER[n]) for n in names)


@pytest.fixture(scope="module")
def saved(table, tmp_path_factory):
    """run 1 on an empty store: product defaults read back, the changes, REINIT, SAVE,
    everything read back again"""
    keys, _ = table
    n = len(keys)
    d = tmp_path_factory.mktemp("store")
    ix = {k: i for i, k in enumerate(keys)}
    reqs = get_all(n)
    reqs += [(OP_SET, ix[k], v, WRITER) for k, v in {**ONLINE, **STAGED}.items()]
    reqs += [(OP_SET, ix["w_per_s"], -1.0, WRITER),    # refused: below its range
             (OP_SET, n, 1.0, WRITER),                  # refused: no such entry
             (OP_SET, ix["w_per_s"], 99.0, 2),          # refused: not the image's writer
             (OP_REINIT, 0, 0.0, WRITER), (OP_SAVE, 0, 0.0, WRITER)]
    reqs += get_all(n)
    r = run(d, ["# store"] + requests(reqs) + ["# store"])
    return d, r, (d / STORE).read_bytes()


def values(acks):
    return [a[4] for a in acks]


def expected_saved(keys, before):
    want = list(before)
    for k, v in {**ONLINE, **STAGED}.items():
        want[keys.index(k)] = f32bits(v)
    return want


def test_first_boot_without_block_runs_product_and_saves(table, saved):
    keys, product = table
    _, r1, blob = saved
    n = len(keys)
    assert r1["store"][0] == {"boot": "empty", "fallbacks": "1", "saves": "0", "failures": "0"}
    acks = r1["acks"]
    nch = len(ONLINE) + len(STAGED)
    assert len(acks) == 2 * n + nch + 5 and n >= 40
    before, changes, after = acks[:n], acks[n:n + nch + 5], acks[n + nch + 5:]
    assert [(a[0], a[1], a[2]) for a in before] == [(R_OK, i, READER) for i in range(n)]
    # what runs without a block is the product configuration, every numeric entry
    assert {k: values(before)[keys.index(k)] for k in product} == product
    assert [a[0] for a in changes[:len(ONLINE)]] == [R_OK] * len(ONLINE)
    assert [a[0] for a in changes[len(ONLINE):nch]] == [R_PENDING] * len(STAGED)
    ix = keys.index("w_per_s")
    assert changes[nch][:2] == (R_RANGE, ix)
    assert changes[nch + 1][0] == R_UNKNOWN
    assert changes[nch + 2][:3] == (R_SENDER, ix, 2)
    assert changes[nch + 2][4] == f32bits(ONLINE["w_per_s"])  # the value in force
    assert changes[nch + 3][0] == R_OK                         # REINIT
    assert changes[nch + 4][0] == R_WRITE                      # SAVE: written
    assert len({a[3] for a in changes}) == min(15, len(changes))  # tokens echoed
    # the block went out once, with the damper at the product's fail-safe level (5 V)
    size = 16 + 4 * n
    assert r1["writes"] == [{"bytes": str(size), "damper_mV": "5000", "ok": "1"}]
    assert values(after) == expected_saved(keys, values(before))
    assert r1["store"][1]["saves"] == "1" and r1["store"][1]["failures"] == "0"
    # the sector: the block (satmd/ctl_store.h), the rest erased
    assert len(blob) == SECTOR
    magic, version, count = struct.unpack_from("<4sHH", blob, 0)
    assert (magic, version, count) == (b"SATC", 1, n)
    assert struct.unpack_from("<I", blob, size - 4)[0] == zlib.crc32(blob[:size - 4])
    assert list(struct.unpack_from(f"<{n}I", blob, 12)) == values(after)
    assert blob[size:] == b"\xff" * (SECTOR - size)


def test_reboot_loads_the_saved_configuration_and_runs_it(table, saved, frames, tmp_path):
    keys, _ = table
    _, r1, blob = saved
    n = len(keys)
    (tmp_path / STORE).write_bytes(blob)
    r2 = run(tmp_path, ["# store"] + requests(get_all(n)), frames)
    assert r2["store"][0] == {"boot": "ok", "fallbacks": "0", "saves": "0", "failures": "0"}
    # (the replay's own requests at sample 1200 answer after these)
    assert values(r2["acks"][:n]) == values(r1["acks"][-n:])  # every entry, bit for bit
    assert counters(r2, "store_boot", "store_fallbacks", "store_write_failures") == (0, 0, 0)
    # and the loop ran on it: every sample answered, the ON level is the saved 8.25 V
    on = [v for v, flags in r2["cmds"] if flags & 0x01]
    assert len(r2["cmds"]) == 1500
    assert on and all(abs(v - 8.25) < 1e-9 for v in on)
    # the same replay without the block: the product's 10 V
    (tmp_path / "none").mkdir()
    r0 = run(tmp_path / "none", [], frames)
    on0 = [v for v, flags in r0["cmds"] if flags & 0x01]
    assert len(r0["cmds"]) == 1500 and on0 and all(abs(v - 10.0) < 1e-9 for v in on0)
    assert counters(r0, "store_boot", "store_fallbacks") == (1, 1)
    assert (tmp_path / STORE).read_bytes() == blob  # booting does not write


def _flip(blob, off):
    b = bytearray(blob)
    b[off] ^= 0x01
    return bytes(b)


@pytest.mark.parametrize("case,status,code", [
    ("value byte flipped", "crc", 5),
    ("crc byte flipped", "crc", 5),
    ("version 2", "version", 3),
    ("layout fingerprint of another table", "layout", 4),
    ("entry count of another table", "layout", 4),
    ("erased sector", "empty", 1),
])
def test_refused_block_boots_product_with_status(table, saved, frames, tmp_path, case, status,
                                                 code):
    keys, product = table
    _, r1, blob = saved
    n = len(keys)
    size = 16 + 4 * n
    bad = {"value byte flipped": lambda: _flip(blob, 12 + 4 * keys.index("w_per_s")),
           "crc byte flipped": lambda: _flip(blob, size - 2),
           "version 2": lambda: blob[:4] + struct.pack("<H", 2) + blob[6:],
           "layout fingerprint of another table": lambda: _flip(blob, 9),
           "entry count of another table": lambda: blob[:6] + struct.pack("<H", n + 1) + blob[8:],
           "erased sector": lambda: b"\xff" * SECTOR}[case]()
    (tmp_path / STORE).write_bytes(bad)
    r = run(tmp_path, ["# store"] + requests(get_all(n)), frames)
    assert r["store"][0] == {"boot": status, "fallbacks": "1", "saves": "0", "failures": "0"}
    assert counters(r, "store_boot", "store_fallbacks") == (code, 1)  # on the bus
    got = values(r["acks"][:n])
    assert got == values(r1["acks"][:n])  # the product configuration, every entry
    assert got != values(r1["acks"][-n:])
    assert {k: got[keys.index(k)] for k in product} == product
    assert (tmp_path / STORE).read_bytes() == bad  # left as found until the next save


def test_failed_write_is_answered_counted_and_next_boot_falls_back(table, saved, tmp_path):
    keys, _ = table
    _, r1, blob = saved
    n = len(keys)
    (tmp_path / STORE).write_bytes(blob)
    ix = keys.index("w_per_s")
    # a program over the old block without its erase: the emulated flash refuses the bits
    # that would go from 0 to 1, as a flash sector does
    r = run(tmp_path, requests([(OP_SET, ix, 77.0, WRITER)]) + ["# store-fault skip-erase"]
            + requests([(OP_SAVE, 0, 0.0, WRITER)], 1) + ["# store"])
    assert [a[0] for a in r["acks"]] == [R_OK, R_STORE]
    assert r["writes"] == [{"bytes": str(16 + 4 * n), "damper_mV": "5000", "ok": "0"}]
    assert r["store"][0] == {"boot": "ok", "fallbacks": "0", "saves": "0", "failures": "1"}
    assert (tmp_path / STORE).read_bytes() != blob
    r2 = run(tmp_path, ["# store"] + requests(get_all(n)))
    assert r2["store"][0]["boot"] != "ok" and r2["store"][0]["fallbacks"] == "1"
    assert values(r2["acks"]) == values(r1["acks"][:n])
    # a good write afterwards (erase first) brings the store back
    r3 = run(tmp_path, requests([(OP_SET, ix, 77.0, WRITER), (OP_SAVE, 0, 0.0, WRITER)])
             + ["# store"])
    assert [a[0] for a in r3["acks"]] == [R_OK, R_WRITE] and r3["store"][0]["saves"] == "1"
    r4 = run(tmp_path, ["# store"] + requests(get_all(n)))
    assert r4["store"][0]["boot"] == "ok" and values(r4["acks"])[ix] == f32bits(77.0)


def test_defaults_on_the_board_stage_the_product_configuration(table, saved, tmp_path):
    """DEFAULTS + REINIT on a board running a stored block: the product configuration (what
    the board runs without a block), not the parameter table's defaults; saved, it boots."""
    keys, product = table
    _, r1, blob = saved
    n = len(keys)
    (tmp_path / STORE).write_bytes(blob)
    r = run(tmp_path, requests([(OP_DEFAULTS, 0, 0.0, WRITER), (OP_REINIT, 0, 0.0, WRITER),
                                (OP_SAVE, 0, 0.0, WRITER)] + get_all(n)))
    assert [a[0] for a in r["acks"][:3]] == [R_PENDING, R_OK, R_WRITE]
    assert values(r["acks"][3:]) == values(r1["acks"][:n])  # the product, every entry
    r2 = run(tmp_path, ["# store"] + requests(get_all(n)))
    assert r2["store"][0]["boot"] == "ok" and r2["store"][0]["fallbacks"] == "0"
    assert values(r2["acks"]) == values(r1["acks"][:n])
