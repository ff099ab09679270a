/*
 * satmd-ctrl over LCM: the operator's parameter requests (ctrl_params on
 * SATMD_PARAMS). Each field whose mask bit (1 << online id) is set is queued
 * for the loop (port_poll_param -> ctl_set_param); the outcome is counted and
 * the newest refusal described for ctrl_status (last_reject).
 */
#ifndef SATMD_CTRL_LCM_PARAMS_H
#define SATMD_CTRL_LCM_PARAMS_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl.h"

#define LCM_PARAM_QUEUE 64 /* parameter fields waiting for the next tick */

typedef struct {
    struct { ctl_param_t id; float value; } q[LCM_PARAM_QUEUE];
    unsigned head, n;
    int64_t accepted, rejected, last_request_id;
    char last_reject[200];
    bool quiet; /* no message on stderr per request */
} lcm_params_t;

void lcm_params_init(lcm_params_t *p, bool quiet);

/* One encoded ctrl_params message. */
void lcm_params_take(lcm_params_t *p, const void *data, uint32_t size);

/* The oldest queued request; false when none is left. */
bool lcm_params_poll(lcm_params_t *p, ctl_param_t *id, float *value);

/* Count (and describe a refusal of) a request the loop handed to ctl_set_param. */
void lcm_params_result(lcm_params_t *p, ctl_param_t id, float value, ctl_status_t status);

#endif
