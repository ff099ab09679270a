/*
 * satmd CAN codec: the frames of msgs/satmd.dbc, in C, for both ends.
 *
 * Pure C99 like the core (no I/O, no heap, float only) and independent of
 * it: the controller's ports, the emulator and the golden vectors all encode
 * and decode through this one codec (firmware/wire/src), so the wire is typed
 * once here and described once in the DBC, whose identifiers, enums and
 * signal layout this header takes from satmd/can_wire_db.h, generated from
 * the DBC at build time; tests/python/test_can_codec.py checks the codec
 * against the DBC read by cantools.
 *
 * Wire rules (see the DBC's comments):
 *   - classic CAN, 11-bit identifiers, DLC 8, little-endian signals;
 *   - AUTOSAR E2E Profile 2 on every frame: data[0] = CRC-8/AUTOSAR
 *     (poly 0x2F, init 0xFF, xor-out 0xFF) over data[1..7] then the Data ID,
 *     data[1] bits 0..3 = alive counter, Data ID = data_id_base + counter;
 *   - a sample is RIG_ACCEL, RIG_LVDT, RIG_EXC, RIG_SYNC, all four carrying
 *     counter = seq mod 16; RIG_SYNC completes it;
 *   - scaled signals round to nearest (ties to even) in float and saturate at
 *     their range; NaN/Inf travels as the raw INVALID marker and decodes to
 *     NaN, so the core's input check rejects it.
 *
 * Layers: canc_encode()/canc_decode() are stateless (identifier, DLC, CRC,
 * scaling; can_codec.c, the database can_db.c). canc_rx_accept() (can_rx.c) adds the receiver's per-message alive-counter
 * check and the counters. canc_sample_feed() groups accepted sensor frames
 * into one sample.
 */
#ifndef SATMD_CAN_CODEC_H
#define SATMD_CAN_CODEC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* the identifiers, CANC_DLC, canc_msg_t, canc_counter_idx_t, every signal's place and
 * scaling and the payloads (canc_cmd_t ... canc_change_t: a field per signal, named as in
 * the DBC; canc_msg_data_t: which message, its alive counter, its payload), generated
 * from msgs/satmd.dbc at build time (tools/satmd_tools/bus/gen_wire.py) */
#include "satmd/can_wire_db.h"

#define CANC_COUNTER_MOD 16u

typedef enum {
    CANC_OK = 0,
    CANC_E_UNKNOWN_ID = 1, /* identifier not in the database */
    CANC_E_DLC = 2,        /* DLC other than 8 */
    CANC_E_CRC = 3,        /* E2E CRC mismatch */
    CANC_E_REPEATED = 4,   /* alive counter equal to the previous one (stale) */
    CANC_E_SEQUENCE = 5,   /* alive counter jumped more than max_delta */
    CANC_W_CLAMPED = 6,    /* encode: a value was outside its range and saturated */
    CANC_W_INVALID = 7     /* encode: a NaN/Inf value was sent as INVALID */
} canc_status_t;

/* A classic CAN frame as the codec sees it (the port maps its own type). */
typedef struct {
    uint32_t id;  /* 11-bit identifier */
    uint8_t dlc;  /* 0..8 */
    uint8_t data[8];
} canc_frame_t;

/* sync_flags of RIG_SYNC */
#define CANC_SYNC_LOCKSTEP 0x1u
#define CANC_SYNC_LAST 0x2u

/* CTRL_CMD / CTRL_STATUS mode */
#define CANC_MODE_FIXED_RATE 0u
#define CANC_MODE_LOCKSTEP 1u

/* CTRL_PARAM_ACK result (0 .. 3: values of ctl_status_t) and CTRL_CONFIG_ACK
 * result (0 .. 9: values of ctl_cfg_result_t) share the refusals from 8 on */
#define CANC_PARAM_ACCEPTED 0u
#define CANC_PARAM_RANGE 2u
#define CANC_PARAM_UNKNOWN 3u
#define CANC_RESULT_DENIED 8u     /* writes are disabled on this controller */
#define CANC_RESULT_SENDER 9u     /* the sender is not the authorised writer */
#define CANC_RESULT_SUPERSEDED 10u /* OP_PARAM: a newer request for the parameter replaced it */
#define CANC_RESULT_FULL 11u      /* the request queue was full */

/* CTRL_CONFIG_ACK index when no entry is named */
#define CANC_INDEX_NONE 255u

/* CTRL_PARAM_CHANGE part */
#define CANC_CHANGE_OLD 0u
#define CANC_CHANGE_NEW 1u

/* the requester byte of the operator frames and their answers: sender id
 * 1 .. 15 (0 anonymous) in bits 0..3, the request's token in bits 4..7 */
#define CANC_SENDER_MAX 15u

