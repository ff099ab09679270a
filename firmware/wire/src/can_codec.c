/*
 * satmd CAN codec (see satmd/can_codec.h and msgs/satmd.dbc).
 *
 * Scaled signals use an integer inverse scale (raw = value * inv, value =
 * raw / inv): every scale of the DBC is 1/N, N exactly representable in
 * float, so encode is one float multiply and decode one correctly rounded
 * float divide.
 *
 * This file is the stateless layer (E2E CRC, field packing, scaling,
 * encode/decode, a sample's four frames); the database and the names are
 * can_db.c, the receiver and the sample assembly can_rx.c. Every place,
 * scale and range is the DBC's, from satmd/can_wire_db.h (generated):
 * SIG(message, signal, AT | BYTES | MASK | INV | RAW_MIN | RAW_MAX |
 * RAW_INVALID). The code below knows the shapes (which signals are 4-bit
 * fields on byte 1's or byte 3's nibbles, which share a layout); the checks
 * after the macros stop the build when the DBC moves one of them.
 */
#include "satmd/can_codec.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#define SIG(msg, sig, what) CANC_##msg##_##sig##_##what
/* a compile-time check of a shape the code below relies on */
#define WIRE_SHAPE(name, cond) typedef char wire_shape_##name[(cond) ? 1 : -1]

/* the high nibble of byte 1: CTRL_CMD / CTRL_STATUS mode, RIG_SYNC sync_flags, the
 * operator frames' op / result / part */
#define HI_NIBBLE(msg, sig) ((SIG(msg, sig, AT) == 1u) && (SIG(msg, sig, SHIFT) == 4u))
WIRE_SHAPE(hi_nibble, HI_NIBBLE(CTRL_CMD, mode) && HI_NIBBLE(CTRL_STATUS, mode) &&
                      HI_NIBBLE(RIG_SYNC, sync_flags) && HI_NIBBLE(CTRL_PARAM_ACK, result) &&
                      HI_NIBBLE(OP_CONFIG, op) && HI_NIBBLE(CTRL_CONFIG_ACK, result) &&
                      HI_NIBBLE(CTRL_PARAM_CHANGE, part));
/* RIG_ACCEL, RIG_LVDT, RIG_EXC: two 24-bit signals at the same places */
#define PAIR_A_AT SIG(RIG_ACCEL, accel_primary_mps2, AT)
#define PAIR_B_AT SIG(RIG_ACCEL, accel_aux_mps2, AT)
#define SAME_PAIR(msg, a, b) ((SIG(msg, a, AT) == PAIR_A_AT) && (SIG(msg, b, AT) == PAIR_B_AT) && \
                              (SIG(msg, a, BYTES) == 3u) && (SIG(msg, b, BYTES) == 3u))
WIRE_SHAPE(pairs, SAME_PAIR(RIG_ACCEL, accel_primary_mps2, accel_aux_mps2) &&
                  SAME_PAIR(RIG_LVDT, lvdt_primary_m, lvdt_rel_m) &&
                  SAME_PAIR(RIG_EXC, accel_shaker_mps2, force_N));
/* the operator frames: byte 2 param / index, byte 3 sender (bits 0..3) and token
 * (bits 4..7), a float value: OP_CONFIG's places, the others the same */
#define REQ_SAME(msg, b2) ((SIG(msg, b2, AT) == SIG(OP_CONFIG, index, AT)) && \
                           (SIG(msg, sender, AT) == SIG(OP_CONFIG, sender, AT)) && \
                           (SIG(msg, value, AT) == SIG(OP_CONFIG, value, AT)))
WIRE_SHAPE(requests, (SIG(OP_CONFIG, sender, AT) == SIG(OP_CONFIG, token, AT)) &&
                     (SIG(OP_CONFIG, sender, SHIFT) == 0u) && (SIG(OP_CONFIG, token, SHIFT) == 4u) &&
                     (SIG(OP_CONFIG, index, BYTES) == 1u) && (SIG(OP_CONFIG, value, BYTES) == 4u) &&
                     REQ_SAME(OP_PARAM, param) && REQ_SAME(CTRL_PARAM_ACK, param) &&
                     REQ_SAME(CTRL_CONFIG_ACK, index) && REQ_SAME(CTRL_PARAM_CHANGE, index));
