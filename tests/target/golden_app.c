/*
 * Golden vector of the loop body (ctl_app over satmd/port.h): this file is
 * the port, driven by a fixed script, so host and Cortex-M4F run the same
 * ticks, time stamps, parameter requests and missing samples, and must print
 * the same line. Script (500 Hz nominal):
 *   time stamps with +-2 us jitter, one tick 3 ms late (tick 400);
 *   one tick whose work takes 2.5 ms (tick 700): overrun, no watchdog kick;
 *   parameters: w = 300 (tick 200); w = -5 refused, law = VBG, unknown id 99
 *   refused (tick 500); 10 requests at once (tick 800), delivered one at a
 *   time as each is answered: 8 this tick (the bound), 2 next;
 *   samples missing for ticks 1000..1009 (fail-safe after 5).
 */
#include <string.h>

#include "golden.h"
#include "golden_text.h"
#include "satmd/ctl_app.h"
#include "satmd/port.h"

#define APP_TICKS 1500u
#define APP_PERIOD_US 2000u

typedef struct {
    golden_sig_t sig;
    uint32_t tick;       /* ticks handed out */
    uint64_t t_tick_us;
    bool time_is_end;    /* port_time_us: second call of a tick */
    uint32_t pending;    /* parameter requests left in this tick's queue */
    uint32_t queued_at;  /* tick whose queue is being drained */
    uint32_t q_pos;
    uint32_t h;
    uint32_t kicks;
    uint32_t results;
    ctl_app_t *app;
} app_port_t;

static app_port_t gp;

static void hash_u32(uint32_t w) { gp.h = fnv_u32(gp.h, w); }

static void hash_f32(float f) { gp.h = fnv_f32(gp.h, f); }

typedef struct {
    uint32_t tick;
    ctl_param_t id;
    float value;
} request_t;

static const request_t requests[] = {
    {200u, CTL_P_W_PER_S, 300.0f},
    {500u, CTL_P_W_PER_S, -5.0f},
    {500u, CTL_P_LAW, 2.0f},
    {500u, (ctl_param_t)99, 0.0f},
    {800u, CTL_P_CMD_ON_V, 9.0f}, {800u, CTL_P_CMD_ON_V, 9.1f}, {800u, CTL_P_CMD_ON_V, 9.2f},
    {800u, CTL_P_CMD_ON_V, 9.3f}, {800u, CTL_P_CMD_ON_V, 9.4f}, {800u, CTL_P_CMD_ON_V, 9.5f},
    {800u, CTL_P_CMD_ON_V, 9.6f}, {800u, CTL_P_CMD_ON_V, 9.7f}, {800u, CTL_P_CMD_ON_V, 9.8f},
    {800u, CTL_P_CMD_ON_V, 9.9f},
};

#define N_REQUESTS (sizeof requests / sizeof requests[0])

/* The host link delivers the next request that is due once the queue is
 * empty or the previous one is answered (port_param_result): one at a time,
 * so that the bound per tick, not the queue's newest-wins rule, spreads the
 * burst of tick 800 over two ticks. */
static void push_due(void)
{
    const uint32_t k = gp.tick - 1u;
    if ((gp.q_pos < N_REQUESTS) && (requests[gp.q_pos].tick <= k) &&
        (ctl_pq_pending(&gp.app->params) == 0u)) {
        (void)ctl_pq_push(&gp.app->params, requests[gp.q_pos].id, requests[gp.q_pos].value,
                          gp.q_pos, NULL);
        gp.q_pos++;
    }
}

