/* The CAN node (satmd/can_node.h) without a bus: frames in through the codec,
 * frames out through a recording canode_port_send(). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "satmd/can_codec.h"
#include "satmd/can_node.h"
#include "satmd/ctl.h"
#include "satmd/ctl_cfgsrv.h"
#include "satmd/ctl_params.h"

static int failures;
#define CHECK(c)                                                                     \
    do {                                                                             \
        if (!(c)) {                                                                  \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #c);   \
            failures++;                                                              \
        }                                                                            \
    } while (0)

/* ---- the port's send: record, or refuse when told to ---------------------- */
#define SENT_MAX 128
static canc_frame_t sent[SENT_MAX];
static unsigned n_sent;
static bool refuse;

bool canode_port_send(const canc_frame_t *f)
{
    if (refuse)
        return false;
    if (n_sent < SENT_MAX)
        sent[n_sent++] = *f;
    return true;
}

/* ---- the port's configuration server: the one of the test that runs ------ */
static ctl_cfgsrv_t *cfg_srv;
static ctl_t *cfg_ctl;

ctl_cfg_result_t canode_port_config(const canode_config_req_t *q, float *value_out,
                                    const ctl_cfgsrv_t **srv)
{
    *srv = cfg_srv;
    return ctl_cfgsrv_handle(cfg_srv, cfg_ctl, q->sender, (ctl_cfg_op_t)q->op, q->index, q->value,
                             value_out, NULL, 0u);
}

/* ---- the application's parameter queue, its answers to the node under test */
static ctl_param_queue_t pq;
static canode_t *pr_node;

void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    canode_param_result(pr_node, req, old, status);
}

/* the write guard of a node without a configuration server: writes from writer only */
static ctl_auth_t guard_off, guard_w1, guard_auth;

static canc_msg_data_t decoded(unsigned i)
{
    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    CHECK(i < n_sent);
    CHECK(canc_decode(&sent[i], &m) == CANC_OK);
    return m;
}

static canc_frame_t frame(canc_msg_t msg, uint8_t counter, const canc_msg_data_t *payload)
{
    canc_msg_data_t m = *payload;
    canc_frame_t f;
    m.msg = msg;
    m.counter = counter;
    CHECK(canc_encode(&m, &f) == CANC_OK);
    return f;
}

static canc_frame_t op_param_from(uint8_t counter, uint8_t id, float value, uint8_t sender,
                                   uint8_t token)
{
    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    m.u.param.param = id;
    m.u.param.value = value;
    m.u.param.sender = sender;
    m.u.param.token = token;
    return frame(CANC_MSG_OP_PARAM, counter, &m);
}

/* from the authorised writer of main() (sender 1) */
static canc_frame_t op_param(uint8_t counter, uint8_t id, float value)
{
    return op_param_from(counter, id, value, 1u, 0u);
}

static canc_frame_t op_config(uint8_t counter, uint8_t op, uint8_t index, float value,
                              uint8_t sender, uint8_t token)
{
    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    m.u.config.op = op;
    m.u.config.index = index;
    m.u.config.value = value;
    m.u.config.sender = sender;
    m.u.config.token = token;
    return frame(CANC_MSG_OP_CONFIG, counter, &m);
}

