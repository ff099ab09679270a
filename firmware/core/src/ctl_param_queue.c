/* satmd firmware core: online parameter request queue; see satmd/ctl_param_queue.h. */
#include "satmd/ctl_param_queue.h"

#include <string.h>

void ctl_pq_init(ctl_param_queue_t *q)
{
    (void)memset(q, 0, sizeof *q);
}

bool ctl_pq_push(ctl_param_queue_t *q, ctl_param_t id, float value)
{
    if (q->n == CTL_PARAM_QUEUE_LEN) {
        q->dropped++;
        q->rejected++;
        return false;
    }
    const uint32_t at = (q->head + q->n) % CTL_PARAM_QUEUE_LEN;
    q->q[at].id = id;
    q->q[at].value = value;
    q->n++;
    return true;
}

bool ctl_pq_pop(ctl_param_queue_t *q, ctl_param_t *id, float *value)
{
    if (q->n == 0u) {
        return false;
    }
    *id = q->q[q->head].id;
    *value = q->q[q->head].value;
    q->head = (q->head + 1u) % CTL_PARAM_QUEUE_LEN;
    q->n--;
    return true;
}

uint32_t ctl_pq_pending(const ctl_param_queue_t *q)
{
    return q->n;
}

void ctl_pq_count(ctl_param_queue_t *q, ctl_status_t status)
{
    if (status == CTL_OK) {
        q->accepted++;
    } else {
        q->rejected++;
    }
}

void ctl_pq_refuse(ctl_param_queue_t *q)
{
    q->rejected++;
}