#define REQ_B2_AT SIG(OP_CONFIG, index, AT)
#define REQ_SENDER_AT SIG(OP_CONFIG, sender, AT)
#define REQ_VALUE_AT SIG(OP_CONFIG, value, AT)
/* single bytes: CTRL_CMD flags, CTRL_STATUS law and flags, CTRL_COUNTERS index */
WIRE_SHAPE(bytes, (SIG(CTRL_CMD, flags, BYTES) == 1u) && (SIG(CTRL_STATUS, law, BYTES) == 1u) &&
                  (SIG(CTRL_STATUS, flags, BYTES) == 1u) && (SIG(CTRL_COUNTERS, index, BYTES) == 1u));

/* ---- E2E Profile 2 ----------------------------------------------------------- */
static uint8_t crc8_autosar_byte(uint8_t crc, uint8_t b)
{
    unsigned c = (unsigned)crc ^ (unsigned)b;
    for (unsigned i = 0u; i < 8u; ++i) {
        c = (c & 0x80u) ? ((c << 1) ^ 0x2Fu) : (c << 1);
    }
    return (uint8_t)(c & 0xFFu);
}

uint8_t canc_e2e_p2_crc(const uint8_t *data, size_t len, uint8_t data_id)
{
    uint8_t crc = 0xFFu;
    for (size_t i = 1u; i < len; ++i) {
        crc = crc8_autosar_byte(crc, data[i]);
    }
    crc = crc8_autosar_byte(crc, data_id);
    return (uint8_t)(crc ^ 0xFFu);
}

/* ---- little-endian fields ------------------------------------------------ */
static void put_u(uint8_t *d, unsigned at, unsigned nbytes, uint64_t v)
{
    for (unsigned i = 0u; i < nbytes; ++i) {
        const unsigned shift = 8u * i;
        d[at + i] = (uint8_t)((v >> shift) & 0xFFu);
    }
}

static uint64_t get_u(const uint8_t *d, unsigned at, unsigned nbytes)
{
    uint64_t v = 0u;
    for (unsigned i = 0u; i < nbytes; ++i) {
        const unsigned shift = 8u * i;
        v |= (uint64_t)d[at + i] << shift;
    }
    return v;
}

static int32_t get_s24(const uint8_t *d, unsigned at)
{
    uint32_t u = (uint32_t)get_u(d, at, 3u);
    if ((u & 0x800000u) != 0u) {
        /* two's complement by arithmetic: u < 2^24, so no out-of-range
         * unsigned -> signed conversion (implementation-defined, C99 6.3.1.3) */
        return (int32_t)u - 0x1000000;
    }
    return (int32_t)u;
}

typedef union {
    float f;
    uint32_t u;
} f32_bits_t;

static void put_f32(uint8_t *d, unsigned at, float v)
{
    f32_bits_t b;
    b.f = v;
    put_u(d, at, 4u, b.u);
}

static float get_f32(const uint8_t *d, unsigned at)
{
    f32_bits_t b;
    b.u = (uint32_t)get_u(d, at, 4u);
    return b.f;
}

/* ---- scaling ------------------------------------------------------------- */
/* the 24-bit pairs share RIG_ACCEL's raw range and INVALID marker */
#define S24_MIN SIG(RIG_ACCEL, accel_primary_mps2, RAW_MIN)
#define S24_MAX SIG(RIG_ACCEL, accel_primary_mps2, RAW_MAX)
#define S24_INVALID SIG(RIG_ACCEL, accel_primary_mps2, RAW_INVALID)
#define S24_SAME(msg, sig) ((SIG(msg, sig, RAW_MIN) == S24_MIN) && (SIG(msg, sig, RAW_MAX) == S24_MAX) && \
                            (SIG(msg, sig, RAW_INVALID) == S24_INVALID))
WIRE_SHAPE(s24_ranges, S24_SAME(RIG_ACCEL, accel_aux_mps2) && S24_SAME(RIG_LVDT, lvdt_primary_m) &&
                       S24_SAME(RIG_LVDT, lvdt_rel_m) && S24_SAME(RIG_EXC, accel_shaker_mps2) &&
                       S24_SAME(RIG_EXC, force_N));