static void test_sample_assembly(canode_t *n)
{
    canc_sample_t in, out;
    canc_frame_t f[4];
    memset(&in, 0, sizeof in);
    in.seq = 21u;
    in.accel.accel_primary_mps2 = 1.5f;
    in.accel.accel_aux_mps2 = -2.25f;
    in.lvdt.lvdt_rel_m = 0.001f;
    CHECK(canc_encode_sample(&in, f) == CANC_OK);
    CHECK(canode_receive(n, &f[0], &out) == CANODE_RX_PART);
    CHECK(canode_receive(n, &f[1], &out) == CANODE_RX_PART);
    CHECK(canode_receive(n, &f[2], &out) == CANODE_RX_PART);
    CHECK(canode_receive(n, &f[3], &out) == CANODE_RX_SAMPLE);
    CHECK(out.seq == 21u && out.have == 0x7u);
    CHECK(out.accel.accel_primary_mps2 == 1.5f && out.accel.accel_aux_mps2 == -2.25f);
    /* the same sync again: a repeated counter, rejected and counted */
    CHECK(canode_receive(n, &f[3], &out) == CANODE_RX_REJECTED);
    CHECK(n->rx.counters.rx_repeated == 1u);
    /* a flipped bit: CRC */
    f[0].data[3] ^= 0x10u;
    CHECK(canode_receive(n, &f[0], &out) == CANODE_RX_REJECTED);
    CHECK(n->rx.counters.rx_crc == 1u);
    canode_count_foreign(n);
    CHECK(n->rx.counters.rx_unknown_id == 1u);
}

static void test_params(canode_t *n, const ctl_t *ctl)
{
    static ctl_t c; /* a copy: the requests wait in its pending changes, not in ctl's */
    c = *ctl;
    canc_sample_t unused;
    ctl_param_req_t r;
    canc_frame_t f = op_param(0u, 1u, 200.0f);
    CHECK(canode_receive(n, &f, &unused) == CANODE_RX_PARAM);
    f = op_param(1u, 2u, -1.0f);
    CHECK(canode_receive(n, &f, &unused) == CANODE_RX_PARAM);
    CHECK(ctl_pq_push(&pq, (ctl_param_t)12, 1.0f, 1u, NULL) == CTL_PQ_QUEUED);
    CHECK(ctl_pq_pending(&pq) == 3u);

    n_sent = 0;
    pr_node = n;
    CHECK(ctl_pq_take(&pq, &c, UINT32_MAX) == 3u);
    CHECK(n_sent == 5u); /* the accepted one: its change pair (old, new), then the ack */
    canc_msg_data_t a = decoded(0);
    CHECK(a.msg == CANC_MSG_CTRL_PARAM_CHANGE && a.u.change.part == CANC_CHANGE_OLD &&
          a.u.change.value == ctl->cfg.w_per_s && a.u.change.sender == 1u);
    CHECK(decoded(1).u.change.part == CANC_CHANGE_NEW && decoded(1).u.change.value == 200.0f);
    a = decoded(2);
    CHECK(a.msg == CANC_MSG_CTRL_PARAM_ACK && a.u.ack.param == 1u && a.u.ack.result == 0u &&
          a.u.ack.value == 200.0f && a.counter == 0u && a.u.ack.sender == 1u);
    a = decoded(3);
    CHECK(a.u.ack.result == CANC_PARAM_RANGE && a.counter == 1u);
    a = decoded(4);
    CHECK(a.u.ack.param == 12u && a.u.ack.result == CANC_PARAM_UNKNOWN && a.counter == 2u);
    CHECK(pq.accepted == 1u && pq.rejected == 2u);

    /* more requests for one parameter than the queue holds: the newest replaces
     * the queued one (counted superseded), nothing is dropped */
    for (unsigned i = 0; i <= CTL_PARAM_QUEUE_LEN; ++i) {
        f = op_param((uint8_t)((i + 2u) & 0xFu), 2u, (float)i);
        CHECK(canode_receive(n, &f, &unused) == CANODE_RX_PARAM);
    }
    CHECK(pq.dropped == 0u && pq.rejected == 2u && pq.superseded == CTL_PARAM_QUEUE_LEN);
    CHECK(ctl_pq_pop(&pq, &r) && r.id == (ctl_param_t)2u && r.value == (float)CTL_PARAM_QUEUE_LEN);
    CHECK(!ctl_pq_pop(&pq, &r));
}

