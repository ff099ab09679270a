/* satmd-ctrl over LCM: the operator request queue (ctrl_lcm_req.h). */
#include "ctrl_lcm_req.h"

#include <math.h>
#include <string.h>

#include "lcmtypes/satmd_ctrl_config_req.h"
#include "lcmtypes/satmd_ctrl_params.h"
#include "satmd_io/rt_util.h"

#define REQ_PER_STEP 4u
#define REQ_RATE_PER_S 200.0 /* per sender id */
#define REQ_BURST 50.0

void lcm_reqq_init(lcm_reqq_t *q, const ctl_auth_t *auth, double period_us)
{
    memset(q, 0, sizeof *q);
    q->auth = auth;
    q->period_us = period_us;
    q->budget = (double)REQ_PER_STEP;
    q->budget_t_us = rt_mono_us();
}

/* the sender id of a request and whether it is a read (false: undecodable) */
static bool req_sender(int kind, const void *data, uint32_t size, int *sender, bool *read)
{
    if (kind == REQ_PARAMS) {
        satmd_ctrl_params m;
        if (satmd_ctrl_params_decode(data, 0, (int)size, &m) < 0)
            return false;
        *sender = m.sender_id;
        *read = false;
        satmd_ctrl_params_decode_cleanup(&m);
        return true;
    }
    satmd_ctrl_config_req q;
    if (satmd_ctrl_config_req_decode(data, 0, (int)size, &q) < 0)
        return false;
    *sender = q.sender_id;
    *read = q.op == SATMD_CTRL_CONFIG_REQ_OP_GET;
    satmd_ctrl_config_req_decode_cleanup(&q);
    return true;
}

/* false when the sender is over its rate (the authorised writer's writes never are) */
static bool req_within_rate(lcm_reqq_t *q, int sender, bool read)
{
    const uint32_t id = sender > 0 ? (uint32_t)sender : 0u;
    if (!read && ctl_auth_check(q->auth, id) == CTL_AUTH_OK)
        return true;
    req_bucket_t *b = &q->bucket[id & 127u];
    const double now = rt_mono_us();
    if (b->t_us == 0.0)
        b->tokens = REQ_BURST;
    else
        b->tokens = fmin(REQ_BURST, b->tokens + (now - b->t_us) * 1e-6 * REQ_RATE_PER_S);
    b->t_us = now;
    if (b->tokens < 1.0)
        return false;
    b->tokens -= 1.0;
    return true;
}

void lcm_reqq_push(lcm_reqq_t *q, int kind, const void *data, uint32_t size)
{
    int sender = -1000;
    bool read = false;
    if (size <= REQ_BYTES && req_sender(kind, data, size, &sender, &read) &&
        !req_within_rate(q, sender, read)) {
        q->limited++;
        return;
    }
    const bool free = kind == REQ_PARAMS && sender > 0 &&
                      ctl_auth_check(q->auth, (uint32_t)sender) == CTL_AUTH_OK;
    if (q->n == REQ_QUEUE) {
        q->dropped++;
        return;
    }
    if (size > REQ_BYTES) {
        q->oversize++; /* no request of ours is that large: counted as undecodable */
        size = 0;
    }
    lcm_req_t *r = &q->req[(q->head + q->n) % REQ_QUEUE];
    r->kind = (uint8_t)kind;
    r->free = free;
    r->deferred = false;
    r->size = (uint16_t)size;
    memcpy(r->data, data, size);
    q->n++;
}

void lcm_reqq_refill(lcm_reqq_t *q)
{
    const double now = rt_mono_us();
    q->budget = fmin((double)REQ_PER_STEP,
                     q->budget + (now - q->budget_t_us) * (double)REQ_PER_STEP / q->period_us);
    q->budget_t_us = now;
}

const lcm_req_t *lcm_reqq_next(lcm_reqq_t *q)
{
    const lcm_req_t *r = &q->req[q->head];
    if (q->n == 0 || (!r->free && q->budget < 1.0))
        return NULL;
    q->head = (q->head + 1u) % REQ_QUEUE;
    q->n--;
    q->budget -= r->free ? 0.0 : 1.0;
    q->served++;
    return r;
}

void lcm_reqq_defer(lcm_reqq_t *q)
{
    for (unsigned k = 0; k < q->n; ++k) {
        lcm_req_t *r = &q->req[(q->head + k) % REQ_QUEUE];
        if (!r->deferred) {
            r->deferred = true;
            q->deferred++;
        }
    }
}
