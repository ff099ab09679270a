/* satmd application layer: online parameter request queue; see satmd/ctl_param_queue.h. */
#include "satmd/ctl_param_queue.h"

#include <math.h>
#include <string.h>

#include "satmd/ctl_params.h"
#include "satmd/port.h"

void ctl_pq_init(ctl_param_queue_t *q)
{
    (void)memset(q, 0, sizeof *q);
}

/* slot of the queued request for id, or CTL_PARAM_QUEUE_LEN */
static uint32_t find(const ctl_param_queue_t *q, ctl_param_t id)
{
    uint32_t found = CTL_PARAM_QUEUE_LEN;
    for (uint32_t i = 0u; (i < q->n) && (found == CTL_PARAM_QUEUE_LEN); ++i) {
        const uint32_t at = (q->head + i) % CTL_PARAM_QUEUE_LEN;
        if (q->q[at].id == id) {
            found = at;
        }
    }
    return found;
}

ctl_pq_push_t ctl_pq_push(ctl_param_queue_t *q, ctl_param_t id, float value, uint32_t tag,
                          uint32_t *replaced_tag)
{
    ctl_pq_push_t r = CTL_PQ_QUEUED;
    uint32_t at = find(q, id);
    if (at != CTL_PARAM_QUEUE_LEN) {
        if (replaced_tag != NULL) {
            *replaced_tag = q->q[at].tag;
        }
        q->superseded++;
        r = CTL_PQ_REPLACED;
    } else if (q->n == CTL_PARAM_QUEUE_LEN) {
        q->dropped++;
        q->rejected++;
        r = CTL_PQ_FULL;
    } else {
        at = (q->head + q->n) % CTL_PARAM_QUEUE_LEN;
        q->q[at].id = id;
        q->n++;
    }
    if (r != CTL_PQ_FULL) {
        q->q[at].value = value;
        q->q[at].tag = tag;
    }
    return r;
}

bool ctl_pq_pop(ctl_param_queue_t *q, ctl_param_req_t *req)
{
    if (q->n == 0u) {
        return false;
    }
    *req = q->q[q->head];
    q->head = (q->head + 1u) % CTL_PARAM_QUEUE_LEN;
    q->n--;
    return true;
}

uint32_t ctl_pq_take(ctl_param_queue_t *q, ctl_t *ctl, uint32_t max)
{
    ctl_param_req_t req;
    uint32_t i = 0u;
    while ((i < max) && ctl_pq_pop(q, &req)) {
        const ctl_param_desc_t *d = ctl_param_by_online_id(req.id);
        const float old = (d != NULL) ? ctl_params_value(&ctl->cfg, &ctl->pending, d) : NAN;
        const ctl_status_t st = ctl_set_param(ctl, req.id, req.value);
        if (st == CTL_OK) {
            q->accepted++;
        } else {
            q->rejected++;
        }
        port_param_result(&req, old, st);
        ++i;
    }
    return i;
}

uint32_t ctl_pq_pending(const ctl_param_queue_t *q)
{
    return q->n;
}

void ctl_pq_refuse(ctl_param_queue_t *q)
{
    q->rejected++;
}