static void test_telemetry(canode_t *n, const ctl_t *ctl)
{
    const canode_port_counters_t pc = {.rx_kernel_drops = 7u, .tx_dropped = 5u, .steps_missing = 2u};
    ctl_out_t out;
    memset(&out, 0, sizeof out);
    out.cmd_V = 10.0f;
    out.flags = CTL_F_ON;
    n_sent = 0;
    canode_send_cmd(n, &out, 0x1234567u);
    canode_send_status(n, ctl, &out);
    canode_send_counters(n, ctl, &pc);
    CHECK(n_sent == 2u + (unsigned)CANC_CNT_COUNT);
    canc_msg_data_t m = decoded(0);
    CHECK(m.msg == CANC_MSG_CTRL_CMD && m.u.cmd.seq == 0x234567u && m.u.cmd.cmd_V == 10.0f &&
          m.u.cmd.mode == CANC_MODE_LOCKSTEP && m.u.cmd.flags == CTL_F_ON);
    m = decoded(1);
    CHECK(m.msg == CANC_MSG_CTRL_STATUS && m.u.status.law == (uint8_t)ctl->cfg.law &&
          m.u.status.w_per_s == ctl->cfg.w_per_s && m.u.status.mode == CANC_MODE_LOCKSTEP);
    for (unsigned i = 0; i < (unsigned)CANC_CNT_COUNT; ++i) {
        m = decoded(2u + i);
        CHECK(m.msg == CANC_MSG_CTRL_COUNTERS && m.u.counter.index == i);
        CHECK(m.counter == (i & 0xFu)); /* each message has its own alive counter */
        CHECK(m.u.counter.value ==
              canode_counter_value(n, ctl, &pc, (canc_counter_idx_t)i));
    }
    CHECK(canode_counter_value(n, ctl, &pc, CANC_CNT_RX_KERNEL_DROPS) == 7u);
    CHECK(canode_counter_value(n, ctl, &pc, CANC_CNT_TX_DROPPED) == 5u);
    CHECK(canode_counter_value(n, ctl, &pc, CANC_CNT_STEPS_MISSING) == ctl->counters.missing + 2u);
    CHECK(canode_counter_value(n, ctl, &pc, CANC_CNT_PARAMS_REJECTED) == 2u); /* no queue drop */
    CHECK(canode_counter_value(n, ctl, &pc, CANC_CNT_COUNT) == 0u);

    /* one index per call, in turn, wrapping */
    n_sent = 0;
    for (unsigned i = 0; i <= (unsigned)CANC_CNT_COUNT; ++i)
        canode_send_counter_next(n, ctl, &pc);
    CHECK(decoded(0).u.counter.index == 0u);
    CHECK(decoded((unsigned)CANC_CNT_COUNT).u.counter.index == 0u);
}

/* writes off, another sender, the writer: answered at once or queued, the
 * requester echoed, the change pair before the acknowledgement */
