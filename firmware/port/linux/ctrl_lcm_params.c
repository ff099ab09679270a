/* satmd-ctrl over LCM: operator parameter requests (ctrl_lcm_params.h). */
#include "ctrl_lcm_params.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lcmtypes/satmd_ctrl_params.h"
#include "satmd/ctl_cfgsrv.h"
#include "satmd/ctl_params.h"

#include "ctrl_cfgfile.h"
#include "ctrl_loop.h"

#define LCM_ONLINE_MSG satmd_ctrl_params
static const size_t k_params_at[CTL_P_COUNT] = {LCM_ONLINE_FIELDS(LCM_ONLINE_AT_)};
typedef char law_is_one_byte[sizeof(((satmd_ctrl_params *)NULL)->law) == 1u ? 1 : -1];

float lcm_online_get(const void *msg, const size_t at[CTL_P_COUNT], const ctl_param_desc_t *d)
{
    const unsigned char *p = (const unsigned char *)msg + at[d->online_id];
    float v;
    if (d->type != CTL_PTYPE_FLOAT)
        return (float)*(const int8_t *)p;
    memcpy(&v, p, sizeof v);
    return v;
}

void lcm_online_put(void *msg, const size_t at[CTL_P_COUNT], const ctl_param_desc_t *d, float v)
{
    unsigned char *p = (unsigned char *)msg + at[d->online_id];
    if (d->type != CTL_PTYPE_FLOAT)
        *(int8_t *)p = (int8_t)v;
    else
        memcpy(p, &v, sizeof v);
}

void lcm_params_init(lcm_params_t *p, ctl_param_queue_t *q, ctl_auth_t *auth, ctrl_notify_t *nt,
                     const ctl_t *ctl, bool quiet)
{
    memset(p, 0, sizeof *p);
    p->q = q;
    p->auth = auth;
    p->nt = nt;
    p->ctl = ctl;
    p->quiet = quiet;
}

/* the online parameter's value in force (with changes accepted and not yet stepped) */
static double in_force(const lcm_params_t *p, const ctl_param_desc_t *d)
{
    if (p->ctl == NULL || d == NULL)
        return NAN;
    return (double)ctl_cfgsrv_in_force(p->ctl, d);
}

/* one answer: field d (NULL: the message as a whole) of who's request */
static void answer(lcm_params_t *p, const ctrl_requester_t *who, const ctl_param_desc_t *d,
                   double value, int result, const char *why)
{
    satmd_ctrl_config_ack a;
    memset(&a, 0, sizeof a);
    a.request_id = who->request_id;
    a.sender_id = who->sender_id;
    a.op = SATMD_CTRL_CONFIG_ACK_OP_PARAMS;
    a.key = (char *)(d != NULL ? d->key : "");
    a.unit = (char *)(d != NULL ? d->unit : "");
    a.value = value;
    a.result = (int8_t)result;
    a.reason = (char *)why;
    a.requests = (int32_t)(p->q->accepted + p->q->rejected + p->q->superseded);
    a.refused = (int32_t)p->q->rejected;
    a.store_boot = a.store_last = SATMD_CTRL_CONFIG_ACK_STORE_NONE;
    if (p->nt != NULL)
        ctrl_notify_ack(p->nt, &a);
}

static void refuse(lcm_params_t *p, const char *what)
{
    snprintf(p->last_reject, sizeof p->last_reject, "%s", what);
    if (!p->quiet)
        ctrl_log("satmd-ctrl: param %s", p->last_reject);
}

static void queue_param(lcm_params_t *p, const ctrl_requester_t *who, ctl_param_t id, float value)
{
    const ctl_param_desc_t *d = ctl_param_by_online_id(id);
    uint32_t replaced = 0u;
    const ctl_pq_push_t r = ctl_pq_push(p->q, id, value, (uint32_t)id, &replaced);
    if (r == CTL_PQ_REPLACED) {
        char why[200];
        snprintf(why, sizeof why, "%s superseded by the newer request %lld (%s=%g) before the "
                 "controller took it", d->key, (long long)who->request_id, d->key, (double)value);
        answer(p, &p->who[id], d, in_force(p, d), SATMD_CTRL_CONFIG_ACK_RESULT_SUPERSEDED, why);
    }
    if (r != CTL_PQ_FULL) {
        p->who[id] = *who;
        return;
    }
    /* counted by the queue (it holds one per parameter: only with a smaller build) */
    char why[200];
    snprintf(why, sizeof why, "%s=%g rejected: parameter queue full", d->key, (double)value);
    refuse(p, why);
    answer(p, who, d, in_force(p, d), SATMD_CTRL_CONFIG_ACK_RESULT_RANGE, why);
}

