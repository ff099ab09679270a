/*
 * The loop body over the port contract (ctl_app.c) with a scripted port
 * implemented here: order of the calls, parameter draining (bounded per
 * tick, applied in the same tick), loop statistics (period, jitter, exec
 * time, overruns) and the watchdog kicked only on ticks that finished on
 * time. The port's clock is scripted, so nothing depends on the wall clock.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "satmd/ctl.h"
#include "satmd/ctl_app.h"
#include "satmd/ctl_params.h"
#include "satmd/port.h"

/* ---- scripted port ---- */
static struct {
    uint64_t now_us;
    uint32_t ticks_left;
    uint32_t period_us[64];   /* tick-to-tick spacing script (0: nominal) */
    uint32_t exec_us[64];     /* how long the "work" takes per tick */
    uint32_t tick;
    int reads_in_tick;        /* port_time_us calls within the tick */
    /* the outcomes of the parameter requests */
    ctl_status_t results[32];
    int n_results;
    /* observations */
    int writes, telemetry, kicks;
    char trace[64];
    int trace_len;
    float last_cmd_V;
    bool sample_valid;
    bool no_sample;           /* the driver received nothing this tick */
    ctl_app_t *app;           /* where the driver hands its samples */
    int64_t last_seq;         /* seq of the sample port_write_command got (-1: none) */
} P;

static void trace(char c)
{
    if (P.trace_len < (int)sizeof P.trace - 1) {
        P.trace[P.trace_len++] = c;
    }
}

bool port_wait_tick(uint64_t *t_us)
{
    if (P.ticks_left == 0u) {
        return false;
    }
    P.ticks_left--;
    const uint32_t dt = P.period_us[P.tick % 64u] ? P.period_us[P.tick % 64u] : 2000u;
    P.now_us += dt;
    *t_us = P.now_us;
    P.reads_in_tick = 0;
    if (P.tick == 0u) {
        P.trace_len = 0;
    }
    trace('T');
    if (!P.no_sample && P.app != NULL) {
        /* the driver hands its sample up into the application's FIFO */
        trace('R');
        ctl_app_sample_t *smp = ctl_app_push_sample(P.app);
        memset(&smp->in, 0, sizeof smp->in);
        smp->in.valid = P.sample_valid;
        smp->in.disp_m = 2e-5f;
        smp->in.vel_mps = -1e-3f;
        smp->in.relvel_mps = 1e-2f;
        smp->in.period_s = 123.0f; /* must be overwritten by ctl_app */
        smp->seq = (int64_t)P.tick + 1000;
    }
    return true;
}

void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    (void)req;
    (void)old;
    trace('P');
    P.results[P.n_results++ % 32] = status;
}

void port_write_command(const ctl_out_t *out, const ctl_app_sample_t *smp)
{
    trace('W');
    P.last_seq = smp != NULL ? smp->seq : -1;
    P.writes++;
    P.last_cmd_V = out->cmd_V;
}

void port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out, const ctl_loop_stats_t *stats)
{
    (void)ctl;
    (void)out;
    (void)stats;
    trace('Y');
    P.telemetry++;
}

void port_watchdog_kick(void)
{
    trace('K');
    P.kicks++;
    P.tick++;
}

uint64_t port_time_us(void)
{
    /* first call in a tick: start of work; second: end of work */
    const uint64_t t = P.now_us + (P.reads_in_tick > 0 ? P.exec_us[P.tick % 64u] : 0u);
    P.reads_in_tick++;
    return t;
}

static void port_reset(void)
{
    memset(&P, 0, sizeof P);
    P.sample_valid = true;
}

static void init_app(ctl_app_t *app)
{
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    cfg.sense = CTL_SENSE_IDEAL;
    assert_int_equal(ctl_app_init(app, &cfg), CTL_OK);
    P.app = app;
    assert_int_equal(app->period_nom_us, 2000u);
}