static void test_param_auth(const ctl_t *ctl)
{
    static canode_t n;
    static ctl_t c;
    c = *ctl;
    ctl_auth_init(&guard_auth, 0u);
    ctl_pq_init(&pq);
    const canode_cfg_t cfg = {3u, CANC_MODE_FIXED_RATE, true, &guard_auth, &pq};
    canc_sample_t unused;
    canode_init(&n, &cfg);
    n_sent = 0;
    canc_frame_t f = op_param_from(0u, 1u, 30.0f, 2u, 5u);
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_PARAM);
    CHECK(ctl_pq_pending(&pq) == 0u && n_sent == 1u);
    canc_msg_data_t a = decoded(0);
    CHECK(a.msg == CANC_MSG_CTRL_PARAM_ACK && a.u.ack.result == CANC_RESULT_DENIED &&
          a.u.ack.sender == 2u && a.u.ack.token == 5u && a.u.ack.param == 1u);
    ctl_auth_set_writer(&guard_auth, 2u);
    f = op_param_from(1u, 1u, 30.0f, 3u, 6u); /* not the writer */
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_PARAM);
    CHECK(decoded(1).u.ack.result == CANC_RESULT_SENDER && decoded(1).u.ack.sender == 3u);
    f = op_param_from(2u, 1u, 30.0f, 0u, 7u); /* anonymous */
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_PARAM);
    CHECK(decoded(2).u.ack.result == CANC_RESULT_SENDER);
    CHECK(n_sent == 3u && ctl_pq_pending(&pq) == 0u);
    f = op_param_from(3u, 1u, 30.0f, 2u, 9u);
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_PARAM);
    CHECK(n_sent == 3u && ctl_pq_pending(&pq) == 1u);
    /* a newer request of the same parameter replaces it: the older answered SUPERSEDED */
    f = op_param_from(4u, 1u, 40.0f, 2u, 10u);
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_PARAM);
    a = decoded(3);
    CHECK(a.u.ack.result == CANC_RESULT_SUPERSEDED && a.u.ack.token == 9u && a.u.ack.value == 40.0f);
    n_sent = 0;
    pr_node = &n;
    CHECK(ctl_pq_take(&pq, &c, UINT32_MAX) == 1u && c.pending.value[CTL_P_W_PER_S] == 40.0f);
    CHECK(n_sent == 3u);
    const uint8_t w_index = (uint8_t)(ctl_param_by_online_id(CTL_P_W_PER_S) - ctl_params_table());
    a = decoded(0);
    CHECK(a.msg == CANC_MSG_CTRL_PARAM_CHANGE && a.u.change.part == CANC_CHANGE_OLD &&
          a.u.change.index == w_index && a.u.change.value == ctl->cfg.w_per_s &&
          a.u.change.sender == 2u && a.u.change.token == 10u);
    a = decoded(1);
    CHECK(a.u.change.part == CANC_CHANGE_NEW && a.u.change.value == 40.0f && a.counter == 1u);
    a = decoded(2);
    CHECK(a.msg == CANC_MSG_CTRL_PARAM_ACK && a.u.ack.result == CANC_PARAM_ACCEPTED &&
          a.u.ack.token == 10u && a.u.ack.value == 40.0f);
    const canode_port_counters_t pc = {0};
    CHECK(canode_counter_value(&n, ctl, &pc, CANC_CNT_WRITES_DISABLED) == 1u);
    CHECK(canode_counter_value(&n, ctl, &pc, CANC_CNT_WRITES_WRONG_SENDER) == 2u);
    CHECK(canode_counter_value(&n, ctl, &pc, CANC_CNT_PARAMS_SUPERSEDED) == 1u);
    CHECK(canode_counter_value(&n, ctl, &pc, CANC_CNT_PARAMS_ACCEPTED) == 1u);
    CHECK(canode_counter_value(&n, ctl, &pc, CANC_CNT_PARAMS_REJECTED) == 3u);
}

/* OP_CONFIG queued in order, the fifth of a burst answered FULL; answers with
 * the change pairs of the entries that changed, then the ack's fields */
