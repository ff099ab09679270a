/* satmd CAN node over the codec; see satmd/can_node.h. */
#include "satmd/can_node.h"

#include <stddef.h>
#include <string.h>

void canode_init(canode_t *n, const canode_cfg_t *cfg)
{
    (void)memset(n, 0, sizeof *n);
    n->cfg = *cfg;
    canc_rx_init(&n->rx, cfg->max_delta);
    canc_sample_init(&n->srx);
    seqw_init(&n->seq, SEQW_WINDOW, SEQW_RESYNC_AFTER);
}

/* a sensor frame: kept, or (RIG_SYNC) the sample, if the sequence window takes its seq */
static canode_rx_t sample_frame(canode_t *n, const canc_msg_data_t *m, canc_sample_t *sample)
{
    canode_rx_t r = CANODE_RX_PART;
    if (canc_sample_feed(&n->srx, m, sample)) {
        r = seqw_accept(&n->seq, (int64_t)sample->seq) ? CANODE_RX_SAMPLE : CANODE_RX_SEQ_REFUSED;
    }
    return r;
}

/* ---- receive ------------------------------------------------------------- */
canode_rx_t canode_receive(canode_t *n, const canc_frame_t *f, canc_sample_t *sample)
{
    canc_msg_data_t m;
    if (canc_rx_accept(&n->rx, f, &m) != CANC_OK) {
        return CANODE_RX_REJECTED; /* counted by the codec */
    }
    canode_rx_t r;
    switch (m.msg) {
    case CANC_MSG_RIG_ACCEL:
    case CANC_MSG_RIG_LVDT:
    case CANC_MSG_RIG_EXC:
    case CANC_MSG_RIG_SYNC:
        r = sample_frame(n, &m, sample);
        break;
    case CANC_MSG_RIG_TIME:
        n->rig_time_us = m.u.time.rig_time_us;
        n->have_rig_time = true;
        r = CANODE_RX_TIME;
        break;
    case CANC_MSG_OP_PARAM:
        (void)ctl_pq_push(&n->params, (ctl_param_t)m.u.param.param, m.u.param.value, 0u, NULL);
        r = CANODE_RX_PARAM;
        break;
    default:
        n->rx_ignored++;
        r = CANODE_RX_IGNORED;
        break;
    }
    return r;
}

void canode_sample_input(const canc_sample_t *sample, ctl_in_t *in)
{
    (void)memset(in, 0, sizeof *in);
    in->seq = sample->seq;
    in->valid = sample->have == 0x7u;
    if (in->valid) {
        in->accel_primary_mps2 = sample->accel.accel_primary_mps2;
        in->accel_aux_mps2 = sample->accel.accel_aux_mps2;
        in->lvdt_rel_m = sample->lvdt.lvdt_rel_m;
    }
}

void canode_count_foreign(canode_t *n)
{
    n->rx.counters.rx_unknown_id++;
}

/* ---- parameters ---------------------------------------------------------- */
bool canode_poll_param(canode_t *n, ctl_param_t *id, float *value)
{
    return ctl_pq_pop(&n->params, id, value, NULL);
}

uint32_t canode_param_pending(const canode_t *n)
{
    return ctl_pq_pending(&n->params);
}

/* ---- transmit ------------------------------------------------------------ */
static void send_msg(canode_t *n, canc_msg_data_t *m)
{
    canc_frame_t f;
    m->counter = n->tx_counter[m->msg];
    if (canc_encode(m, &f) == CANC_E_UNKNOWN_ID) {
        return;
    }
    const bool sent = canode_port_send(&f);
    if (sent || n->cfg.advance_on_drop) {
        n->tx_counter[m->msg] = (uint8_t)((m->counter + 1u) % CANC_COUNTER_MOD);
    }
}

void canode_param_result(canode_t *n, ctl_param_t id, float value, ctl_status_t status)
{
    canc_msg_data_t m;
    (void)memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_CTRL_PARAM_ACK;
    m.u.ack.param = (uint8_t)id;
    if (status == CTL_OK) {
        m.u.ack.result = (uint8_t)CANC_PARAM_ACCEPTED;
    } else {
        m.u.ack.result = (uint8_t)((status == CTL_E_RANGE) ? CANC_PARAM_RANGE : CANC_PARAM_UNKNOWN);
    }
    ctl_pq_count(&n->params, status);
    m.u.ack.value = value;
    send_msg(n, &m);
}

