/*
 * libFuzzer: the controller's CAN receive path as a board runs it. The input is a
 * stream of classic frames (2 bytes identifier, 1 byte DLC, 8 bytes data each); every
 * frame goes through the CAN node (E2E check, alive counters, sample assembly, OP_PARAM
 * queue), every completed sample through ctl_step and every queued parameter through
 * ctl_set_param, as the ports do. Checks: no memory error or undefined behaviour
 * (ASan/UBSan), a command always in [0, 10] V, counters that add up.
 */
#include <stddef.h>

#include "fuzz_common.h"
#include "satmd/can_node.h"

static uint32_t g_sent;

bool canode_port_send(const canc_frame_t *f)
{
    (void)f;
    g_sent++;
    return true;
}

static canode_t node;
static ctl_param_queue_t pq; /* the application's parameter queue */

void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    canode_param_result(&node, req, old, status);
}

static void step_sample(ctl_t *ctl, const canc_sample_t *s)
{
    ctl_app_sample_t smp;
    canode_sample_slot(s, 0u, &smp);
    ctl_in_t in = smp.in;
    in.period_s = 0.002f;
    (void)ctl_pq_take(&pq, ctl, UINT32_MAX);
    ctl_out_t out;
    ctl_step(ctl, &in, &out);
    fuzz_check_out(&out);
    canode_send_cmd(&node, &out, s->seq);
    canode_send_status(&node, ctl, &out);
}

static ctl_t ctl;
static ctl_cfgsrv_t srv;

/* the configuration requests, served without a store (the node answers) */
ctl_cfg_result_t canode_port_config(const canode_config_req_t *q, float *value_out,
                                    const ctl_cfgsrv_t **server)
{
    *server = &srv;
    return ctl_cfgsrv_handle(&srv, &ctl, q->sender, (ctl_cfg_op_t)q->op, q->index, q->value,
                             value_out, NULL, 0u);
}

static void serve_config(void)
{
    canode_config_req_t q;
    ctl_cfg_result_t r;
    while (canode_serve_config(&node, &ctl, &q, &r)) {
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* OP_PARAM and OP_CONFIG through the server's one write guard */
    const canode_cfg_t cfg = {CANC_MAX_DELTA, 0u, true, &srv.auth, &pq};
    fuzz_ctl_init(&ctl);
    ctl_pq_init(&pq);
    canode_init(&node, &cfg);
    ctl_cfgsrv_init(&srv, &ctl.cfg, CTL_STORE_EMPTY);
    ctl_cfgsrv_allow_writes(&srv, 1u);
    for (size_t i = 0; i + 11u <= size; i += 11u) {
        canc_frame_t f;
        f.id = ((uint32_t)data[i] | ((uint32_t)data[i + 1] << 8)) & 0x7FFu;
        f.dlc = data[i + 2];
        memcpy(f.data, data + i + 3, 8);
        canc_sample_t s;
        const canode_rx_t r = canode_receive(&node, &f, &s);
        if (r == CANODE_RX_SAMPLE)
            step_sample(&ctl, &s);
        else if (r == CANODE_RX_CONFIG)
            serve_config();
    }
    const canode_port_counters_t pc = {0};
    canode_send_counters(&node, &ctl, &pc);
    return 0;
}
