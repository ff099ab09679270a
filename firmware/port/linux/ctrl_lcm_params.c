/* satmd-ctrl over LCM: operator parameter requests (ctrl_lcm_params.h). */
#include "ctrl_lcm_params.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lcmtypes/satmd_ctrl_params.h"
#include "satmd/ctl_params.h"

void lcm_params_init(lcm_params_t *p, bool quiet)
{
    memset(p, 0, sizeof *p);
    p->quiet = quiet;
}

static void reject(lcm_params_t *p, const char *what, float value, const char *why)
{
    p->rejected++;
    snprintf(p->last_reject, sizeof p->last_reject, "%s=%g rejected: %s", what, (double)value, why);
    if (!p->quiet)
        fprintf(stderr, "satmd-ctrl: param %s\n", p->last_reject);
}

static void queue_param(lcm_params_t *p, ctl_param_t id, float value)
{
    const ctl_param_desc_t *pi = ctl_param_by_online_id(id);
    if (p->n == LCM_PARAM_QUEUE) {
        reject(p, pi ? pi->key : "?", value, "parameter queue full");
        return;
    }
    p->q[(p->head + p->n) % LCM_PARAM_QUEUE].id = id;
    p->q[(p->head + p->n) % LCM_PARAM_QUEUE].value = value;
    p->n++;
}

void lcm_params_take(lcm_params_t *p, const void *data, uint32_t size)
{
    satmd_ctrl_params m;
    if (satmd_ctrl_params_decode(data, 0, (int)size, &m) < 0) {
        p->rejected++;
        snprintf(p->last_reject, sizeof p->last_reject,
                 "ctrl_params message of %u bytes failed to decode", (unsigned)size);
        return;
    }
    p->last_request_id = m.request_id;
    /* the field of each online parameter of the table, by its id; its mask bit
     * is 1 << id */
    const float value[CTL_P_COUNT] = {
        [CTL_P_LAW] = (float)m.law,          [CTL_P_W] = m.w_per_s,
        [CTL_P_CMD_ON] = m.cmd_on_V,         [CTL_P_CMD_OFF] = m.cmd_off_V,
        [CTL_P_CMD_PASSIVE] = m.cmd_passive_V, [CTL_P_CMD_FAILSAFE] = m.cmd_failsafe_V};
    int32_t known = 0;
    for (size_t i = 0; i < ctl_params_count(); ++i)
        if (ctl_params_table()[i].online)
            known |= (int32_t)1 << ctl_params_table()[i].online_id;
    if (m.mask & ~known) {
        p->rejected++;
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
    if (p->n == 0)
        return false;
    *id = p->q[p->head].id;
    *value = p->q[p->head].value;
    p->head = (p->head + 1u) % LCM_PARAM_QUEUE;
    p->n--;
    return true;
}

void lcm_params_result(lcm_params_t *p, ctl_param_t id, float value, ctl_status_t status)
{
    const ctl_param_desc_t *pi = ctl_param_by_online_id(id);
    const char *name = pi ? pi->key : "?";
    if (status == CTL_OK) {
        p->accepted++;
        if (!p->quiet)
            fprintf(stderr, "satmd-ctrl: param %s=%g accepted (applied at the next step)\n",
                    name, (double)value);
        return;
    }
    char why[120];
    if (pi != NULL && !isfinite(value))
        snprintf(why, sizeof why, "not a finite number; allowed %g .. %g %s", (double)pi->min,
                 (double)pi->max, pi->unit);
    else if (pi != NULL)
        snprintf(why, sizeof why, "outside %g .. %g %s", (double)pi->min, (double)pi->max,
                 pi->unit);
    else
        snprintf(why, sizeof why, "unknown parameter id %d", (int)id);
    reject(p, name, value, why);
}
