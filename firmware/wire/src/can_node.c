/* satmd CAN node over the codec; see satmd/can_node.h. */
#include "satmd/can_node.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "satmd/ctl_params.h"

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

static void send_msg(canode_t *n, canc_msg_data_t *m);

/* ---- receive ------------------------------------------------------------- */
static uint32_t requester_tag(uint8_t sender, uint8_t token)
{
    return (uint32_t)sender | ((uint32_t)token << 4);
}

/* an answer or announcement to the requester tag (an operator frame) */
static void send_answer(canode_t *n, canc_msg_t msg, uint8_t hi, uint8_t b2, uint32_t tag,
                        float value)
{
    canc_msg_data_t m;
    (void)memset(&m, 0, sizeof m);
    canc_operator_fill(&m, msg, hi, b2, (uint8_t)(tag & 0x0Fu), (uint8_t)((tag >> 4) & 0x0Fu), value);
    send_msg(n, &m);
}

static void send_param_ack(canode_t *n, uint8_t param, uint8_t result, uint32_t tag, float value)
{
    send_answer(n, CANC_MSG_CTRL_PARAM_ACK, result, param, tag, value);
}

/* OP_PARAM: authorised, then queued (a replaced request answered SUPERSEDED,
 * a request without room FULL) or refused at once */
static void take_param(canode_t *n, const canc_param_t *p)
{
    const uint32_t tag = requester_tag(p->sender, p->token);
    const ctl_auth_result_t a = ctl_auth_write(n->cfg.auth, p->sender);
    if (a != CTL_AUTH_OK) {
        ctl_pq_refuse(n->cfg.params);
        send_param_ack(n, p->param,
                       (uint8_t)((a == CTL_AUTH_DISABLED) ? CANC_RESULT_DENIED : CANC_RESULT_SENDER),
                       tag, p->value);
        return;
    }
    uint32_t replaced = 0u;
    const ctl_pq_push_t r = ctl_pq_push(n->cfg.params, (ctl_param_t)p->param, p->value, tag, &replaced);
    if (r == CTL_PQ_REPLACED) {
        send_param_ack(n, p->param, (uint8_t)CANC_RESULT_SUPERSEDED, replaced, p->value);
    } else if (r == CTL_PQ_FULL) {
        send_param_ack(n, p->param, (uint8_t)CANC_RESULT_FULL, tag, p->value);
    } else {
        /* queued: answered when the loop has taken it */
    }
}

static void take_config(canode_t *n, const canc_config_t *c)
{
    if (n->cfgq_n >= CANODE_CONFIG_QUEUE_LEN) {
        n->config_dropped++;
        send_answer(n, CANC_MSG_CTRL_CONFIG_ACK, (uint8_t)CANC_RESULT_FULL, c->index,
                    requester_tag(c->sender, c->token), c->value);
        return;
    }
    canode_config_req_t *q = &n->cfgq[(n->cfgq_head + n->cfgq_n) % CANODE_CONFIG_QUEUE_LEN];
    q->op = c->op;
    q->index = c->index;
    q->sender = c->sender;
    q->token = c->token;
    q->value = c->value;
    n->cfgq_n++;
}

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
        take_param(n, &m.u.param);
        r = CANODE_RX_PARAM;
        break;
    case CANC_MSG_OP_CONFIG:
        take_config(n, &m.u.config);
        r = CANODE_RX_CONFIG;
        break;
    default:
        n->rx_ignored++;
        r = CANODE_RX_IGNORED;
        break;
    }
    return r;
}