static canc_status_t worst(canc_status_t a, canc_status_t b)
{
    return (b > a) ? b : a;
}

/* value * inv rounded to nearest, ties to even, saturated to [lo, hi];
 * NaN/Inf -> invalid. */
static int32_t to_raw(float value, float inv, int32_t lo, int32_t hi, int32_t invalid,
                      canc_status_t *st)
{
    float x;
    float fl;
    float frac;
    int32_t r;
    if (isnan(value) || isinf(value)) {
        *st = worst(*st, CANC_W_INVALID);
        return invalid;
    }
    x = value * inv;
    /* a limit value itself may land a fraction of a step outside after the
     * float multiply (a step is below float resolution at the top of the 24-bit
     * ranges): only what lies a full step beyond the limit is "clamped" */
    if (x >= (float)hi) {
        if (x >= (float)hi + 1.0f) {
            *st = worst(*st, CANC_W_CLAMPED);
        }
        return hi;
    }
    if (x <= (float)lo) {
        if (x <= (float)lo - 1.0f) {
            *st = worst(*st, CANC_W_CLAMPED);
        }
        return lo;
    }
    /* |x| < 2^24 here: the integer part and the fraction are exact in float */
    r = (int32_t)x; /* toward zero */
    fl = (float)r;
    if (fl > x) { /* negative non-integer: floor */
        r -= 1;
        fl = (float)r;
    }
    frac = x - fl; /* in [0, 1) */
    if (frac > 0.5f || (frac == 0.5f && (r & 1) != 0)) {
        r += 1;
    }
    return r;
}

static float from_raw(int32_t raw, float inv, int32_t invalid, bool *was_invalid)
{
    if (raw == invalid) {
        *was_invalid = true;
        return NAN;
    }
    return (float)raw / inv;
}

/* inverse scales of the DBC */
#define INV_ACCEL SIG(RIG_ACCEL, accel_primary_mps2, INV)
#define INV_ACCEL_AUX SIG(RIG_ACCEL, accel_aux_mps2, INV)
#define INV_LVDT SIG(RIG_LVDT, lvdt_primary_m, INV)
#define INV_LVDT_REL SIG(RIG_LVDT, lvdt_rel_m, INV)
#define INV_SHAKER SIG(RIG_EXC, accel_shaker_mps2, INV)
#define INV_FORCE SIG(RIG_EXC, force_N, INV)
#define INV_CMD SIG(CTRL_CMD, cmd_V, INV)

static void put_s24(uint8_t *d, unsigned at, int32_t v)
{
    put_u(d, at, 3u, (uint64_t)(uint32_t)v & SIG(RIG_ACCEL, accel_primary_mps2, MASK));
}

/* the two scaled 24-bit signals of RIG_ACCEL / RIG_LVDT / RIG_EXC (bytes 2..4, 5..7) */
static void put_s24_pair(uint8_t *d, float a, float inv_a, float b, float inv_b,
                         canc_status_t *st)
{
    put_s24(d, PAIR_A_AT, to_raw(a, inv_a, S24_MIN, S24_MAX, S24_INVALID, st));
    put_s24(d, PAIR_B_AT, to_raw(b, inv_b, S24_MIN, S24_MAX, S24_INVALID, st));
}

static void get_s24_pair(const uint8_t *d, float inv_a, float inv_b, float *a, float *b,
                         bool *was_invalid)
{
    *a = from_raw(get_s24(d, PAIR_A_AT), inv_a, S24_INVALID, was_invalid);
    *b = from_raw(get_s24(d, PAIR_B_AT), inv_b, S24_INVALID, was_invalid);
}

/* ---- the operator frames: byte 2, requester byte 3, float value ----------- */
static uint8_t requester(uint8_t sender, uint8_t token)
{
    return (uint8_t)((sender & 0x0Fu) | (uint8_t)((token & 0x0Fu) << 4));
}

