/* satmd-ctrl: answers and change announcements on LCM (ctrl_notify.h). */
#include "ctrl_notify.h"

#include <string.h>
#include <sys/time.h>

#include "satmd/ctl_cfgsrv.h"

static int64_t now_us(void)
{
    struct timeval tv;
    gettimeofday(&tv, NULL);
    return (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
}

void ctrl_notify_init(ctrl_notify_t *n, lcm_t *lc, const uint32_t *step)
{
    memset(n, 0, sizeof *n);
    n->lc = lc;
    n->step = step;
}

void ctrl_notify_ack(ctrl_notify_t *n, satmd_ctrl_config_ack *a)
{
    a->utime = now_us();
    n->acks++;
    if (n->lc != NULL)
        satmd_ctrl_config_ack_publish(n->lc, CTRL_CH_CONFIG_ACK, a);
}

void ctrl_notify_change(ctrl_notify_t *n, const ctl_param_desc_t *d, double old_value,
                        double new_value, int source, const ctrl_requester_t *who)
{
    satmd_ctrl_param_change m;
    memset(&m, 0, sizeof m);
    m.utime = now_us();
    m.step = n->step != NULL ? (int64_t)*n->step : 0;
    m.request_id = who->request_id;
    m.sender_id = who->sender_id;
    m.source = (int8_t)source;
    m.key = (char *)d->key;
    m.unit = (char *)d->unit;
    m.old_value = old_value;
    m.new_value = new_value;
    m.changes = ++n->changes;
    if (n->lc != NULL)
        satmd_ctrl_param_change_publish(n->lc, CTRL_CH_PARAM_CHANGE, &m);
}

void ctrl_notify_changes(ctrl_notify_t *n, const ctl_cfgsrv_t *srv, const ctl_t *ctl, int source,
                         const ctrl_requester_t *who)
{
    const uint32_t count = (uint32_t)ctl_params_count();
    float old = 0.0f, now = 0.0f;
    for (uint32_t i = ctl_cfgsrv_next_change(srv, ctl, 0u, &old, &now); i < count;
         i = ctl_cfgsrv_next_change(srv, ctl, i + 1u, &old, &now))
        ctrl_notify_change(n, &ctl_params_table()[i], (double)old, (double)now, source, who);
}

