/*
 * satmd-ctrl: satmd/port.h for ctl_app, forwarded to the transport main()
 * chose (ctrl_port_use: one table of ctrl_port_ops_t, filled once).
 */
#include <stddef.h>

#include "satmd/port.h"

#include "ctrl_loop.h"

static const ctrl_port_ops_t *g_ops;

void ctrl_port_use(const ctrl_port_ops_t *ops) { g_ops = ops; }

bool port_wait_tick(uint64_t *t_us) { return g_ops->wait_tick(t_us); }

void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    g_ops->param_result(req, old, status);
}

void port_write_command(const ctl_out_t *out, const ctl_app_sample_t *smp)
{
    g_ops->write_command(out, smp);
}

void port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out, const ctl_loop_stats_t *stats)
{
    g_ops->publish_telemetry(ctl, out, stats);
}

/* A Linux process has no hardware watchdog; the rig's command timeout
 * (lockstep) and fail-safe voltage cover a dead controller. */
void port_watchdog_kick(void) {}

uint64_t port_time_us(void) { return g_ops->time_us(); }