bool port_wait_tick(uint64_t *t_us)
{
    if (gp.tick >= APP_TICKS) {
        return false;
    }
    const int32_t jitter = (int32_t)((gp.tick * 7u) % 5u) - 2;
    gp.t_tick_us += (uint64_t)((int64_t)APP_PERIOD_US + jitter);
    if (gp.tick == 400u) {
        gp.t_tick_us += 3000u;
    }
    gp.tick++;
    gp.time_is_end = false;
    *t_us = gp.t_tick_us;
    /* the tick's sample up into the application's FIFO */
    ctl_app_sample_t *smp = ctl_app_push_sample(gp.app);
    memset(&smp->in, 0, sizeof smp->in);
    golden_sig_next(&gp.sig, &smp->in);
    const uint32_t k = gp.tick - 1u;
    if ((k >= 1000u) && (k < 1010u)) {
        smp->in.valid = false;
    }
    smp->seq = (int64_t)k;
    smp->stamp = gp.t_tick_us;
    smp->last = false;
    push_due(); /* a parameter request up into the application's queue */
    return true;
}

uint64_t port_time_us(void)
{
    const uint32_t k = gp.tick - 1u;
    if (!gp.time_is_end) {
        gp.time_is_end = true;
        return gp.t_tick_us + 5u;
    }
    const uint32_t work_us = (k == 700u) ? 2500u : (150u + (k % 11u));
    return gp.t_tick_us + 5u + work_us;
}

void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    (void)old;
    hash_u32(gp.tick);
    hash_u32((uint32_t)req->id);
    hash_f32(req->value);
    hash_u32((uint32_t)status);
    gp.results++;
    push_due();
}

void port_write_command(const ctl_out_t *out, const ctl_app_sample_t *smp)
{
    (void)smp;
    hash_f32(out->cmd_V);
    hash_u32(out->flags);
    hash_f32(out->s);
}

void port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out,
                            const ctl_loop_stats_t *stats)
{
    (void)out;
    hash_u32(stats->period_us);
    hash_u32(stats->jitter_us);
    hash_u32(stats->exec_us);
    hash_u32(stats->overruns);
    hash_f32(ctl->cfg.w_per_s);
    hash_u32((uint32_t)ctl->cfg.law);
}

void port_watchdog_kick(void) { gp.kicks++; }

/* ---- the vector --------------------------------------------------------------- */

bool golden_run_app(golden_write_fn write)
{
    static ctl_app_t app;
    memset(&gp, 0, sizeof gp);
    gp.h = FNV_OFFSET;
    gp.app = &app;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    golden_sig_init(&gp.sig, cfg.rate_hz, 18.0f, 28.0f, APP_TICKS, 51u);
    const bool init_ok = ctl_app_init(&app, &cfg) == CTL_OK;
    const uint32_t ran = init_ok ? ctl_app_run(&app) : 0u;
    const ctl_loop_stats_t *st = &app.stats;

    line_t l = {{0}, 0u};
    ln_str(&l, "app");
    ln_ku(&l, "ticks", ran);
    ln_ku(&l, "kicks", gp.kicks);
    ln_ku(&l, "overruns", st->overruns);
    /* the application's count of the requests' outcomes */
    ln_ku(&l, "applied", app.params.accepted);
    ln_ku(&l, "refused", app.params.rejected);
    ln_ku(&l, "period_min_us", st->period_min_us);
    ln_ku(&l, "period_max_us", st->period_max_us);
    ln_ku(&l, "jitter_max_us", st->jitter_max_us);
    ln_ku(&l, "exec_max_us", st->exec_max_us);
    ln_ku(&l, "failsafe", app.ctl.counters.failsafe_steps);
    ln_kx(&l, "hash", gp.h);
    const bool ok = init_ok && (ran == APP_TICKS) && (st->overruns == 1u) &&
                    (gp.kicks == APP_TICKS - 1u) && (app.params.accepted == 12u) &&
                    (app.params.rejected == 2u) && (gp.results == N_REQUESTS) &&
                    (app.ctl.counters.failsafe_steps > 0u) && (st->period_max_us >= 4998u);
    ln_str(&l, ok ? " ok" : " FAIL");
    ln_emit(&l, write);
    return ok;
}