static void test_call_order_and_command(void **state)
{
    (void)state;
    port_reset();
    static ctl_app_t app;
    init_app(&app);
    P.ticks_left = 3u;
    for (int i = 0; i < 3; ++i) {
        P.exec_us[i] = 100u;
    }
    assert_true(ctl_app_step(&app));
    /* tick (the sample up into the FIFO), no parameter request, write, telemetry, kick */
    P.trace[P.trace_len] = '\0';
    assert_string_equal(P.trace, "TRWYK");
    assert_true(P.last_cmd_V == 10.0f); /* DaVBG ON for this sample */
    assert_int_equal(ctl_app_run(&app), 2u);
    assert_false(ctl_app_step(&app)); /* port ended the loop */
    assert_int_equal(app.stats.ticks, 3u);
    assert_int_equal(P.writes, 3);
    assert_int_equal(P.telemetry, 3);
    assert_int_equal(P.kicks, 3);
    /* the app, not the port, sets period_s: no period fault was flagged */
    assert_int_equal(app.ctl.counters.period_faults, 0u);
}

static void test_params_drained_bounded_and_applied_same_tick(void **state)
{
    (void)state;
    port_reset();
    static ctl_app_t app;
    init_app(&app);
    P.ticks_left = 3u;
    /* 10 requests (one per online id 1 .. 10, one out of range), pushed up by the
     * driver: 8 handled in tick 1 (bound), 2 in tick 2 with a new one */
    for (uint32_t id = 1u; id <= 10u; ++id) {
        const ctl_param_desc_t *d = ctl_param_by_online_id((ctl_param_t)id);
        float v = ctl_params_value(&app.ctl.cfg, &app.ctl.pending, d); /* in force: valid */
        v = (id == CTL_P_W_PER_S) ? 10.0f : (id == 4u) ? -5.0f : v;
        assert_int_equal(ctl_pq_push(&app.params, (ctl_param_t)id, v, id, NULL), CTL_PQ_QUEUED);
    }
    assert_true(ctl_app_step(&app));
    assert_int_equal(ctl_pq_pending(&app.params), 2u);
    assert_int_equal(app.params.accepted, 7u);
    assert_int_equal(app.params.rejected, 1u);
    assert_int_equal(P.results[3], CTL_E_RANGE);
    /* w = 10 applied in this very tick: s = 2e-4 - 1e-3 < 0, relvel > 0 -> OFF */
    assert_true(P.last_cmd_V == 0.0f);
    assert_true(app.out.flags & CTL_F_PARAM_REJECTED);
    assert_int_equal(ctl_pq_push(&app.params, CTL_P_W_PER_S, 115.0f, 11u, NULL), CTL_PQ_QUEUED);
    assert_true(ctl_app_step(&app));
    assert_int_equal(ctl_pq_pending(&app.params), 0u);
    assert_true(app.ctl.cfg.w_per_s == 115.0f);
    assert_true(P.last_cmd_V == 10.0f);
    assert_int_equal(app.params.accepted, 10u);
}