void canode_sample_slot(const canc_sample_t *sample, uint64_t stamp, ctl_app_sample_t *slot)
{
    ctl_in_t *in = &slot->in;
    slot->seq = (int64_t)sample->seq;
    slot->stamp = stamp;
    slot->last = (sample->sync_flags & CANC_SYNC_LAST) != 0u;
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

static void send_change(canode_t *n, uint8_t part, uint32_t index, uint32_t tag, float value)
{
    send_answer(n, CANC_MSG_CTRL_PARAM_CHANGE, part, (uint8_t)index, tag, value);
}

void canode_param_result(canode_t *n, const ctl_param_req_t *req, float old, ctl_status_t status)
{
    uint8_t result = (uint8_t)CANC_PARAM_ACCEPTED;
    if (status == CTL_OK) {
        const ctl_param_desc_t *d = ctl_param_by_online_id(req->id);
        if (d != NULL) {
            const uint32_t index = ctl_param_index(d);
            send_change(n, (uint8_t)CANC_CHANGE_OLD, index, req->tag, old);
            send_change(n, (uint8_t)CANC_CHANGE_NEW, index, req->tag, req->value);
        }
    } else {
        result = (uint8_t)((status == CTL_E_RANGE) ? CANC_PARAM_RANGE : CANC_PARAM_UNKNOWN);
    }
    send_param_ack(n, (uint8_t)req->id, result, req->tag, req->value);
}

/* ---- configuration ------------------------------------------------------- */
bool canode_poll_config(canode_t *n, canode_config_req_t *req)
{
    if (n->cfgq_n == 0u) {
        return false;
    }
    *req = n->cfgq[n->cfgq_head];
    n->cfgq_head = (n->cfgq_head + 1u) % CANODE_CONFIG_QUEUE_LEN;
    n->cfgq_n--;
    return true;
}

bool canode_take_config(canode_t *n, ctl_t *ctl, canode_config_req_t *req)
{
    if (!canode_poll_config(n, req)) {
        return false;
    }
    /* the parameter requests that came before it first: arrival order */
    n->params_early += ctl_pq_take(n->cfg.params, ctl, UINT32_MAX);
    return true;
}

bool canode_serve_config(canode_t *n, ctl_t *ctl, canode_config_req_t *req, ctl_cfg_result_t *r)
{
    if (!canode_take_config(n, ctl, req)) {
        return false;
    }
    float value = NAN;
    const ctl_cfgsrv_t *srv; /* set by the port */
    *r = canode_port_config(req, &value, &srv);
    canode_config_done(n, req, *r, value, srv, ctl);
    return true;
}

uint32_t canode_send_changes(canode_t *n, const ctl_cfgsrv_t *srv, const ctl_t *ctl,
                             uint8_t sender, uint8_t token)
{
    const uint32_t count = (uint32_t)ctl_params_count();
    const uint32_t tag = requester_tag(sender, token);
    uint32_t sent = 0u;
    float old = 0.0f;
    float now = 0.0f;
    for (uint32_t i = ctl_cfgsrv_next_change(srv, ctl, 0u, &old, &now); i < count;
         i = ctl_cfgsrv_next_change(srv, ctl, i + 1u, &old, &now)) {
        send_change(n, (uint8_t)CANC_CHANGE_OLD, i, tag, old);
        send_change(n, (uint8_t)CANC_CHANGE_NEW, i, tag, now);
        sent++;
    }
    return sent;
}

/* the ack's index and value: the entry (GET, SET), the refused entry, the
 * block's status (LOAD) or whether staged changes wait (other ops) */
static void ack_fields(const canode_config_req_t *req, ctl_cfg_result_t r, float value,
                       const ctl_cfgsrv_t *srv, canc_config_ack_t *a)
{
    const bool entry = (req->op == (uint8_t)CTL_CFG_GET) || (req->op == (uint8_t)CTL_CFG_SET);
    a->index = entry ? req->index : (uint8_t)CANC_INDEX_NONE;
    a->value = value;
    if (!entry) {
        if ((r == CTL_CFG_RANGE) && (srv->bad != NULL)) {
            a->index = (uint8_t)ctl_param_index(srv->bad);
        }
        if (req->op == (uint8_t)CTL_CFG_LOAD) {
            a->value = (float)srv->last_load;
        } else {
            a->value = srv->pending ? 1.0f : 0.0f;
        }
    }
}

void canode_config_done(canode_t *n, const canode_config_req_t *req, ctl_cfg_result_t r,
                        float value, const ctl_cfgsrv_t *srv, const ctl_t *ctl)
{
    canc_config_ack_t a;
    (void)canode_send_changes(n, srv, ctl, req->sender, req->token);
    ack_fields(req, r, value, srv, &a);
    send_answer(n, CANC_MSG_CTRL_CONFIG_ACK, (uint8_t)r, a.index,
                requester_tag(req->sender, req->token), a.value);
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
    case CANC_CNT_CONFIG_REQUESTS: return pc->config_requests;
    case CANC_CNT_CONFIG_REFUSED: return pc->config_refused;
    case CANC_CNT_CONFIG_SAVES: return pc->config_saves;
    case CANC_CNT_STORE_BOOT: return pc->store_boot;
    case CANC_CNT_STORE_FALLBACKS: return pc->store_fallbacks;
    case CANC_CNT_STORE_WRITE_FAILURES: return pc->store_write_failures;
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
    case CANC_CNT_CORE_REJECTED: return k->rejected_nan + k->rejected_range + k->rejected_stuck;
    case CANC_CNT_PARAMS_ACCEPTED: return n->cfg.params->accepted;
    case CANC_CNT_PARAMS_REJECTED: return n->cfg.params->rejected;
    case CANC_CNT_SEQ_OUT_OF_ORDER: return seqw_count32(n->seq.out_of_order);
    case CANC_CNT_SEQ_JUMPS_REFUSED: return seqw_count32(n->seq.jumps_refused);
    case CANC_CNT_SEQ_RESYNCS: return seqw_count32(n->seq.resyncs);
    case CANC_CNT_SEQ_RESTARTS: return seqw_count32(n->seq.restarts);
    case CANC_CNT_CONFIG_REQUESTS: /* a request answered FULL is one, and refused */
    case CANC_CNT_CONFIG_REFUSED: return n->config_dropped;
    case CANC_CNT_WRITES_DISABLED: return n->cfg.auth->denied_disabled;
    case CANC_CNT_WRITES_WRONG_SENDER: return n->cfg.auth->denied_sender;
    case CANC_CNT_PARAMS_SUPERSEDED: return n->cfg.params->superseded;
    case CANC_CNT_PARAMS_DROPPED: return n->cfg.params->dropped + n->config_dropped;
    default: return 0u;
    }
}

uint32_t canode_counter_value(const canode_t *n, const ctl_t *ctl,
                              const canode_port_counters_t *pc, canc_counter_idx_t idx)
{
    return node_part(n, ctl, idx) + port_part(pc, idx);
}