static void put_request(uint8_t *d, uint8_t b2, uint8_t sender, uint8_t token, float value)
{
    d[REQ_B2_AT] = b2;
    d[REQ_SENDER_AT] = requester(sender, token);
    put_f32(d, REQ_VALUE_AT, value);
}

/* CTRL_PARAM_ACK, OP_CONFIG, CTRL_CONFIG_ACK and CTRL_PARAM_CHANGE carry the same signals
 * under other names (the high nibble's result / op / part, byte 2's param / index, the
 * requester, the value): their payloads have one layout, written and read here as
 * canc_config_ack_t's. OP_PARAM has no high nibble. */
#define OP_LAYOUT(t, hi, b2) \
    ((sizeof(t) == sizeof(canc_config_ack_t)) && \
     (offsetof(t, value) == offsetof(canc_config_ack_t, value)) && \
     (offsetof(t, hi) == offsetof(canc_config_ack_t, result)) && \
     (offsetof(t, b2) == offsetof(canc_config_ack_t, index)) && \
     (offsetof(t, sender) == offsetof(canc_config_ack_t, sender)) && \
     (offsetof(t, token) == offsetof(canc_config_ack_t, token)))
WIRE_SHAPE(operator_layout, OP_LAYOUT(canc_param_ack_t, result, param) &&
                            OP_LAYOUT(canc_config_t, op, index) && OP_LAYOUT(canc_change_t, part, index));

/* the high nibble of d[1] of an operator frame; clamped by the caller */
static uint8_t put_operator(const canc_msg_data_t *m, uint8_t *d)
{
    if (m->msg == CANC_MSG_OP_PARAM) {
        put_request(d, m->u.param.param, m->u.param.sender, m->u.param.token, m->u.param.value);
        return 0u;
    }
    canc_config_ack_t o;
    (void)memcpy(&o, &m->u, sizeof o);
    put_request(d, o.index, o.sender, o.token, o.value);
    return o.result;
}

void canc_operator_fill(canc_msg_data_t *m, canc_msg_t msg, uint8_t hi, uint8_t b2,
                        uint8_t sender, uint8_t token, float value)
{
    m->msg = msg;
    if (msg == CANC_MSG_OP_PARAM) {
        m->u.param.param = b2;
        m->u.param.sender = sender;
        m->u.param.token = token;
        m->u.param.value = value;
    } else {
        canc_config_ack_t o;
        o.result = hi;
        o.index = b2;
        o.sender = sender;
        o.token = token;
        o.value = value;
        (void)memcpy(&m->u, &o, sizeof o);
    }
}

static bool is_operator(canc_msg_t msg)
{
    return (msg >= CANC_MSG_OP_PARAM) && (msg <= CANC_MSG_CTRL_PARAM_CHANGE);
}