static void test_stats_jitter_overrun_watchdog(void **state)
{
    (void)state;
    port_reset();
    static ctl_app_t app;
    init_app(&app);
    /* periods: nominal, +300 us late, -150 us early, nominal; exec: one overrun */
    const uint32_t per[6] = {2000u, 2000u, 2300u, 1850u, 2000u, 2000u};
    const uint32_t exe[6] = {120u, 150u, 2500u, 90u, 2000u, 100u};
    memcpy(P.period_us, per, sizeof per);
    memcpy(P.exec_us, exe, sizeof exe);
    P.ticks_left = 6u;
    /* the script index is set per tick here (a missing kick must not shift it) */
    uint32_t kicks_before = 0;
    for (int i = 0; i < 6; ++i) {
        P.tick = (uint32_t)i;
        kicks_before = (uint32_t)P.kicks;
        assert_true(ctl_app_step(&app));
        const bool kicked = (uint32_t)P.kicks > kicks_before;
        assert_int_equal(kicked, exe[i] <= 2000u);
    }
    const ctl_loop_stats_t *s = &app.stats;
    print_message("ticks %u exec max %u us, period min %u max %u us, jitter max %u us, overruns %u, "
                  "kicks %u\n", (unsigned)s->ticks, (unsigned)s->exec_max_us, (unsigned)s->period_min_us,
                  (unsigned)s->period_max_us, (unsigned)s->jitter_max_us, (unsigned)s->overruns,
                  (unsigned)s->watchdog_kicks);
    assert_int_equal(s->ticks, 6u);
    assert_int_equal(s->exec_max_us, 2500u);
    assert_int_equal(s->period_min_us, 1850u);
    assert_int_equal(s->period_max_us, 2300u);
    assert_int_equal(s->jitter_max_us, 300u);
    assert_int_equal(s->overruns, 1u);
    assert_int_equal(s->watchdog_kicks, 5u);
    assert_int_equal(P.kicks, 5);
    /* 2300 and 1850 us are within 50 % of 2000: no period fault */
    assert_int_equal(app.ctl.counters.period_faults, 0u);
}

static void test_missing_samples_reach_failsafe_through_app(void **state)
{
    (void)state;
    port_reset();
    static ctl_app_t app;
    init_app(&app);
    P.ticks_left = 10u;
    P.sample_valid = false;
    for (int i = 0; i < 10; ++i) {
        assert_true(ctl_app_step(&app));
    }
    assert_true(P.last_cmd_V == 5.0f);
    assert_int_equal(app.status, CTL_E_STALE);
    assert_int_equal(app.ctl.counters.missing, 10u);
    assert_int_equal(app.ctl.counters.failsafe_steps, 6u);
    assert_int_equal(P.writes, 10); /* a command is written every tick regardless */
}

/* The FIFO: lockstep keeps every sample in order and drops the oldest when
 * full; newest-only keeps one; an empty FIFO is a missing sample (NULL to
 * the port's write). */
static void test_sample_fifo(void **state)
{
    (void)state;
    port_reset();
    static ctl_app_t app;
    init_app(&app);
    P.no_sample = true; /* this test pushes by hand */
    for (uint32_t i = 0; i < CTL_APP_FIFO_LEN + 3u; ++i) {
        ctl_app_sample_t *s = ctl_app_push_sample(&app);
        memset(&s->in, 0, sizeof s->in);
        s->in.valid = true;
        s->seq = (int64_t)i;
    }
    assert_int_equal(app.stats.samples_overflow, 3u);
    assert_int_equal(ctl_app_next_sample(&app)->seq, 3);
    P.ticks_left = CTL_APP_FIFO_LEN + 1u;
    for (uint32_t i = 0; i < CTL_APP_FIFO_LEN; ++i) {
        assert_true(ctl_app_step(&app));
        assert_int_equal(P.last_seq, (int64_t)i + 3);
    }
    assert_null(ctl_app_next_sample(&app));
    assert_true(ctl_app_step(&app));
    assert_int_equal(P.last_seq, -1); /* none waiting: missing */
    assert_int_equal(app.ctl.counters.missing, 1u);
    ctl_app_keep_newest(&app, true);
    for (int i = 0; i < 5; ++i) {
        ctl_app_sample_t *s = ctl_app_push_sample(&app);
        memset(&s->in, 0, sizeof s->in);
        s->seq = 100 + i;
    }
    assert_int_equal(app.stats.samples_superseded, 4u);
    assert_int_equal(ctl_app_next_sample(&app)->seq, 104);
    assert_int_equal(app.fifo_n, 1u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sample_fifo),
        cmocka_unit_test(test_call_order_and_command),
        cmocka_unit_test(test_params_drained_bounded_and_applied_same_tick),
        cmocka_unit_test(test_stats_jitter_overrun_watchdog),
        cmocka_unit_test(test_missing_samples_reach_failsafe_through_app),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
