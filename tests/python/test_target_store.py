"""The board's configuration store under qemu: the mps2hil image (the Cortex-M port
over the replay board) with its flash sector emulated in RAM (erased 0xFF, programming
only clears bits) and kept in satmd_store.bin in qemu's working directory between runs,
so a second qemu run of the same image in the same directory is a reboot.

The configuration requests are test entries of the replay file ("# config SENDER OP
INDEX VALUEBITS", "# getall", "# store": firmware/port/cortexm/mps2_hil/board_mps2_store.c)
served between two steps through port_cm_config, the function the CAN receive path calls
(the image takes writes from sender 1 only, SATMD_WRITER_ID; GETs come as sender 0).

Shown: save -> reboot -> exactly the saved configuration, every table entry, and the
loop runs on it; a block that is corrupt, of another format version or written by a
build with another parameter table is refused at boot, the product configuration runs
and the board reports the status and the fallback; a write that fails (programmed
without its erase) is answered as failed, counted, and the next boot falls back.
"""
import pathlib
import struct
import subprocess
import zlib

import pytest

from test_target import ARM, BUILD, QEMU, built  # noqa: F401 (fixture)

STORE = "satmd_store.bin"
SECTOR = 4096
OP_GET, OP_SET, OP_SAVE, OP_LOAD, OP_DEFAULTS, OP_REINIT = 0, 1, 2, 3, 4, 5
R_OK, R_PENDING, R_WRITE, R_UNKNOWN, R_RANGE, R_STORE, R_SENDER = 0, 1, 2, 3, 4, 5, 9
# changes of run 1: online entries apply at once, the others are staged until REINIT
ONLINE = {"w_per_s": 42.5, "cmd_on_V": 8.25, "cmd_passive_V": 4.5}
STAGED = {"stale_limit": 7.0, "auto_rc": 1.1, "hp_order": 3.0, "auto_lambda": 0.999}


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


