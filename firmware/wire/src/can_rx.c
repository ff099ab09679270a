/*
 * satmd CAN codec, receiving side (see satmd/can_codec.h): the alive-counter
 * check and counters of canc_rx_accept(), and the grouping of the four sensor
 * frames into one sample (canc_sample_feed). The stateless frame layer,
 * canc_encode_sample() included, is can_codec.c.
 */
#include "satmd/can_codec.h"

#include <math.h>

/* ---- receiver ------------------------------------------------------------ */
void canc_rx_init(canc_rx_t *rx, uint8_t max_delta)
{
    rx->max_delta = (max_delta >= 1u && max_delta <= 15u) ? max_delta : (uint8_t)CANC_MAX_DELTA;
    for (unsigned i = 0u; i < (unsigned)CANC_MSG_COUNT; ++i) {
        rx->have_last[i] = false;
        rx->last_counter[i] = 0u;
    }
    rx->counters.rx_ok = 0u;
    rx->counters.rx_crc = 0u;
    rx->counters.rx_repeated = 0u;
    rx->counters.rx_sequence = 0u;
    rx->counters.rx_dlc = 0u;
    rx->counters.rx_unknown_id = 0u;
    rx->counters.rx_lost = 0u;
    rx->counters.rx_invalid = 0u;
}

canc_status_t canc_rx_accept(canc_rx_t *rx, const canc_frame_t *f, canc_msg_data_t *m)
{
    canc_status_t st = canc_decode(f, m);
    switch (st) {
    case CANC_E_UNKNOWN_ID: rx->counters.rx_unknown_id++; return st;
    case CANC_E_DLC: rx->counters.rx_dlc++; return st;
    case CANC_E_CRC: rx->counters.rx_crc++; return st;
    default: break;
    }
    if (rx->have_last[m->msg]) {
        const uint8_t delta = (uint8_t)((m->counter - rx->last_counter[m->msg]) & 0x0Fu);
        if (delta == 0u) {
            rx->counters.rx_repeated++;
            return CANC_E_REPEATED;
        }
        if (delta > rx->max_delta) {
            /* Profile 2 WRONGSEQUENCE: reject, take this counter as the new reference */
            rx->last_counter[m->msg] = m->counter;
            rx->counters.rx_sequence++;
            return CANC_E_SEQUENCE;
        }
        rx->counters.rx_lost += (uint32_t)delta - 1u; /* delta >= 1 here */
    }
    rx->have_last[m->msg] = true;
    rx->last_counter[m->msg] = m->counter;
    rx->counters.rx_ok++;
    if (st == CANC_W_INVALID) {
        rx->counters.rx_invalid++;
    }
    return CANC_OK;
}

/* ---- sample assembly ----------------------------------------------------- */
static void sample_clear(canc_sample_rx_t *s)
{
    s->cur.seq = 0u;
    s->cur.sync_flags = 0u;
    s->cur.have = 0u;
    s->cur.accel.accel_primary_mps2 = NAN;
    s->cur.accel.accel_aux_mps2 = NAN;
    s->cur.lvdt.lvdt_primary_m = NAN;
    s->cur.lvdt.lvdt_rel_m = NAN;
    s->cur.exc.accel_shaker_mps2 = NAN;
    s->cur.exc.force_N = NAN;
    s->cur_valid[0] = false;
    s->cur_valid[1] = false;
    s->cur_valid[2] = false;
}

void canc_sample_init(canc_sample_rx_t *s)
{
    sample_clear(s);
    s->complete = 0u;
    s->incomplete = 0u;
}

bool canc_sample_feed(canc_sample_rx_t *s, const canc_msg_data_t *m, canc_sample_t *out)
{
    unsigned part;
    switch (m->msg) {
    case CANC_MSG_RIG_ACCEL: part = 0u; s->cur.accel = m->u.accel; break;
    case CANC_MSG_RIG_LVDT: part = 1u; s->cur.lvdt = m->u.lvdt; break;
    case CANC_MSG_RIG_EXC: part = 2u; s->cur.exc = m->u.exc; break;
    case CANC_MSG_RIG_SYNC: part = 3u; break;
    default: return false;
    }
    if (part < 3u) {
        s->cur_counter[part] = m->counter;
        s->cur_valid[part] = true;
        return false;
    }
    *out = s->cur;
    out->seq = m->u.sync.seq;
    out->sync_flags = m->u.sync.sync_flags;
    out->have = 0u;
    for (part = 0u; part < 3u; ++part) {
        if (s->cur_valid[part] && s->cur_counter[part] == m->counter) {
            out->have = (uint8_t)(out->have | (1u << part));
        }
    }
    if (!(out->have & 0x1u)) {
        out->accel.accel_primary_mps2 = NAN;
        out->accel.accel_aux_mps2 = NAN;
    }
    if (!(out->have & 0x2u)) {
        out->lvdt.lvdt_primary_m = NAN;
        out->lvdt.lvdt_rel_m = NAN;
    }
    if (!(out->have & 0x4u)) {
        out->exc.accel_shaker_mps2 = NAN;
        out->exc.force_N = NAN;
    }
    if (out->have == 0x7u) {
        s->complete++;
    } else {
        s->incomplete++;
    }
    sample_clear(s);
    return true;
}