static void test_config(void)
{
    static canode_t n;
    static ctl_t ctl;
    static ctl_cfgsrv_t srv;
    /* one write guard: the server's */
    const canode_cfg_t cfg = {3u, CANC_MODE_FIXED_RATE, true, &srv.auth, &pq};
    canc_sample_t unused;
    canode_config_req_t q;
    ctl_config_t cc;
    ctl_pq_init(&pq);
    ctl_config_default(&cc);
    CHECK(ctl_init(&ctl, &cc) == CTL_OK);
    ctl_cfgsrv_init(&srv, &cc, CTL_STORE_EMPTY);
    ctl_cfgsrv_allow_writes(&srv, 4u);
    canode_init(&n, &cfg);
    n_sent = 0;
    for (unsigned i = 0; i <= CANODE_CONFIG_QUEUE_LEN; ++i) {
        canc_frame_t f = op_config((uint8_t)i, (uint8_t)CTL_CFG_GET, (uint8_t)i, 0.0f, 4u, (uint8_t)i);
        CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_CONFIG);
    }
    CHECK(n_sent == 1u && n.config_dropped == 1u);
    canc_msg_data_t a = decoded(0);
    CHECK(a.msg == CANC_MSG_CTRL_CONFIG_ACK && a.u.config_ack.result == CANC_RESULT_FULL &&
          a.u.config_ack.token == CANODE_CONFIG_QUEUE_LEN && a.u.config_ack.index == CANODE_CONFIG_QUEUE_LEN);
    for (unsigned i = 0; i < CANODE_CONFIG_QUEUE_LEN; ++i)
        CHECK(canode_poll_config(&n, &q) && q.index == i && q.token == i && q.sender == 4u);
    CHECK(!canode_poll_config(&n, &q));

    /* SET of an online entry: one change pair, then the ack with the value */
    const uint8_t w = (uint8_t)(ctl_param_find("w_per_s") - ctl_params_table());
    canc_frame_t f = op_config(5u, (uint8_t)CTL_CFG_SET, w, 33.0f, 4u, 12u);
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_CONFIG && canode_poll_config(&n, &q));
    float value = NAN;
    n_sent = 0;
    ctl_cfg_result_t r = ctl_cfgsrv_handle(&srv, &ctl, q.sender, (ctl_cfg_op_t)q.op, q.index,
                                           q.value, &value, NULL, 0u);
    canode_config_done(&n, &q, r, value, &srv, &ctl);
    CHECK(r == CTL_CFG_OK && n_sent == 3u);
    CHECK(decoded(0).u.change.part == CANC_CHANGE_OLD && decoded(0).u.change.index == w &&
          decoded(0).u.change.value == cc.w_per_s && decoded(0).u.change.token == 12u);
    CHECK(decoded(1).u.change.part == CANC_CHANGE_NEW && decoded(1).u.change.value == 33.0f);
    a = decoded(2);
    CHECK(a.u.config_ack.result == CTL_CFG_OK && a.u.config_ack.index == w &&
          a.u.config_ack.value == 33.0f && a.u.config_ack.sender == 4u && a.u.config_ack.token == 12u);

    /* a REINIT that changes two staged entries: two pairs, in table order */
    const uint32_t i_hp = (uint32_t)(ctl_param_find("hp_order") - ctl_params_table());
    const uint32_t i_st = (uint32_t)(ctl_param_find("stale_limit") - ctl_params_table());
    CHECK(ctl_cfgsrv_handle(&srv, &ctl, 4u, CTL_CFG_SET, i_st, 7.0f, NULL, NULL, 0u) == CTL_CFG_PENDING);
    CHECK(ctl_cfgsrv_handle(&srv, &ctl, 4u, CTL_CFG_SET, i_hp, 4.0f, NULL, NULL, 0u) == CTL_CFG_PENDING);
    CHECK(ctl_cfgsrv_handle(&srv, &ctl, 4u, CTL_CFG_REINIT, 0u, 0.0f, NULL, NULL, 0u) == CTL_CFG_OK);
    n_sent = 0;
    CHECK(canode_send_changes(&n, &srv, &ctl, 4u, 1u) == 2u && n_sent == 4u);
    CHECK(decoded(0).u.change.index == (i_hp < i_st ? i_hp : i_st));
    CHECK(decoded(2).u.change.index == (i_hp < i_st ? i_st : i_hp));
    CHECK(decoded(i_hp < i_st ? 0u : 2u).u.change.value == (float)cc.hp_order);
    CHECK(decoded(i_hp < i_st ? 1u : 3u).u.change.value == 4.0f);

    /* LOAD without a store: result store, the value is the block's status */
    q.op = (uint8_t)CTL_CFG_LOAD;
    r = ctl_cfgsrv_handle(&srv, &ctl, 4u, CTL_CFG_LOAD, 0u, 0.0f, &value, NULL, 0u);
    n_sent = 0;
    canode_config_done(&n, &q, r, NAN, &srv, &ctl);
    a = decoded(0);
    CHECK(n_sent == 1u && a.u.config_ack.result == CTL_CFG_STORE &&
          a.u.config_ack.index == CANC_INDEX_NONE && a.u.config_ack.value == (float)srv.last_load);
    /* REINIT of a staged configuration the table refuses: the ack names the entry */
    const ctl_param_desc_t *hp = ctl_param_find("hp_corner_hz");
    ctl_param_put(&srv.staged, hp, 1.0e6f);
    srv.pending = true;
    q.op = (uint8_t)CTL_CFG_REINIT;
    r = ctl_cfgsrv_handle(&srv, &ctl, 4u, CTL_CFG_REINIT, 0u, 0.0f, &value, NULL, 0u);
    n_sent = 0;
    canode_config_done(&n, &q, r, NAN, &srv, &ctl);
    a = decoded(0);
    CHECK(n_sent == 1u && r == CTL_CFG_RANGE && a.u.config_ack.result == CTL_CFG_RANGE &&
          a.u.config_ack.index == (uint8_t)(hp - ctl_params_table()) && a.u.config_ack.value == 1.0f);
    /* a write from another sender: refused by the server, answered with its code */
    r = ctl_cfgsrv_handle(&srv, &ctl, 5u, CTL_CFG_SAVE, 0u, 0.0f, &value, NULL, 0u);
    CHECK(r == CTL_CFG_SENDER);

    const canode_port_counters_t pc = {.config_requests = srv.requests,
                                       .config_refused = srv.refused,
                                       .config_saves = srv.saves, .store_boot = 5u,
                                       .store_fallbacks = 1u, .store_write_failures = 2u};
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_CONFIG_REQUESTS) == srv.requests + 1u);
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_CONFIG_REFUSED) == srv.refused + 1u);
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_WRITES_WRONG_SENDER) == 1u);
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_PARAMS_DROPPED) == 1u);
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_STORE_BOOT) == 5u);
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_STORE_FALLBACKS) == 1u);
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_STORE_WRITE_FAILURES) == 2u);
}

