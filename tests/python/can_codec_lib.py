"""ctypes mirror of satmd/can_codec.h for the codec tests (test_can_codec.py,
test_can_config_frames.py): the structures (the payloads as satmd/can_wire_db.h generates
them: widest field first, otherwise in DBC order), the message and counter names in codec
order (read from the DBC), the C payload field of every DBC signal, and encode/decode helpers."""

import ctypes
import os
import struct

from satmd_tools.bus import can_wire

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DBC = os.path.join(ROOT, "msgs", "satmd.dbc")
BUILD = os.environ.get("SATMD_BUILD", os.path.join(ROOT, "build"))
LIB = os.path.join(BUILD, "lib", "libsatmd_can_codec.so")

class Frame(ctypes.Structure):
    _fields_ = [("id", ctypes.c_uint32), ("dlc", ctypes.c_uint8), ("data", ctypes.c_uint8 * 8)]


class Cmd(ctypes.Structure):
    _fields_ = [("cmd_V", ctypes.c_float), ("seq", ctypes.c_uint32), ("mode", ctypes.c_uint8),
                ("flags", ctypes.c_uint8)]


class TwoF(ctypes.Structure):  # accel / lvdt / exc: two floats in DBC order
    _fields_ = [("a", ctypes.c_float), ("b", ctypes.c_float)]


class Sync(ctypes.Structure):
    _fields_ = [("seq", ctypes.c_uint32), ("sync_flags", ctypes.c_uint8)]


class Time(ctypes.Structure):
    _fields_ = [("rig_time_us", ctypes.c_uint64)]


class Status(ctypes.Structure):
    _fields_ = [("w_per_s", ctypes.c_float), ("mode", ctypes.c_uint8), ("law", ctypes.c_uint8),
                ("flags", ctypes.c_uint8)]


class Counter(ctypes.Structure):
    _fields_ = [("value", ctypes.c_uint32), ("index", ctypes.c_uint8)]


class Param(ctypes.Structure):
    _fields_ = [("value", ctypes.c_float), ("param", ctypes.c_uint8), ("sender", ctypes.c_uint8),
                ("token", ctypes.c_uint8)]


class Ack(ctypes.Structure):
    _fields_ = [("value", ctypes.c_float), ("result", ctypes.c_uint8), ("param", ctypes.c_uint8),
                ("sender", ctypes.c_uint8), ("token", ctypes.c_uint8)]


class Config(ctypes.Structure):  # canc_config_t, canc_config_ack_t, canc_change_t alike
    _fields_ = [("value", ctypes.c_float), ("first", ctypes.c_uint8), ("index", ctypes.c_uint8),
                ("sender", ctypes.c_uint8), ("token", ctypes.c_uint8)]


class U(ctypes.Union):
    _fields_ = [("cmd", Cmd), ("two", TwoF), ("sync", Sync), ("time", Time), ("status", Status),
                ("counter", Counter), ("param", Param), ("ack", Ack), ("config", Config)]


class Msg(ctypes.Structure):
    _fields_ = [("msg", ctypes.c_int), ("counter", ctypes.c_uint8), ("u", U)]


class MsgInfo(ctypes.Structure):
    _fields_ = [("id", ctypes.c_uint32), ("name", ctypes.c_char_p), ("data_id_base", ctypes.c_uint8),
                ("cycle_ms", ctypes.c_uint16)]


class RxCounters(ctypes.Structure):
    _fields_ = [(n, ctypes.c_uint32) for n in
                ("rx_ok", "rx_crc", "rx_repeated", "rx_sequence", "rx_dlc", "rx_unknown_id",
                 "rx_lost", "rx_invalid")]


_WIRE = can_wire.load_db(DBC)
N_MSG = len(_WIRE.messages)


class Rx(ctypes.Structure):
    _fields_ = [("max_delta", ctypes.c_uint8), ("have_last", ctypes.c_bool * N_MSG),
                ("last_counter", ctypes.c_uint8 * N_MSG), ("counters", RxCounters)]


class Sample(ctypes.Structure):
    _fields_ = [("seq", ctypes.c_uint32), ("sync_flags", ctypes.c_uint8), ("have", ctypes.c_uint8),
                ("accel", TwoF), ("lvdt", TwoF), ("exc", TwoF)]


class SampleRx(ctypes.Structure):
    _fields_ = [("cur", Sample), ("cur_counter", ctypes.c_uint8 * 3), ("cur_valid", ctypes.c_bool * 3),
                ("complete", ctypes.c_uint32), ("incomplete", ctypes.c_uint32)]


OK, E_UNKNOWN_ID, E_DLC, E_CRC, E_REPEATED, E_SEQUENCE, W_CLAMPED, W_INVALID = range(8)
# codec order is the DBC's (satmd/can_wire_db.h is generated from it)
MSG_NAMES = list(_WIRE.messages)
COUNTER_NAMES = [s.name for s in sorted((s for s in _WIRE.messages["CTRL_COUNTERS"].signals
                                         if s.mux is not None), key=lambda s: s.mux)]

_REQ = [("config", "index", "index"), ("config", "sender", "sender"), ("config", "token", "token"),
        ("config", "value", "value")]

