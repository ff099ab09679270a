"""Generate the C codec's database from msgs/satmd.dbc: satmd/can_wire_db.h.

    python3 tools/satmd_tools/bus/gen_wire.py msgs/satmd.dbc OUT/satmd/can_wire_db.h

Run by the build (firmware/wire/CMakeLists.txt, mk/arm.mk) whenever the DBC or this file
changes; not committed. Identifiers, DLC, enums, database rows, the payload structs and
per signal its place and scaling as constants, so that can_codec.c packs with literals. A
DBC the C codec cannot pack (a signal neither whole bytes on a byte boundary nor a nibble,
a scale that is not 1/N, a DLC other than 8) is refused with a one-line error.
"""

from __future__ import annotations

import os
import re
import sys

if __package__ in (None, ""):  # run as a script by the build
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    from satmd_tools.bus import can_wire  # noqa: E402
else:
    from . import can_wire


class GenError(ValueError):
    pass


def _c_int(v: int, wide: bool) -> str:
    return f"{v}L" if not wide else f"{v}LL"


def _c_mask(length: int) -> str:
    m = (1 << length) - 1
    return f"0x{m:X}u" if length <= 32 else f"0x{m:X}ull"


def _signal_lines(m, s) -> list:
    p = f"CANC_{m.name}_{s.name}"
    at, shift = divmod(s.start, 8)
    whole = shift == 0 and s.length % 8 == 0
    if not whole and not (s.length == 4 and shift in (0, 4)):
        raise GenError(f"{m.name}.{s.name}: {s.length} bits at bit {s.start}; the C codec "
                       "packs whole bytes on a byte boundary or 4-bit fields on a nibble")
    out = [f"#define {p}_AT {at}u", f"#define {p}_SHIFT {shift}u"]
    out.append(f"#define {p}_BYTES {s.length // 8}u" if whole else f"#define {p}_MASK {_c_mask(s.length)}")
    if whole and not s.is_float:
        out.append(f"#define {p}_MASK {_c_mask(s.length)}")
    if s.scale != 1.0 and not s.is_float:
        inv = round(1.0 / s.scale)
        if abs(inv * s.scale - 1.0) > 1e-12 or inv >= 1 << 24 and inv % 2 ** 8:
            raise GenError(f"{m.name}.{s.name}: scale {s.scale:g} is not 1/N with N exact in float")
        if s.offset != 0.0:
            raise GenError(f"{m.name}.{s.name}: offset {s.offset:g}; the C codec has none")
        wide = s.length > 31
        out += [f"#define {p}_INV {inv}.0f",
                f"#define {p}_RAW_MIN ({_c_int(round(s.minimum * inv), wide)})",
                f"#define {p}_RAW_MAX {_c_int(round(s.maximum * inv), wide)}"]
        invalid = [k for k, v in s.choices.items() if v == "INVALID"]
        if invalid:
            out.append(f"#define {p}_RAW_INVALID ({_c_int(invalid[0], wide)})")
    return out


def _comment(text: str) -> str:
    return text.replace("*/", "* /")


# the C payload of each message: its member of canc_msg_data_t.u and its type
PAYLOADS = {"CTRL_CMD": ("cmd", "canc_cmd_t"), "RIG_ACCEL": ("accel", "canc_accel_t"),
            "RIG_LVDT": ("lvdt", "canc_lvdt_t"), "RIG_EXC": ("exc", "canc_exc_t"),
            "RIG_SYNC": ("sync", "canc_sync_t"), "RIG_TIME": ("time", "canc_time_t"),
            "CTRL_STATUS": ("status", "canc_status_msg_t"),
            "CTRL_COUNTERS": ("counter", "canc_counter_t"), "OP_PARAM": ("param", "canc_param_t"),
            "CTRL_PARAM_ACK": ("ack", "canc_param_ack_t"), "OP_CONFIG": ("config", "canc_config_t"),
            "CTRL_CONFIG_ACK": ("config_ack", "canc_config_ack_t"),
            "CTRL_PARAM_CHANGE": ("change", "canc_change_t")}


def _c_type(s) -> tuple:
    """(C type, size): float for IEEE or scaled signals, else the narrowest unsigned of
    8, 32 or 64 bits"""
    if s.is_float or s.scale != 1.0:
        return "float", 4
    return ("uint8_t", 1) if s.length <= 8 else ("uint32_t", 4) if s.length <= 32 else ("uint64_t", 8)