/* ---- encode -------------------------------------------------------------- */
/* The signals of m into d[2..7]; returns the high nibble of d[1] (mode / flags). */
static uint8_t put_payload(const canc_msg_data_t *m, uint8_t *d, canc_status_t *st_out)
{
    canc_status_t st = *st_out;
    uint8_t hi = 0u;
    switch (m->msg) {
    case CANC_MSG_CTRL_CMD:
        hi = m->u.cmd.mode;
        put_u(d, SIG(CTRL_CMD, cmd_V, AT), SIG(CTRL_CMD, cmd_V, BYTES),
              (uint64_t)to_raw(m->u.cmd.cmd_V, INV_CMD, SIG(CTRL_CMD, cmd_V, RAW_MIN),
                               SIG(CTRL_CMD, cmd_V, RAW_MAX), SIG(CTRL_CMD, cmd_V, RAW_INVALID),
                               &st));
        put_u(d, SIG(CTRL_CMD, seq, AT), SIG(CTRL_CMD, seq, BYTES),
              m->u.cmd.seq & SIG(CTRL_CMD, seq, MASK));
        d[SIG(CTRL_CMD, flags, AT)] = m->u.cmd.flags;
        break;
    case CANC_MSG_RIG_ACCEL:
        put_s24_pair(d, m->u.accel.accel_primary_mps2, INV_ACCEL, m->u.accel.accel_aux_mps2,
                     INV_ACCEL_AUX, &st);
        break;
    case CANC_MSG_RIG_LVDT:
        put_s24_pair(d, m->u.lvdt.lvdt_primary_m, INV_LVDT, m->u.lvdt.lvdt_rel_m, INV_LVDT_REL,
                     &st);
        break;
    case CANC_MSG_RIG_EXC:
        put_s24_pair(d, m->u.exc.accel_shaker_mps2, INV_SHAKER, m->u.exc.force_N, INV_FORCE, &st);
        break;
    case CANC_MSG_RIG_SYNC:
        hi = m->u.sync.sync_flags;
        put_u(d, SIG(RIG_SYNC, seq, AT), SIG(RIG_SYNC, seq, BYTES), m->u.sync.seq);
        break;
    case CANC_MSG_RIG_TIME:
        put_u(d, SIG(RIG_TIME, rig_time_us, AT), SIG(RIG_TIME, rig_time_us, BYTES),
              m->u.time.rig_time_us & SIG(RIG_TIME, rig_time_us, MASK));
        break;
    case CANC_MSG_CTRL_STATUS:
        hi = m->u.status.mode;
        d[SIG(CTRL_STATUS, law, AT)] = m->u.status.law;
        d[SIG(CTRL_STATUS, flags, AT)] = m->u.status.flags;
        put_f32(d, SIG(CTRL_STATUS, w_per_s, AT), m->u.status.w_per_s);
        break;
    case CANC_MSG_CTRL_COUNTERS:
        d[SIG(CTRL_COUNTERS, index, AT)] = m->u.counter.index;
        put_u(d, SIG(CTRL_COUNTERS, value, AT), SIG(CTRL_COUNTERS, value, BYTES),
              m->u.counter.value);
        break;
    default:
        if (is_operator(m->msg)) {
            hi = put_operator(m, d);
        }
        break;
    }
    *st_out = st;
    return hi;
}

canc_status_t canc_encode(const canc_msg_data_t *m, canc_frame_t *f)
{
    const canc_msg_info_t *info = canc_msg_info(m->msg);
    canc_status_t st = CANC_OK;
    uint8_t *d = &f->data[0];
    uint8_t hi_nibble;

    for (unsigned i = 0u; i < 8u; ++i) {
        d[i] = 0u;
    }
    if (info == NULL) {
        f->id = 0u;
        f->dlc = 0u;
        return CANC_E_UNKNOWN_ID;
    }
    f->id = info->id;
    f->dlc = (uint8_t)CANC_DLC;
    hi_nibble = put_payload(m, d, &st);
    if (hi_nibble > 15u) {
        hi_nibble = 15u;
        st = worst(st, CANC_W_CLAMPED);
    }
    d[1] = (uint8_t)((m->counter & 0x0Fu) | (uint8_t)(hi_nibble << 4));
    d[0] = canc_e2e_p2_crc(d, CANC_DLC, (uint8_t)(info->data_id_base + (m->counter & 0x0Fu)));
    return st;
}

/* ---- decode -------------------------------------------------------------- */
/* The signals of d[2..7] (and the high nibble hi of d[1]) into m->u; true when
 * one of them carried INVALID. */
