/* satmd control loop body over satmd/port.h and its sample FIFO; see satmd/ctl_app.h. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "satmd/ctl.h"
#include "satmd/ctl_app.h"
#include "satmd/port.h"

static uint32_t clamp_u32(uint64_t v)
{
    return (v > (uint64_t)UINT32_MAX) ? UINT32_MAX : (uint32_t)v;
}

ctl_status_t ctl_app_init(ctl_app_t *app, const ctl_config_t *cfg)
{
    const ctl_status_t st = ctl_init(&app->ctl, cfg);
    if (st != CTL_OK) {
        return st;
    }
    const ctl_loop_stats_t zero = {0u, 0u, 0u, 0u, UINT32_MAX, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u};
    app->stats = zero;
    app->out = app->ctl.last;
    app->status = CTL_OK;
    /* nominal period rounded to whole microseconds */
    const float period_us = (1.0e6f / cfg->rate_hz) + 0.5f;
    app->period_nom_us = (uint32_t)period_us;
    app->have_tick = false;
    app->newest_only = false;
    app->fifo_head = 0u;
    app->fifo_n = 0u;
    (void)memset(&app->missing, 0, sizeof app->missing); /* valid false */
    ctl_pq_init(&app->params);
    return CTL_OK;
}

void ctl_app_keep_newest(ctl_app_t *app, bool newest_only)
{
    app->newest_only = newest_only;
}

ctl_app_sample_t *ctl_app_push_sample(ctl_app_t *app)
{
    const uint32_t room = app->newest_only ? 1u : CTL_APP_FIFO_LEN;
    if (app->fifo_n >= room) {
        /* the oldest goes: the step takes the newest only, or the loop is far behind */
        uint32_t *dropped =
            app->newest_only ? &app->stats.samples_superseded : &app->stats.samples_overflow;
        (*dropped)++;
        app->fifo_head = (app->fifo_head + 1u) % CTL_APP_FIFO_LEN;
        app->fifo_n--;
    }
    ctl_app_sample_t *slot = &app->fifo[(app->fifo_head + app->fifo_n) % CTL_APP_FIFO_LEN];
    app->fifo_n++;
    return slot;
}

const ctl_app_sample_t *ctl_app_next_sample(const ctl_app_t *app)
{
    return (app->fifo_n > 0u) ? &app->fifo[app->fifo_head] : NULL;
}

/* Tick-to-tick period and jitter into the stats; the period for ctl_step. */
static float measure_period(ctl_app_t *app, uint64_t t_tick)
{
    ctl_loop_stats_t *st = &app->stats;
    float period_s = app->ctl.input_d.period_nom_s;
    if (app->have_tick) {
        const uint64_t dt = (t_tick >= st->t_us) ? (t_tick - st->t_us) : 0u;
        const uint32_t p = clamp_u32(dt);
        st->period_us = p;
        if (p < st->period_min_us) {
            st->period_min_us = p;
        }
        if (p > st->period_max_us) {
            st->period_max_us = p;
        }
        st->jitter_us = (p > app->period_nom_us) ? (p - app->period_nom_us) : (app->period_nom_us - p);
        if (st->jitter_us > st->jitter_max_us) {
            st->jitter_max_us = st->jitter_us;
        }
        period_s = (float)p * 1.0e-6f;
    }
    st->t_us = t_tick;
    app->have_tick = true;
    return period_s;
}

uint32_t ctl_app_take_params(ctl_app_t *app, uint32_t max)
{
    return ctl_pq_take(&app->params, &app->ctl, max);
}

bool ctl_app_step(ctl_app_t *app)
{
    uint64_t t_tick = 0u;
    if (!port_wait_tick(&t_tick)) {
        return false;
    }
    const uint64_t t_start = port_time_us();
    ctl_loop_stats_t *st = &app->stats;
    const float period_s = measure_period(app, t_tick);

    /* parameters first: accepted values apply in this tick's ctl_step() */
    (void)ctl_app_take_params(app, CTL_APP_MAX_PARAMS_PER_TICK);

    /* the oldest sample, stepped on in its slot; none: a missing one */
    ctl_app_sample_t *smp = NULL;
    ctl_in_t *in = &app->missing;
    if (app->fifo_n > 0u) {
        smp = &app->fifo[app->fifo_head];
        app->fifo_head = (app->fifo_head + 1u) % CTL_APP_FIFO_LEN;
        app->fifo_n--;
        in = &smp->in;
    }
    in->period_s = period_s;
    app->status = ctl_step(&app->ctl, in, &app->out);
    port_write_command(&app->out, smp);

    st->ticks++;
    const uint64_t t_end = port_time_us();
    st->exec_us = clamp_u32((t_end >= t_start) ? (t_end - t_start) : 0u);
    if (st->exec_us > st->exec_max_us) {
        st->exec_max_us = st->exec_us;
    }
    const bool on_time = st->exec_us <= app->period_nom_us;
    if (!on_time) {
        st->overruns++;
    }
    port_publish_telemetry(&app->ctl, &app->out, st);
    if (on_time) {
        st->watchdog_kicks++;
        port_watchdog_kick();
    }
    return true;
}

uint32_t ctl_app_run(ctl_app_t *app)
{
    uint32_t n = 0u;
    while (ctl_app_step(app)) {
        ++n;
    }
    return n;
}