/* OP_PARAM w=200, then OP_CONFIG SET w=900 before the next step: the node's serving
 * loop applies the queued parameter first (ctl_pq_take), so 900 is in force after
 * the step, and the change pairs say 115 -> 200, then 200 -> 900 (issue 17, row 5, on
 * CAN); an OP_PARAM of another sender is refused by the server's guard, counted once */
static void test_param_then_config_in_arrival_order(void)
{
    static canode_t n;
    static ctl_t ctl;
    static ctl_cfgsrv_t srv;
    const canode_cfg_t cfg = {3u, CANC_MODE_FIXED_RATE, true, &srv.auth, &pq};
    canc_sample_t unused;
    canode_config_req_t q;
    ctl_config_t cc;
    ctl_pq_init(&pq);
    pr_node = &n;
    ctl_config_default(&cc);
    CHECK(ctl_init(&ctl, &cc) == CTL_OK);
    ctl_cfgsrv_init(&srv, &cc, CTL_STORE_EMPTY);
    ctl_cfgsrv_allow_writes(&srv, 1u);
    canode_init(&n, &cfg);
    const uint8_t w = (uint8_t)(ctl_param_find("w_per_s") - ctl_params_table());
    canc_frame_t f = op_param(0u, (uint8_t)CTL_P_W_PER_S, 200.0f);
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_PARAM);
    f = op_config(0u, (uint8_t)CTL_CFG_SET, w, 900.0f, 1u, 3u);
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_CONFIG);
    n_sent = 0;
    cfg_srv = &srv;
    cfg_ctl = &ctl;
    ctl_cfg_result_t r = CTL_CFG_BAD_OP;
    CHECK(canode_serve_config(&n, &ctl, &q, &r));
    CHECK(!canode_serve_config(&n, &ctl, &q, &r)); /* one was queued */
    CHECK(n.params_early == 1u && ctl_pq_pending(&pq) == 0u && pq.accepted == 1u);
    CHECK(r == CTL_CFG_OK && q.index == w && q.token == 3u);
    /* the param's pair 115 -> 200 and its ack, then the SET's pair 200 -> 900 and its ack */
    CHECK(n_sent == 6u);
    CHECK(decoded(0).u.change.value == 115.0f && decoded(1).u.change.value == 200.0f);
    CHECK(decoded(2).msg == CANC_MSG_CTRL_PARAM_ACK);
    CHECK(decoded(3).u.change.value == 200.0f && decoded(4).u.change.value == 900.0f);
    /* the next step: nothing left in the parameter queue, 900 in force */
    CHECK(ctl_pq_pending(&pq) == 0u);
    ctl_in_t in;
    memset(&in, 0, sizeof in);
    in.valid = true;
    in.period_s = 0.002f;
    ctl_out_t out;
    (void)ctl_step(&ctl, &in, &out);
    CHECK(ctl.cfg.w_per_s == 900.0f);
    /* the one write guard: an OP_PARAM and an OP_CONFIG SET of sender 2 refused by it,
     * each counted once, in the server's guard, and so in CTRL_COUNTERS */
    f = op_param_from(1u, (uint8_t)CTL_P_W_PER_S, 50.0f, 2u, 4u);
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_PARAM);
    f = op_config(1u, (uint8_t)CTL_CFG_SET, w, 60.0f, 2u, 5u);
    CHECK(canode_receive(&n, &f, &unused) == CANODE_RX_CONFIG);
    CHECK(canode_serve_config(&n, &ctl, &q, &r) && r == CTL_CFG_SENDER);
    CHECK(srv.auth.denied_sender == 2u && srv.auth.allowed == 2u);
    const canode_port_counters_t pc = {0};
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_WRITES_WRONG_SENDER) == 2u);
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_WRITES_DISABLED) == 0u);
}

