/*
 * Target-only figure (the Cortex-M4F golden image): what the CAN node costs
 * the hardware-in-the-loop step, in instructions under qemu -icount: the four
 * frames of one sample through canode_receive (E2E check, alive counters,
 * assembly) and the CTRL_CMD answer through canode_send_cmd (encode, CRC).
 * Printed as a '#' line, outside the host/target comparison.
 */
#include <string.h>

#include "golden.h"
#include "golden_text.h"
#include "satmd/can_codec.h"
#include "satmd/can_node.h"

void golden_measure_can(const golden_meter_t *m, golden_write_fn write);

/* the node's transmit goes nowhere here */
bool canode_port_send(const canc_frame_t *f)
{
    (void)f;
    return true;
}

/* no configuration requests in this figure */
ctl_cfg_result_t canode_port_config(const canode_config_req_t *req, float *value_out,
                                    const ctl_cfgsrv_t **srv)
{
    (void)req;
    (void)value_out;
    *srv = NULL;
    return CTL_CFG_BAD_OP;
}

typedef struct {
    uint32_t max, sum, n;
} can_stat_t;

static void add(can_stat_t *s, uint32_t v)
{
    s->max = (v > s->max) ? v : s->max;
    s->sum += v;
    s->n++;
}

static void encode(uint32_t k, const ctl_in_t *in, canc_frame_t fr[4])
{
    canc_sample_t s;
    memset(&s, 0, sizeof s);
    s.seq = k;
    s.sync_flags = CANC_SYNC_LOCKSTEP;
    s.have = 0x7u;
    s.accel.accel_primary_mps2 = in->accel_primary_mps2;
    s.accel.accel_aux_mps2 = in->accel_aux_mps2;
    s.lvdt.lvdt_rel_m = in->lvdt_rel_m;
    (void)canc_encode_sample(&s, fr);
}

static void put_stat(line_t *l, const char *name, const can_stat_t *s)
{
    ln_str(l, " ");
    ln_str(l, name);
    ln_ku(l, "mean", (s->sum + s->n / 2u) / s->n);
    ln_ku(l, "max", s->max);
}

void golden_measure_can(const golden_meter_t *m, golden_write_fn write)
{
    static canode_t node;
    static ctl_auth_t writes_off;
    static ctl_param_queue_t params; /* no OP_PARAM in this figure */
    ctl_auth_init(&writes_off, 0u);
    ctl_pq_init(&params);
    const canode_cfg_t cfg = {CANC_MAX_DELTA, CANC_MODE_LOCKSTEP, false, &writes_off, &params};
    canode_init(&node, &cfg);
    golden_sig_t sig;
    golden_sig_init(&sig, 500.0f, 15.0f, 30.0f, 1000u, 9u);
    can_stat_t rx = {0u, 0u, 0u};
    can_stat_t tx = {0u, 0u, 0u};
    uint32_t samples = 0u;
    for (uint32_t k = 0u; k < 1000u; ++k) {
        ctl_in_t in;
        golden_sig_next(&sig, &in);
        canc_frame_t fr[4];
        encode(k, &in, fr);
        canc_sample_t got;
        const uint32_t t0 = m->start();
        for (uint32_t i = 0u; i < 4u; ++i) {
            samples += (canode_receive(&node, &fr[i], &got) == CANODE_RX_SAMPLE) ? 1u : 0u;
        }
        const uint32_t n_rx = m->insns_since(t0);
        ctl_out_t out;
        memset(&out, 0, sizeof out);
        out.cmd_V = in.accel_primary_mps2 * 0.5f + 5.0f;
        const uint32_t t1 = m->start();
        canode_send_cmd(&node, &out, k);
        const uint32_t n_tx = m->insns_since(t1);
        if (k >= 10u) {
            add(&rx, n_rx);
            add(&tx, n_tx);
        }
    }
    line_t l = {{0}, 0u};
    ln_str(&l, "#insn_can");
    ln_ku(&l, "samples", samples);
    put_stat(&l, "rx_sample_4_frames", &rx);
    put_stat(&l, "tx_cmd", &tx);
    ln_emit(&l, write);
}
