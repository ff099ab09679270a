/*
 * satmd-ctrl over LCM: the operator's parameter requests (ctrl_params on
 * SATMD_PARAMS).
 *
 * A message is taken only from the authorised writer (the configuration
 * server's guard, ctl_auth: --allow-writes ID); otherwise each field of its
 * mask is refused at once. Each field whose mask bit (1 << online id) is set
 * is pushed up into the application's queue (ctl_app_t.params: the loop hands
 * it to ctl_set_param, its outcome to lcm_params_result), at most one per
 * parameter: a newer request replaces the queued one, which is answered as
 * superseded. Every field gets one answer (ctrl_config_ack, op OP_PARAMS,
 * echoing request_id and sender_id: ctrl_notify.h), an accepted one is
 * announced as ctrl_param_change with the value it replaced. The outcome is
 * counted and the newest refusal described for ctrl_status (last_reject).
 */
#ifndef SATMD_CTRL_LCM_PARAMS_H
#define SATMD_CTRL_LCM_PARAMS_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_auth.h"
#include "satmd/ctl_param_queue.h"

#include "ctrl_notify.h"

typedef struct {
    ctl_param_queue_t *q; /* the application's: fields waiting for the next tick, and their
                             count (accepted / rejected / superseded); tag = the online id */
    ctl_auth_t *auth;    /* who may write (shared with the configuration server) */
    ctrl_notify_t *nt;   /* answers and changes */
    const ctl_t *ctl;    /* the controller: the value a request replaces */
    ctrl_requester_t who[CTL_P_COUNT]; /* the requester of the queued field of each parameter */
    int64_t last_request_id;
    char last_reject[200];
    bool quiet; /* no message on stderr per request */
} lcm_params_t;

void lcm_params_init(lcm_params_t *p, ctl_param_queue_t *q, ctl_auth_t *auth, ctrl_notify_t *nt,
                     const ctl_t *ctl, bool quiet);

/* One encoded ctrl_params message. */
void lcm_params_take(lcm_params_t *p, const void *data, uint32_t size);

/* Answer (and describe a refusal of) a request the loop handed to ctl_set_param
 * (port_param_result: old is the value in force before it). */
void lcm_params_result(lcm_params_t *p, const ctl_param_req_t *req, float old,
                       ctl_status_t status);

#endif