static void test_drops(const canode_cfg_t *base, bool advance)
{
    canode_t n;
    canode_cfg_t cfg = *base;
    ctl_out_t out;
    memset(&out, 0, sizeof out);
    cfg.advance_on_drop = advance;
    canode_init(&n, &cfg);
    n_sent = 0;
    canode_send_cmd(&n, &out, 1u);
    refuse = true;
    canode_send_cmd(&n, &out, 2u);
    refuse = false;
    canode_send_cmd(&n, &out, 3u);
    CHECK(n_sent == 2u);
    CHECK(decoded(0).counter == 0u);
    CHECK(decoded(1).counter == (advance ? 2u : 1u));
    CHECK(decoded(1).u.cmd.mode == CANC_MODE_FIXED_RATE);
}

/* the port's bus-off count reaches CTRL_COUNTERS */
static void pc_bus_off_check(const canode_t *n, const ctl_t *ctl)
{
    const canode_port_counters_t pc = {.rx_error_frames = 3u, .bus_off = 2u};
    CHECK(canode_counter_value(n, ctl, &pc, CANC_CNT_BUS_OFF) == 2u);
    CHECK(canode_counter_value(n, ctl, &pc, CANC_CNT_RX_ERROR_FRAMES) == 3u);
}

/* one sample through the node: what canode_receive said for its RIG_SYNC */
static canode_rx_t feed_sample(canode_t *n, uint32_t seq)
{
    canc_sample_t in, out;
    canc_frame_t f[4];
    memset(&in, 0, sizeof in);
    in.seq = seq;
    in.accel.accel_primary_mps2 = 0.01f * (float)(seq & 0xFFu);
    CHECK(canc_encode_sample(&in, f) == CANC_OK); /* alive counter seq mod 16 */
    for (unsigned i = 0u; i < 3u; ++i)
        CHECK(canode_receive(n, &f[i], &out) == CANODE_RX_PART);
    const canode_rx_t r = canode_receive(n, &f[3], &out);
    if (r == CANODE_RX_SAMPLE)
        CHECK(out.seq == seq);
    return r;
}