static bool get_payload(canc_msg_t msg, const uint8_t *d, uint8_t hi, canc_msg_data_t *m)
{
    bool inv = false;
    switch (msg) {
    case CANC_MSG_CTRL_CMD:
        m->u.cmd.mode = hi;
        m->u.cmd.cmd_V = from_raw((int32_t)get_u(d, SIG(CTRL_CMD, cmd_V, AT), SIG(CTRL_CMD, cmd_V, BYTES)),
                                  INV_CMD, SIG(CTRL_CMD, cmd_V, RAW_INVALID), &inv);
        m->u.cmd.seq = (uint32_t)get_u(d, SIG(CTRL_CMD, seq, AT), SIG(CTRL_CMD, seq, BYTES));
        m->u.cmd.flags = d[SIG(CTRL_CMD, flags, AT)];
        break;
    case CANC_MSG_RIG_ACCEL:
        get_s24_pair(d, INV_ACCEL, INV_ACCEL_AUX, &m->u.accel.accel_primary_mps2,
                     &m->u.accel.accel_aux_mps2, &inv);
        break;
    case CANC_MSG_RIG_LVDT:
        get_s24_pair(d, INV_LVDT, INV_LVDT_REL, &m->u.lvdt.lvdt_primary_m, &m->u.lvdt.lvdt_rel_m,
                     &inv);
        break;
    case CANC_MSG_RIG_EXC:
        get_s24_pair(d, INV_SHAKER, INV_FORCE, &m->u.exc.accel_shaker_mps2, &m->u.exc.force_N,
                     &inv);
        break;
    case CANC_MSG_RIG_SYNC:
        m->u.sync.sync_flags = hi;
        m->u.sync.seq = (uint32_t)get_u(d, SIG(RIG_SYNC, seq, AT), SIG(RIG_SYNC, seq, BYTES));
        break;
    case CANC_MSG_RIG_TIME:
        m->u.time.rig_time_us = get_u(d, SIG(RIG_TIME, rig_time_us, AT), SIG(RIG_TIME, rig_time_us, BYTES));
        break;
    case CANC_MSG_CTRL_STATUS:
        m->u.status.mode = hi;
        m->u.status.law = d[SIG(CTRL_STATUS, law, AT)];
        m->u.status.flags = d[SIG(CTRL_STATUS, flags, AT)];
        m->u.status.w_per_s = get_f32(d, SIG(CTRL_STATUS, w_per_s, AT));
        break;
    case CANC_MSG_CTRL_COUNTERS:
        m->u.counter.index = d[SIG(CTRL_COUNTERS, index, AT)];
        m->u.counter.value = (uint32_t)get_u(d, SIG(CTRL_COUNTERS, value, AT), SIG(CTRL_COUNTERS, value, BYTES));
        break;
    default:
        if (is_operator(msg)) { /* bytes 2, 3 (the requester), 4..7 */
            canc_operator_fill(m, msg, hi, d[REQ_B2_AT],
                               (uint8_t)(d[REQ_SENDER_AT] & SIG(OP_CONFIG, sender, MASK)),
                               (uint8_t)(d[REQ_SENDER_AT] >> 4), get_f32(d, REQ_VALUE_AT));
        }
        break;
    }
    return inv;
}

canc_status_t canc_decode(const canc_frame_t *f, canc_msg_data_t *m)
{
    canc_msg_t msg = canc_msg_from_id(f->id);
    const uint8_t *d = f->data;
    uint8_t counter;
    uint8_t hi;

    if (msg == CANC_MSG_COUNT) {
        return CANC_E_UNKNOWN_ID;
    }
    if (f->dlc != CANC_DLC) {
        return CANC_E_DLC;
    }
    counter = (uint8_t)(d[1] & 0x0Fu);
    hi = (uint8_t)(d[1] >> 4);
    if (canc_e2e_p2_crc(d, CANC_DLC, (uint8_t)(canc_msg_info(msg)->data_id_base + counter)) != d[0]) {
        return CANC_E_CRC;
    }
    m->msg = msg;
    m->counter = counter;
    return get_payload(msg, d, hi, m) ? CANC_W_INVALID : CANC_OK;
}

/* ---- the four frames of one sample ---------------------------------------- */
canc_status_t canc_encode_sample(const canc_sample_t *s, canc_frame_t f[4])
{
    canc_msg_data_t m;
    canc_status_t st = CANC_OK;
    m.counter = (uint8_t)(s->seq & 0x0Fu);
    m.msg = CANC_MSG_RIG_ACCEL;
    m.u.accel = s->accel;
    st = worst(st, canc_encode(&m, &f[0]));
    m.msg = CANC_MSG_RIG_LVDT;
    m.u.lvdt = s->lvdt;
    st = worst(st, canc_encode(&m, &f[1]));
    m.msg = CANC_MSG_RIG_EXC;
    m.u.exc = s->exc;
    st = worst(st, canc_encode(&m, &f[2]));
    m.msg = CANC_MSG_RIG_SYNC;
    m.u.sync.seq = s->seq;
    m.u.sync.sync_flags = s->sync_flags;
    st = worst(st, canc_encode(&m, &f[3]));
    return st;
}