/* the known online parameter ids as mask bits */
static int32_t known_mask(void)
{
    int32_t known = 0;
    for (ctl_param_entry_t e = {0u, NULL, 0.0f}; ctl_params_visit(NULL, NULL, &e); e.index++)
        known |= e.d->online ? (int32_t)1 << e.d->online_id : 0;
    return known;
}

/* false (each field refused and answered) unless the sender may write */
static bool authorised(lcm_params_t *p, const ctrl_requester_t *who, int32_t fields)
{
    const uint32_t sender = who->sender_id > 0 ? (uint32_t)who->sender_id : 0u;
    const ctl_auth_result_t r = ctl_auth_write(p->auth, sender);
    if (r == CTL_AUTH_OK)
        return true;
    char why[200];
    ctrl_config_auth_reason(p->auth->writer, who->sender_id, why, sizeof why);
    refuse(p, why);
    const int result = r == CTL_AUTH_DISABLED ? SATMD_CTRL_CONFIG_ACK_RESULT_DENIED
                                              : SATMD_CTRL_CONFIG_ACK_RESULT_SENDER;
    for (int id = 0; id < (int)CTL_P_COUNT; ++id) {
        if (!(fields & ((int32_t)1 << id)))
            continue;
        const ctl_param_desc_t *d = ctl_param_by_online_id((ctl_param_t)id);
        ctl_pq_refuse(p->q); /* the guard counted the write refused */
        answer(p, who, d, in_force(p, d), result, why);
    }
    return false;
}

void lcm_params_take(lcm_params_t *p, const void *data, uint32_t size)
{
    satmd_ctrl_params m;
    if (satmd_ctrl_params_decode(data, 0, (int)size, &m) < 0) {
        ctl_pq_refuse(p->q);
        snprintf(p->last_reject, sizeof p->last_reject,
                 "ctrl_params message of %u bytes failed to decode", (unsigned)size);
        return;
    }
    p->last_request_id = m.request_id;
    const ctrl_requester_t who = {m.request_id, m.sender_id};
    const int32_t known = known_mask();
    if (!authorised(p, &who, m.mask & known)) {
        satmd_ctrl_params_decode_cleanup(&m);
        return;
    }
    if (m.mask & ~known) {
        char why[200];
        ctl_pq_refuse(p->q);
        snprintf(why, sizeof why, "mask 0x%x has unknown bits 0x%x (allowed 0x%x); those ignored",
                 (unsigned)m.mask, (unsigned)(m.mask & ~known), (unsigned)known);
        refuse(p, why);
        answer(p, &who, NULL, NAN, SATMD_CTRL_CONFIG_ACK_RESULT_UNKNOWN, why);
    }
    for (int id = 0; id < (int)CTL_P_COUNT; ++id)
        if (m.mask & known & ((int32_t)1 << id))
            queue_param(p, &who, (ctl_param_t)id,
                        lcm_online_get(&m, k_params_at, ctl_param_by_online_id((ctl_param_t)id)));
    satmd_ctrl_params_decode_cleanup(&m);
}

void lcm_params_result(lcm_params_t *p, const ctl_param_req_t *req, float old,
                       ctl_status_t status)
{
    const ctl_param_desc_t *d = ctl_param_by_online_id(req->id);
    /* tag is the parameter id: at most one request per parameter waits */
    const ctrl_requester_t *who = &p->who[req->tag < (uint32_t)CTL_P_COUNT ? req->tag : 0u];
    char line[200];
    if (status == CTL_OK)
        ctrl_param_report(req->id, req->value, status, p->quiet, line, sizeof line);
    else
        ctrl_param_report(req->id, req->value, status, p->quiet, p->last_reject,
                          sizeof p->last_reject);
    if (status == CTL_OK) {
        answer(p, who, d, (double)req->value, SATMD_CTRL_CONFIG_ACK_RESULT_OK, "");
        if (d != NULL && p->nt != NULL)
            ctrl_notify_change(p->nt, d, (double)old, (double)req->value,
                               SATMD_CTRL_PARAM_CHANGE_SOURCE_PARAMS, who);
        return;
    }
    answer(p, who, d, in_force(p, d),
           status == CTL_E_RANGE ? SATMD_CTRL_CONFIG_ACK_RESULT_RANGE
                                 : SATMD_CTRL_CONFIG_ACK_RESULT_UNKNOWN,
           p->last_reject);
}