def _payload_lines(m) -> list:
    """typedef of m's payload: its signals but E2E, reserved and the multiplexed ones (one
    field "value" for those), widest first, otherwise in DBC order"""
    if m.name not in PAYLOADS:
        raise GenError(f"{m.name}: no C payload named for it (gen_wire.PAYLOADS)")
    sigs = [s for s in m.signals if s.name not in can_wire.E2E and s.name != "reserved"
            and s.mux is None]
    fields = [(s.name, *_c_type(s), s) for s in sigs]
    muxed = [s for s in m.signals if s.mux is not None]
    if muxed:
        fields.append(("value", *_c_type(muxed[0]), None))
    fields.sort(key=lambda f: -f[2])  # stable: DBC order among equal widths
    out = ["typedef struct {"]
    for name, ctype, _, s in fields:
        if s is None:
            note = "the multiplexed signal the index selects"
        else:
            note = (f"{s.unit}, " if s.unit else "") + f"{s.minimum:.10g} .. {s.maximum:.10g}"
            note += f", step {s.scale:g}" if s.scale != 1.0 and not s.is_float else ""
        out.append(f"    {ctype} {name}; /* {_comment(note)} */")
    return out + [f"}} {PAYLOADS[m.name][1]};"]


def generate(db: can_wire.Db, src: str) -> str:
    msgs = list(db.messages.values())
    bad = [m.name for m in msgs if m.dlc != 8 or m.id >= 0x800]
    if bad:
        raise GenError(f"{', '.join(bad)}: DLC other than 8 or not an 11-bit identifier")
    counters = db.messages["CTRL_COUNTERS"]
    cnt = sorted((s for s in counters.signals if s.mux is not None), key=lambda s: s.mux)
    if [s.mux for s in cnt] != list(range(len(cnt))):
        raise GenError("CTRL_COUNTERS: the multiplexed counters are not indices 0 .. N-1")
    L = ["/*",
         f" * The CAN database of {src}, generated by tools/satmd_tools/bus/gen_wire.py at",
         " * build time: do not edit, not committed. Included by satmd/can_codec.h.",
         " */",
         "#ifndef SATMD_CAN_WIRE_DB_H", "#define SATMD_CAN_WIRE_DB_H", "",
         "#define CANC_DLC 8u", "", "/* identifiers (11-bit) */"]
    L += [f"#define CANC_ID_{m.name} 0x{m.id:03X}u" for m in msgs]
    L += ["", "typedef enum {"]
    L += [f"    CANC_MSG_{m.name}{' = 0' if i == 0 else ''}," for i, m in enumerate(msgs)]
    L += ["    CANC_MSG_COUNT", "} canc_msg_t;", "",
          "/* CTRL_COUNTERS indices (its multiplexed signals) */", "typedef enum {"]
    L += [f"    CANC_CNT_{s.name.upper()}{' = 0' if i == 0 else ''},"
          + (f" /* {_comment(s.comment)} */" if s.comment else "") for i, s in enumerate(cnt)]
    L += ["    CANC_CNT_COUNT", "} canc_counter_idx_t;", "",
          "/* the database rows: X(identifier, name, E2E Data ID base, cycle time [ms], 0: event) */",
          "#define CANC_DB_MESSAGES(X) \\"]
    L += [f"    X(CANC_ID_{m.name}, \"{m.name}\", 0x{m.data_id_base:02X}u, {m.cycle_ms}u) \\"
          for m in msgs]
    L += ["", "/* the counter names, in index order */", "#define CANC_DB_COUNTERS(X) \\"]
    L += [f"    X(\"{s.name}\") \\" for s in cnt]
    L += ["", "/* signals: CANC_<message>_<signal>_ AT first byte, SHIFT bit in it, BYTES (whole",
          " * bytes) or MASK (4-bit field); scaled ones INV (raw = value * INV), RAW_MIN / RAW_MAX,",
          " * RAW_INVALID (the raw INVALID marker) */"]
    for m in msgs:
        for s in m.signals:
            if s.name in can_wire.E2E or s.mux is not None:
                continue
            L += _signal_lines(m, s)
    # every counter shares one place (the multiplexed value)
    L += _signal_lines(counters, can_wire.Signal(**{**cnt[0].__dict__, "name": "value"}))
    L += ["", "/* the payloads: a field per signal (unit, range, step), and any one message",
          " * (uint8_t ...: satmd/can_codec.h includes stdint.h first) */", ""]
    for m in msgs:
        L += _payload_lines(m) + [""]
    L += ["typedef struct {", "    canc_msg_t msg;", "    uint8_t counter; /* 0 .. 15 */", "    union {"]
    L += [f"        {PAYLOADS[m.name][1]} {PAYLOADS[m.name][0]};" for m in msgs]
    L += ["    } u;", "} canc_msg_data_t;", "", "#endif /* SATMD_CAN_WIRE_DB_H */", ""]
    return "\n".join(L)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: gen_wire.py DBC OUT.h", file=sys.stderr)
        return 2
    dbc, out = argv
    try:
        text = generate(can_wire.load_db(dbc), os.path.basename(os.path.dirname(os.path.abspath(dbc)))
                        + "/" + os.path.basename(dbc))
    except (can_wire.WireError, GenError) as e:
        print(f"gen_wire: {dbc}: {e}", file=sys.stderr)
        return 1
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    tmp = out + ".tmp"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, out)  # whole or not at all: a parallel compile never reads half of it
    return 0


if __name__ == "__main__":
    sys.exit(main())