/* One RIG_SYNC with seq 2^31 (+ the alive counter's place, so that the E2E check passes
 * it) amid a real sequence: that sample is refused and counted, every later real one is
 * taken and steps the controller (before the window, the node handed it on as the
 * newest sample and a lockstep controller's time jumped by 2^31 periods). */
static void test_seq_jump_cannot_poison(void)
{
    static canode_t n;
    static ctl_t ctl;
    ctl_config_t cc;
    ctl_config_default(&cc);
    CHECK(ctl_init(&ctl, &cc) == CTL_OK);
    const canode_cfg_t cfg = {3u, CANC_MODE_LOCKSTEP, true, &guard_off, &pq};
    canode_init(&n, &cfg);
    unsigned taken = 0u, refused = 0u;
    for (uint32_t q = 0u; q < 48u; ++q) { /* ends on alive counter 15 */
        const uint32_t seq = (q == 10u) ? (0x80000000u + q) : q;
        const canode_rx_t r = feed_sample(&n, seq);
        taken += (r == CANODE_RX_SAMPLE) ? 1u : 0u;
        refused += (r == CANODE_RX_SEQ_REFUSED) ? 1u : 0u;
        if (q == 10u)
            CHECK(r == CANODE_RX_SEQ_REFUSED);
    }
    CHECK(taken == 47u && refused == 1u);
    CHECK(n.rx.counters.rx_lost == 0u && n.rx.counters.rx_sequence == 0u);
    const canode_port_counters_t pc = {0};
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_SEQ_JUMPS_REFUSED) == 1u);
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_SEQ_RESYNCS) == 0u);
    CHECK(n.seq.last == 47);
    /* a rig that really restarted its run (seq 0 again) is followed at once */
    CHECK(feed_sample(&n, 0u) == CANODE_RX_SAMPLE);
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_SEQ_RESTARTS) == 1u);
    /* an older seq (a replayed frame) is ignored and counted */
    CHECK(feed_sample(&n, 1u) == CANODE_RX_SAMPLE);
    CHECK(feed_sample(&n, 2u) == CANODE_RX_SAMPLE);
    CHECK(feed_sample(&n, 0xFFFFFFF3u) == CANODE_RX_SEQ_REFUSED); /* counter 3: passes E2E */
    CHECK(canode_counter_value(&n, &ctl, &pc, CANC_CNT_SEQ_JUMPS_REFUSED) == 2u);
    CHECK(feed_sample(&n, 4u) == CANODE_RX_SAMPLE);
    pc_bus_off_check(&n, &ctl);
}

int main(void)
{
    static canode_t n;
    static ctl_t ctl;
    ctl_config_t cc;
    ctl_config_default(&cc);
    CHECK(ctl_init(&ctl, &cc) == CTL_OK);
    ctl_auth_init(&guard_off, 0u);
    ctl_auth_init(&guard_w1, 1u);
    const canode_cfg_t cfg = {3u, CANC_MODE_LOCKSTEP, true, &guard_w1, &pq};
    canode_init(&n, &cfg);
    test_sample_assembly(&n);
    test_params(&n, &ctl);
    test_telemetry(&n, &ctl);
    test_param_auth(&ctl);
    test_config();
    test_param_then_config_in_arrival_order();
    const canode_cfg_t fixed = {3u, CANC_MODE_FIXED_RATE, true, &guard_off, &pq};
    test_drops(&fixed, true);
    test_drops(&fixed, false);
    test_seq_jump_cannot_poison();
    if (failures == 0)
        printf("can node: all checks passed\n");
    return failures == 0 ? 0 : 1;
}
