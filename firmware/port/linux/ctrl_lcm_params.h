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
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_auth.h"
#include "satmd/ctl_param_queue.h"
#include "satmd/ctl_params.h"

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

/* ctrl_params and ctrl_status carry each online parameter in a field named after its key
 * (msgs/ctrl_params.lcm, ctrl_status.lcm; test_param_single_source checks the first):
 * law an int8_t, the others float. X(online id, field). */
#define LCM_ONLINE_FIELDS(X)                                                                 \
    X(CTL_P_LAW, law) X(CTL_P_W_PER_S, w_per_s) X(CTL_P_CMD_ON_V, cmd_on_V)                 \
    X(CTL_P_CMD_OFF_V, cmd_off_V) X(CTL_P_CMD_PASSIVE_V, cmd_passive_V)                     \
    X(CTL_P_CMD_FAILSAFE_V, cmd_failsafe_V) X(CTL_P_AUTO_PHI_LO_DEG, auto_phi_lo_deg)       \
    X(CTL_P_AUTO_PHI_HI_DEG, auto_phi_hi_deg) X(CTL_P_AUTO_RC, auto_rc)                     \
    X(CTL_P_AUTO_WIDTH, auto_width) X(CTL_P_AUTO_PHI_BB_DEG, auto_phi_bb_deg)
#define LCM_ONLINE_AT_(id, field) [id] = offsetof(LCM_ONLINE_MSG, field),

/* The field of the online entry d in an LCM message, at[] the fields' offsets in its
 * type by online id (LCM_ONLINE_FIELDS(LCM_ONLINE_AT_)), as float. */
float lcm_online_get(const void *msg, const size_t at[CTL_P_COUNT], const ctl_param_desc_t *d);
void lcm_online_put(void *msg, const size_t at[CTL_P_COUNT], const ctl_param_desc_t *d, float v);

void lcm_params_init(lcm_params_t *p, ctl_param_queue_t *q, ctl_auth_t *auth, ctrl_notify_t *nt,
                     const ctl_t *ctl, bool quiet);

/* One encoded ctrl_params message. */
void lcm_params_take(lcm_params_t *p, const void *data, uint32_t size);

/* Answer (and describe a refusal of) a request the loop handed to ctl_set_param
 * (port_param_result: old is the value in force before it). */
void lcm_params_result(lcm_params_t *p, const ctl_param_req_t *req, float old,
                       ctl_status_t status);

#endif
