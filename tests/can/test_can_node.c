/* The CAN node (satmd/can_node.h) without a bus: frames in through the codec,
 * frames out through a recording canode_port_send(). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "satmd/can_codec.h"
#include "satmd/can_node.h"
#include "satmd/ctl.h"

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

static canc_frame_t op_param(uint8_t counter, uint8_t id, float value)
{
    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    m.u.param.param = id;
    m.u.param.value = value;
    return frame(CANC_MSG_OP_PARAM, counter, &m);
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

static void test_params(canode_t *n)
{
    canc_sample_t unused;
    ctl_param_t id;
    float v;
    canc_frame_t f = op_param(0u, 1u, 200.0f);
    CHECK(canode_receive(n, &f, &unused) == CANODE_RX_PARAM);
    CHECK(canode_poll_param(n, &id, &v) && id == CTL_P_W_PER_S && v == 200.0f);
    CHECK(!canode_poll_param(n, &id, &v));

    n_sent = 0;
    canode_param_result(n, CTL_P_W_PER_S, 200.0f, CTL_OK);
    canode_param_result(n, CTL_P_W_PER_S, -1.0f, CTL_E_RANGE);
    canode_param_result(n, (ctl_param_t)9, 1.0f, CTL_E_UNKNOWN);
    CHECK(n_sent == 3u);
    canc_msg_data_t a = decoded(0);
    CHECK(a.msg == CANC_MSG_CTRL_PARAM_ACK && a.u.ack.param == 1u && a.u.ack.result == 0u &&
          a.u.ack.value == 200.0f && a.counter == 0u);
    a = decoded(1);
    CHECK(a.u.ack.result == CANC_PARAM_RANGE && a.counter == 1u);
    a = decoded(2);
    CHECK(a.u.ack.param == 9u && a.u.ack.result == CANC_PARAM_UNKNOWN && a.counter == 2u);
    CHECK(n->params.accepted == 1u && n->params.rejected == 2u);

    /* more requests for one parameter than the queue holds: the newest replaces
     * the queued one (counted superseded), nothing is dropped */
    for (unsigned i = 0; i <= CTL_PARAM_QUEUE_LEN; ++i) {
        f = op_param((uint8_t)((i + 1u) & 0xFu), 2u, (float)i);
        CHECK(canode_receive(n, &f, &unused) == CANODE_RX_PARAM);
    }
    CHECK(n->params.dropped == 0u && n->params.rejected == 2u &&
          n->params.superseded == CTL_PARAM_QUEUE_LEN);
    CHECK(canode_poll_param(n, &id, &v) && id == (ctl_param_t)2u && v == (float)CTL_PARAM_QUEUE_LEN);
    CHECK(!canode_poll_param(n, &id, &v));
}

static void test_telemetry(canode_t *n, const ctl_t *ctl)
{
    const canode_port_counters_t pc = {7u, 0u, 0u, 5u, 0u, 2u, 0u};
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
    const canode_port_counters_t pc = {0u, 3u, 0u, 0u, 0u, 0u, 2u};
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
    const canode_cfg_t cfg = {3u, CANC_MODE_LOCKSTEP, true};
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
    const canode_port_counters_t pc = {0u, 0u, 0u, 0u, 0u, 0u, 0u};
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
    const canode_cfg_t cfg = {3u, CANC_MODE_LOCKSTEP, true};
    canode_init(&n, &cfg);
    test_sample_assembly(&n);
    test_params(&n);
    test_telemetry(&n, &ctl);
    const canode_cfg_t fixed = {3u, CANC_MODE_FIXED_RATE, true};
    test_drops(&fixed, true);
    test_drops(&fixed, false);
    test_seq_jump_cannot_poison();
    if (failures == 0)
        printf("can node: all checks passed\n");
    return failures == 0 ? 0 : 1;
}