void canode_send_cmd(canode_t *n, const ctl_out_t *out, uint32_t seq)
{
    canc_msg_data_t m;
    (void)memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_CTRL_CMD;
    m.u.cmd.cmd_V = out->cmd_V;
    m.u.cmd.seq = seq & 0xFFFFFFu;
    m.u.cmd.mode = n->cfg.mode;
    m.u.cmd.flags = (uint8_t)(out->flags & 0xFFu);
    send_msg(n, &m);
}

void canode_send_status(canode_t *n, const ctl_t *ctl, const ctl_out_t *out)
{
    canc_msg_data_t m;
    (void)memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_CTRL_STATUS;
    m.u.status.mode = n->cfg.mode;
    m.u.status.law = (uint8_t)ctl->cfg.law;
    m.u.status.flags = (uint8_t)(out->flags & 0xFFu);
    m.u.status.w_per_s = ctl->cfg.w_per_s;
    send_msg(n, &m);
}

static void send_counter(canode_t *n, const ctl_t *ctl, const canode_port_counters_t *pc,
                         uint8_t idx)
{
    canc_msg_data_t m;
    (void)memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_CTRL_COUNTERS;
    m.u.counter.index = idx;
    m.u.counter.value = canode_counter_value(n, ctl, pc, (canc_counter_idx_t)idx);
    send_msg(n, &m);
}

void canode_send_counters(canode_t *n, const ctl_t *ctl, const canode_port_counters_t *pc)
{
    uint8_t i;
    for (i = 0u; i < (uint8_t)CANC_CNT_COUNT; ++i) {
        send_counter(n, ctl, pc, i);
    }
}

void canode_send_counter_next(canode_t *n, const ctl_t *ctl, const canode_port_counters_t *pc)
{
    send_counter(n, ctl, pc, n->counter_next);
    n->counter_next = (uint8_t)((n->counter_next + 1u) % (uint8_t)CANC_CNT_COUNT);
}

/* ---- counters ------------------------------------------------------------ */
static uint32_t port_part(const canode_port_counters_t *pc, canc_counter_idx_t idx)
{
    switch (idx) {
    case CANC_CNT_RX_KERNEL_DROPS: return pc->rx_kernel_drops;
    case CANC_CNT_RX_ERROR_FRAMES: return pc->rx_error_frames;
    case CANC_CNT_TX_RETRIES: return pc->tx_retries;
    case CANC_CNT_TX_DROPPED: return pc->tx_dropped;
    case CANC_CNT_SAMPLES_INCOMPLETE: return pc->samples_incomplete;
    case CANC_CNT_STEPS_MISSING: return pc->steps_missing;
    case CANC_CNT_BUS_OFF: return pc->bus_off;
    default: return 0u;
    }
}

static uint32_t node_part(const canode_t *n, const ctl_t *ctl, canc_counter_idx_t idx)
{
    const canc_rx_counters_t *c = &n->rx.counters;
    const ctl_counters_t *k = &ctl->counters;
    switch (idx) {
    case CANC_CNT_RX_OK: return c->rx_ok;
    case CANC_CNT_RX_CRC: return c->rx_crc;
    case CANC_CNT_RX_REPEATED: return c->rx_repeated;
    case CANC_CNT_RX_SEQUENCE: return c->rx_sequence;
    case CANC_CNT_RX_DLC: return c->rx_dlc;
    case CANC_CNT_RX_UNKNOWN_ID: return c->rx_unknown_id;
    case CANC_CNT_RX_LOST: return c->rx_lost;
    case CANC_CNT_RX_INVALID: return c->rx_invalid;
    case CANC_CNT_SAMPLES_INCOMPLETE: return n->srx.incomplete;
    case CANC_CNT_STEPS: return k->steps;
    case CANC_CNT_STEPS_MISSING: return k->missing;
    case CANC_CNT_CORE_REJECTED: return k->rejected_nan + k->rejected_range;
    case CANC_CNT_PARAMS_ACCEPTED: return n->params.accepted;
    case CANC_CNT_PARAMS_REJECTED: return n->params.rejected;
    case CANC_CNT_SEQ_OUT_OF_ORDER: return seqw_count32(n->seq.out_of_order);
    case CANC_CNT_SEQ_JUMPS_REFUSED: return seqw_count32(n->seq.jumps_refused);
    case CANC_CNT_SEQ_RESYNCS: return seqw_count32(n->seq.resyncs);
    case CANC_CNT_SEQ_RESTARTS: return seqw_count32(n->seq.restarts);
    default: return 0u;
    }
}

uint32_t canode_counter_value(const canode_t *n, const ctl_t *ctl,
                              const canode_port_counters_t *pc, canc_counter_idx_t idx)
{
    return node_part(n, ctl, idx) + port_part(pc, idx);
}
