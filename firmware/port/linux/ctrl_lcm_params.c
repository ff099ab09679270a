/* satmd-ctrl over LCM: operator parameter requests (ctrl_lcm_params.h). */
#include "ctrl_lcm_params.h"

#include <stdio.h>
#include <string.h>

#include "lcmtypes/satmd_ctrl_params.h"
#include "satmd/ctl_params.h"

#include "ctrl_loop.h"

void lcm_params_init(lcm_params_t *p, bool quiet)
{
    memset(p, 0, sizeof *p);
    ctl_pq_init(&p->q);
    p->quiet = quiet;
}

static void queue_param(lcm_params_t *p, ctl_param_t id, float value)
{
    if (ctl_pq_push(&p->q, id, value, 0u, NULL) != CTL_PQ_FULL)
        return;
    /* counted by the queue */
    const ctl_param_desc_t *pi = ctl_param_by_online_id(id);
    snprintf(p->last_reject, sizeof p->last_reject, "%s=%g rejected: parameter queue full",
             pi ? pi->key : "?", (double)value);
    if (!p->quiet)
        fprintf(stderr, "satmd-ctrl: param %s\n", p->last_reject);
}

void lcm_params_take(lcm_params_t *p, const void *data, uint32_t size)
{
    satmd_ctrl_params m;
    if (satmd_ctrl_params_decode(data, 0, (int)size, &m) < 0) {
        ctl_pq_refuse(&p->q);
        snprintf(p->last_reject, sizeof p->last_reject,
                 "ctrl_params message of %u bytes failed to decode", (unsigned)size);
        return;
    }
    p->last_request_id = m.request_id;
    /* the field of each online parameter of the table, by its id; its mask bit
     * is 1 << id */
    const float value[CTL_P_COUNT] = {
        [CTL_P_LAW] = (float)m.law,
        [CTL_P_W_PER_S] = m.w_per_s,
        [CTL_P_CMD_ON_V] = m.cmd_on_V,
        [CTL_P_CMD_OFF_V] = m.cmd_off_V,
        [CTL_P_CMD_PASSIVE_V] = m.cmd_passive_V,
        [CTL_P_CMD_FAILSAFE_V] = m.cmd_failsafe_V};
    int32_t known = 0;
    for (size_t i = 0; i < ctl_params_count(); ++i)
        if (ctl_params_table()[i].online)
            known |= (int32_t)1 << ctl_params_table()[i].online_id;
    if (m.mask & ~known) {
        ctl_pq_refuse(&p->q);
        snprintf(p->last_reject, sizeof p->last_reject,
                 "mask 0x%x has unknown bits 0x%x (allowed 0x%x); those ignored",
                 (unsigned)m.mask, (unsigned)(m.mask & ~known), (unsigned)known);
    }
    for (int id = 0; id < (int)CTL_P_COUNT; ++id)
        if (m.mask & known & ((int32_t)1 << id))
            queue_param(p, (ctl_param_t)id, value[id]);
    satmd_ctrl_params_decode_cleanup(&m);
}

bool lcm_params_poll(lcm_params_t *p, ctl_param_t *id, float *value)
{
    return ctl_pq_pop(&p->q, id, value, NULL);
}

void lcm_params_result(lcm_params_t *p, ctl_param_t id, float value, ctl_status_t status)
{
    ctl_pq_count(&p->q, status);
    if (status == CTL_OK) {
        char line[200];
        ctrl_param_report(id, value, status, p->quiet, line, sizeof line);
        return;
    }
    ctrl_param_report(id, value, status, p->quiet, p->last_reject, sizeof p->last_reject);
}