# C payload field -> DBC signal, per message
FIELDS = {
    "CTRL_CMD": [("cmd", "cmd_V", "cmd_V"), ("cmd", "seq", "seq"), ("cmd", "mode", "mode"),
                 ("cmd", "flags", "flags")],
    "RIG_ACCEL": [("two", "a", "accel_primary_mps2"), ("two", "b", "accel_aux_mps2")],
    "RIG_LVDT": [("two", "a", "lvdt_primary_m"), ("two", "b", "lvdt_rel_m")],
    "RIG_EXC": [("two", "a", "accel_shaker_mps2"), ("two", "b", "force_N")],
    "RIG_SYNC": [("sync", "seq", "seq"), ("sync", "sync_flags", "sync_flags")],
    "RIG_TIME": [("time", "rig_time_us", "rig_time_us")],
    "CTRL_STATUS": [("status", "mode", "mode"), ("status", "law", "law"),
                    ("status", "flags", "flags"), ("status", "w_per_s", "w_per_s")],
    "CTRL_COUNTERS": [("counter", "index", "index")],  # + the multiplexed value, below
    "OP_PARAM": [("param", "param", "param"), ("param", "sender", "sender"),
                 ("param", "token", "token"), ("param", "value", "value")],
    "CTRL_PARAM_ACK": [("ack", "param", "param"), ("ack", "result", "result"),
                       ("ack", "sender", "sender"), ("ack", "token", "token"),
                       ("ack", "value", "value")],
    "OP_CONFIG": [("config", "first", "op")] + _REQ,
    "CTRL_CONFIG_ACK": [("config", "first", "result")] + _REQ,
    "CTRL_PARAM_CHANGE": [("config", "first", "part")] + _REQ,
}


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def data_id(db, msg, counter):
    return (msg.dbc.attributes["E2EDataIDBase"].value + counter) & 0xFF


def c_encode(lib, idx, counter, values):
    m = Msg(msg=idx, counter=counter)
    for sub, field, sig in FIELDS[MSG_NAMES[idx]]:
        if sig in values:
            setattr(getattr(m.u, sub), field, values[sig])
    if MSG_NAMES[idx] == "CTRL_COUNTERS":
        m.u.counter.value = values[COUNTER_NAMES[values["index"]]]
    f = Frame()
    st = lib.canc_encode(ctypes.byref(m), ctypes.byref(f))
    return st, f


def c_decode(lib, payload, can_id, dlc=8):
    f = Frame(id=can_id, dlc=dlc)
    for i, b in enumerate(payload[:8]):
        f.data[i] = b
    m = Msg()
    st = lib.canc_decode(ctypes.byref(f), ctypes.byref(m))
    return st, m


def c_values(m):
    name = MSG_NAMES[m.msg]
    out = {sig: getattr(getattr(m.u, sub), field) for sub, field, sig in FIELDS[name]}
    if name == "CTRL_COUNTERS":
        out[COUNTER_NAMES[m.u.counter.index]] = m.u.counter.value
    return out


def is_scaled(sig):
    return sig.scale != 1 or sig.is_float


def random_values(db_msg, rng, idx_for_mux=None):
    vals = {}
    for sig in db_msg.signals:
        if sig.name in ("CRC", "Counter", "reserved"):
            continue
        if sig.multiplexer_ids is not None:
            continue
        if sig.is_multiplexer:
            vals[sig.name] = idx_for_mux if idx_for_mux is not None else rng.randrange(len(COUNTER_NAMES))
            continue
        if sig.is_float:
            lo, hi = (0.0, 1e6) if sig.name == "w_per_s" else (-1e6, 1e6)
            vals[sig.name] = f32(rng.uniform(lo, hi))
        elif sig.scale != 1:
            raw = rng.randint(int(round(sig.minimum / sig.scale)), int(round(sig.maximum / sig.scale)))
            vals[sig.name] = f32((raw + rng.choice([-0.3, -0.1, 0.0, 0.2, 0.4])) * sig.scale)
        else:
            vals[sig.name] = rng.randint(int(sig.minimum), int(sig.maximum))
    if db_msg.name == "CTRL_COUNTERS":
        vals[COUNTER_NAMES[vals["index"]]] = rng.randrange(2 ** 32)
    return vals




def load(path=LIB):
    """The codec's shared library with its prototypes."""
    c = ctypes.CDLL(path)
    c.canc_encode.argtypes = [ctypes.POINTER(Msg), ctypes.POINTER(Frame)]
    c.canc_decode.argtypes = [ctypes.POINTER(Frame), ctypes.POINTER(Msg)]
    c.canc_rx_accept.argtypes = [ctypes.POINTER(Rx), ctypes.POINTER(Frame), ctypes.POINTER(Msg)]
    c.canc_rx_init.argtypes = [ctypes.POINTER(Rx), ctypes.c_uint8]
    c.canc_msg_info.restype = ctypes.POINTER(MsgInfo)
    c.canc_e2e_p2_crc.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_uint8]
    c.canc_e2e_p2_crc.restype = ctypes.c_uint8
    c.canc_sample_feed.argtypes = [ctypes.POINTER(SampleRx), ctypes.POINTER(Msg), ctypes.POINTER(Sample)]
    c.canc_sample_feed.restype = ctypes.c_bool
    c.canc_encode_sample.argtypes = [ctypes.POINTER(Sample), Frame * 4]
    c.canc_counter_name.restype = ctypes.c_char_p
    return c