def run(d, lines, frames=""):
    (d / "hil_frames.log").write_text("".join(ln + "\n" for ln in lines) + frames)
    r = subprocess.run(QEMU[:-3] + ["-kernel", str(ARM / "satmd-mps2hil.elf")], cwd=d,
                       stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    out = {"cfg": [], "acks": [], "writes": [], "store": [], "cmds": []}
    for ln in r.stdout.splitlines():
        w = ln.split()
        if ln.startswith("# cfg "):
            out["cfg"].append(int(w[3], 16))
        elif ln.startswith("# config-ack "):
            out["acks"].append((int(w[2]), int(w[3]), int(w[4]), int(w[5], 16)))
        elif ln.startswith("# store-write "):
            out["writes"].append(dict(kv.split("=") for kv in w[2:]))
        elif ln.startswith("# store "):
            out["store"].append(dict(kv.split("=") for kv in w[2:]))
        elif ln.startswith("080#"):
            d8 = bytes.fromhex(ln[4:])
            out["cmds"].append((int.from_bytes(d8[2:4], "little") * 1e-3, d8[7]))
    return out


def cfg_line(op, index=0, value=0.0, sender=1):
    return f"# config {sender} {op} {index} {f32bits(value):08X}"


@pytest.fixture(scope="module")
def saved(table, tmp_path_factory):
    """run 1 on an empty store: product defaults, the changes, REINIT, SAVE"""
    keys, _ = table
    d = tmp_path_factory.mktemp("store")
    ix = {k: i for i, k in enumerate(keys)}
    lines = ["# store", "# getall"]
    lines += [cfg_line(OP_SET, ix[k], v) for k, v in {**ONLINE, **STAGED}.items()]
    lines += [cfg_line(OP_SET, ix["w_per_s"], -1.0),      # refused: below its range
              cfg_line(OP_SET, len(keys), 1.0),          # refused: no such entry
              cfg_line(OP_SET, ix["w_per_s"], 99.0, sender=2),  # refused: the image's writer is 1
              cfg_line(OP_REINIT), cfg_line(OP_SAVE), "# getall", "# store"]
    return d, run(d, lines), (d / STORE).read_bytes()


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
    before, after = r1["cfg"][:n], r1["cfg"][n:]
    assert len(before) == n and len(after) == n and n >= 40
    # what runs without a block is the product configuration, every numeric entry
    assert {k: before[keys.index(k)] for k in product} == product
    ix = {k: i for i, k in enumerate(keys)}
    acks = r1["acks"]
    assert [a[2] for a in acks[:len(ONLINE)]] == [R_OK] * len(ONLINE)
    assert [a[2] for a in acks[len(ONLINE):len(ONLINE) + len(STAGED)]] == [R_PENDING] * len(STAGED)
    assert acks[-5][2] == R_RANGE and acks[-5][1] == ix["w_per_s"]
    assert acks[-4][2] == R_UNKNOWN
    assert acks[-3][2] == R_SENDER and acks[-3][3] == f32bits(ONLINE["w_per_s"])
    assert acks[-2][:3] == (OP_REINIT, 0, R_OK)
    assert acks[-1][:3] == (OP_SAVE, 0, R_WRITE)
    # the block went out once, with the damper at the product's fail-safe level (5 V)
    size = 16 + 4 * n
    assert r1["writes"] == [{"bytes": str(size), "damper_mV": "5000", "ok": "1"}]
    assert after == expected_saved(keys, before)
    assert r1["store"][1]["saves"] == "1" and r1["store"][1]["failures"] == "0"
    # the sector: the block (satmd/ctl_store.h), the rest erased
    assert len(blob) == SECTOR
    magic, version, count = struct.unpack_from("<4sHH", blob, 0)
    assert (magic, version, count) == (b"SATC", 1, n)
    assert struct.unpack_from("<I", blob, size - 4)[0] == zlib.crc32(blob[:size - 4])
    assert list(struct.unpack_from(f"<{n}I", blob, 12)) == after
    assert blob[size:] == b"\xff" * (SECTOR - size)


def test_reboot_loads_the_saved_configuration_and_runs_it(table, saved, tmp_path):
    keys, _ = table
    _, r1, blob = saved
    n = len(keys)
    (tmp_path / STORE).write_bytes(blob)
    frames = subprocess.run([str(BUILD / "bin" / "satmd-hil-frames")], capture_output=True,
                            text=True, check=True, timeout=60).stdout
    r2 = run(tmp_path, ["# store", "# getall"], frames)
    assert r2["store"][0] == {"boot": "ok", "fallbacks": "0", "saves": "0", "failures": "0"}
    assert r2["cfg"] == r1["cfg"][n:]  # every table entry, bit for bit
    # and the loop ran on it: every sample answered, the ON level is the saved 8.25 V
    on = [v for v, flags in r2["cmds"] if flags & 0x01]
    print(f"\nstored configuration: {len(r2['cmds'])} commands, {len(on)} ON steps, "
          f"levels {sorted(set(round(v, 3) for v, _ in r2['cmds']))[:8]}")
    assert len(r2["cmds"]) == 1500
    assert on and all(abs(v - 8.25) < 1e-9 for v in on)
    # the same replay without the block: the product's 10 V
    (tmp_path / "none").mkdir()
    r0 = run(tmp_path / "none", [], frames)
    on0 = [v for v, flags in r0["cmds"] if flags & 0x01]
    assert len(r0["cmds"]) == 1500 and on0 and all(abs(v - 10.0) < 1e-9 for v in on0)
    assert (tmp_path / STORE).read_bytes() == blob  # booting does not write


def _flip(blob, off):
    b = bytearray(blob)
    b[off] ^= 0x01
    return bytes(b)


@pytest.mark.parametrize("case,status", [
    ("value byte flipped", "crc"),
    ("crc byte flipped", "crc"),
    ("version 2", "version"),
    ("layout fingerprint of another table", "layout"),
    ("entry count of another table", "layout"),
    ("erased sector", "empty"),
])
def test_refused_block_boots_product_with_status(table, saved, tmp_path, case, status):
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
    r = run(tmp_path, ["# store", "# getall"])
    assert r["store"][0] == {"boot": status, "fallbacks": "1", "saves": "0", "failures": "0"}
    assert r["cfg"] == r1["cfg"][:n]  # the product configuration, every entry
    assert r["cfg"] != r1["cfg"][n:]
    assert {k: r["cfg"][keys.index(k)] for k in product} == product


def test_failed_write_is_answered_counted_and_next_boot_falls_back(table, saved, tmp_path):
    keys, _ = table
    _, r1, blob = saved
    n = len(keys)
    (tmp_path / STORE).write_bytes(blob)
    ix = keys.index("w_per_s")
    # a program over the old block without its erase: the emulated flash refuses the bits
    # that would go from 0 to 1, as a flash sector does
    r = run(tmp_path, [cfg_line(OP_SET, ix, 77.0), "# store-fault skip-erase",
                       cfg_line(OP_SAVE), "# store"])
    assert r["acks"][0][2] == R_OK and r["acks"][1][:3] == (OP_SAVE, 0, R_STORE)
    assert r["writes"] == [{"bytes": str(16 + 4 * n), "damper_mV": "5000", "ok": "0"}]
    assert r["store"][0] == {"boot": "ok", "fallbacks": "0", "saves": "0", "failures": "1"}
    assert (tmp_path / STORE).read_bytes() != blob
    r2 = run(tmp_path, ["# store", "# getall"])
    assert r2["store"][0]["boot"] != "ok" and r2["store"][0]["fallbacks"] == "1"
    assert r2["cfg"] == r1["cfg"][:n]
    # a good write afterwards (erase first) brings the store back
    r3 = run(tmp_path, [cfg_line(OP_SET, ix, 77.0), cfg_line(OP_SAVE), "# store"])
    assert r3["acks"][1][2] == R_WRITE and r3["store"][0]["saves"] == "1"
    r4 = run(tmp_path, ["# store", "# getall"])
    assert r4["store"][0]["boot"] == "ok" and r4["cfg"][ix] == f32bits(77.0)