/* ---- database ------------------------------------------------------------ */
typedef struct {
    uint32_t id;
    const char *name;      /* as in the DBC */
    uint8_t data_id_base;  /* E2E Profile 2 DataIDList[c] = base + c */
    uint16_t cycle_ms;     /* 0: event */
} canc_msg_info_t;

/* NULL for an out-of-range msg. */
const canc_msg_info_t *canc_msg_info(canc_msg_t msg);
/* CANC_MSG_COUNT for an unknown identifier. */
canc_msg_t canc_msg_from_id(uint32_t id);
/* Name of a counter index, for messages and telemetry. */
const char *canc_counter_name(canc_counter_idx_t idx);

/* The E2E Profile 2 CRC of a payload (data[1..len-1], then data_id). */
uint8_t canc_e2e_p2_crc(const uint8_t *data, size_t len, uint8_t data_id);

/* ---- stateless encode / decode -------------------------------------------- */
/* Fill *f (id, dlc 8, payload, counter, CRC). Returns CANC_OK, a warning
 * (CANC_W_CLAMPED / CANC_W_INVALID: the frame is still valid) or
 * CANC_E_UNKNOWN_ID for a bad m->msg (f left with dlc 0). */
canc_status_t canc_encode(const canc_msg_data_t *m, canc_frame_t *f);

/* Identifier, DLC, CRC, then the payload into *m. No counter check. */
canc_status_t canc_decode(const canc_frame_t *f, canc_msg_data_t *m);

/* An operator frame (OP_PARAM .. CTRL_PARAM_CHANGE) into m->msg and its payload: hi the
 * high nibble's signal (result / op / part; none in OP_PARAM), b2 byte 2's (param /
 * index), the requester, the value. The counter is left alone. */
void canc_operator_fill(canc_msg_data_t *m, canc_msg_t msg, uint8_t hi, uint8_t b2,
                        uint8_t sender, uint8_t token, float value);

/* ---- receiver ------------------------------------------------------------ */
typedef struct {
    uint32_t rx_ok;         /* frames accepted */
    uint32_t rx_crc;        /* rejected: CRC */
    uint32_t rx_repeated;   /* rejected: counter repeated */
    uint32_t rx_sequence;   /* rejected: counter jump > max_delta (then resynchronised) */
    uint32_t rx_dlc;        /* rejected: DLC */
    uint32_t rx_unknown_id; /* rejected: identifier */
    uint32_t rx_lost;       /* frames missing by counter gaps of accepted frames */
    uint32_t rx_invalid;    /* accepted signals that carried INVALID (decoded as NaN) */
} canc_rx_counters_t;

typedef struct {
    uint8_t max_delta;                 /* 1 .. 15: largest accepted counter step (Profile 2 MaxDeltaCounter) */
    bool have_last[CANC_MSG_COUNT];
    uint8_t last_counter[CANC_MSG_COUNT];
    canc_rx_counters_t counters;
} canc_rx_t;

/* The MaxDeltaCounter every satmd receiver uses (controller, rig, board):
 * up to two frames of a message may be lost between two accepted ones. */
#define CANC_MAX_DELTA 3u

/* max_delta outside 1..15 is taken as CANC_MAX_DELTA. */
void canc_rx_init(canc_rx_t *rx, uint8_t max_delta);

/* Decode + alive-counter check + counting. On CANC_OK *m is the message;
 * on anything else the frame is rejected (and counted). */
canc_status_t canc_rx_accept(canc_rx_t *rx, const canc_frame_t *f, canc_msg_data_t *m);

/* ---- sample assembly ----------------------------------------------------- */
typedef struct {
    uint32_t seq;
    uint8_t sync_flags;
    uint8_t have; /* bit 0 accel, 1 lvdt, 2 exc: frames of this sample present */
    canc_accel_t accel;
    canc_lvdt_t lvdt;
    canc_exc_t exc;
} canc_sample_t;

typedef struct {
    canc_sample_t cur;    /* being assembled */
    uint8_t cur_counter[3];
    bool cur_valid[3];
    uint32_t complete;    /* samples with all four frames */
    uint32_t incomplete;  /* RIG_SYNC without all matching frames */
} canc_sample_rx_t;

void canc_sample_init(canc_sample_rx_t *s);

/* Feed one accepted message. Returns true when it was a RIG_SYNC: *out is
 * then the sample (out->have == 0x7 when complete; missing parts are NaN). */
bool canc_sample_feed(canc_sample_rx_t *s, const canc_msg_data_t *m, canc_sample_t *out);

/* The four frames of one sample (accel, lvdt, exc, sync), counter = seq mod 16.
 * Returns the worst status of the four encodes. */
canc_status_t canc_encode_sample(const canc_sample_t *s, canc_frame_t f[4]);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CAN_CODEC_H */
