/*
 * Controller behaviour a user relies on: configuration checks, online
 * parameter changes (w takes effect at the next step, not before),
 * parameter rejection with counters, NaN/Inf/out-of-range inputs rejected
 * and counted with a valid held output, stale inputs -> fail-safe and
 * recovery, period faults, determinism.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "satmd/ctl.h"

#define T_S 0.002f

static ctl_in_t accel_in(float a, float lvdt)
{
    ctl_in_t in = {0};
    in.period_s = T_S;
    in.valid = true;
    in.accel_primary_mps2 = a;
    in.lvdt_rel_m = lvdt;
    return in;
}

static ctl_in_t ideal_in(float x, float v, float rv)
{
    ctl_in_t in = {0};
    in.period_s = T_S;
    in.valid = true;
    in.disp_m = x;
    in.vel_mps = v;
    in.relvel_mps = rv;
    return in;
}

static void init_ideal(ctl_t *ctl)
{
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    cfg.sense = CTL_SENSE_IDEAL;
    assert_int_equal(ctl_init(ctl, &cfg), CTL_OK);
}

/* a rig-like sample sequence: 23 Hz, 0.7 m/s^2 table, 100 um relative */
static ctl_in_t rig_sample(int i)
{
    const double ph = 2.0 * 3.14159265358979 * 23.0 * i * 0.002;
    return accel_in((float)(0.7 * sin(ph)), (float)(1e-4 * sin(ph - 1.2)));
}

static void test_defaults_and_config_check(void **state)
{
    (void)state;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    const char *field = "x";
    assert_int_equal(ctl_config_check(&cfg, &field), CTL_OK);
    assert_null(field);
    assert_true(cfg.rate_hz == 500.0f && cfg.hp_order == 3u && cfg.hp_corner_hz == 1.5f);
    assert_true(cfg.law == CTL_LAW_DAVBG && cfg.w_per_s == 115.0f && cfg.stale_limit == 5u);

    /* one field at a time, each with the name it must report */
    typedef struct { const char *name; ctl_config_t cfg; } bad_t;
    bad_t b[24];
    int n = 0;
#define BAD(fld, val)             \
    do {                          \
        b[n].name = #fld;         \
        b[n].cfg = cfg;           \
        b[n].cfg.fld = val;       \
        n++;                      \
    } while (0)
    BAD(rate_hz, 5.0f);
    BAD(rate_hz, NAN);
    BAD(rate_hz, 1e6f);
    BAD(sense, (ctl_sense_t)7);
    BAD(hp_corner_hz, 0.0f);
    BAD(hp_corner_hz, 60.0f); /* >= 0.1 rate */
    BAD(hp_order, 1u);
    BAD(hp_order, 5u);
    BAD(relvel_src, (ctl_relvel_src_t)2);
    BAD(relvel_lp_hz, -1.0f);
    BAD(relvel_lp_hz, 300.0f);
    BAD(law, (ctl_law_t)4);
    BAD(w_per_s, -1.0f);
    BAD(w_per_s, INFINITY);
    BAD(cmd_on_V, 10.5f);
    BAD(cmd_off_V, -0.1f);
    BAD(cmd_passive_V, NAN);
    BAD(cmd_failsafe_V, 11.0f);
    BAD(stale_limit, 0u);
    BAD(accel_max_mps2, 0.0f);
    BAD(disp_max_m, -1.0f);
    BAD(vel_max_mps, NAN);
    for (int i = 0; i < n; ++i) {
        field = NULL;
        assert_int_equal(ctl_config_check(&b[i].cfg, &field), CTL_E_CONFIG);
        assert_non_null(field);
        assert_string_equal(field, b[i].name);
        ctl_t ctl;
        assert_int_equal(ctl_init(&ctl, &b[i].cfg), CTL_E_CONFIG);
    }
    print_message("%d bad configurations rejected, each naming its field\n", n);
}

static void test_status_names(void **state)
{
    (void)state;
    assert_string_equal(ctl_status_name(CTL_OK), "ok");
    assert_string_equal(ctl_status_name(CTL_E_STALE), "stale");
    assert_string_equal(ctl_status_name(CTL_E_RANGE), "range");
    assert_string_equal(ctl_status_name((ctl_status_t)42), "?");
}

/* DaVBG, ideal: x = 2e-5 m, x' = -1e-3 m/s, relvel = +1e-2 m/s.
 * w = 115: s = 2.3e-3 - 1e-3 > 0 -> ON; w = 10: s = 2e-4 - 1e-3 < 0 -> OFF. */
static void test_online_w_change_next_step(void **state)
{
    (void)state;
    ctl_t ctl;
    init_ideal(&ctl);
    ctl_out_t out;
    const ctl_in_t in = ideal_in(2e-5f, -1e-3f, 1e-2f);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_true(out.flags & CTL_F_ON);
    assert_true(out.cmd_V == 10.0f);

    assert_int_equal(ctl_set_param(&ctl, CTL_P_W, 10.0f), CTL_OK);
    /* not before the next step: the active configuration is unchanged */
    assert_true(ctl.cfg.w_per_s == 115.0f);
    assert_int_equal(ctl.counters.params_accepted, 1u);

    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_true(ctl.cfg.w_per_s == 10.0f);
    assert_int_equal(out.flags & CTL_F_ON, 0u);
    assert_true(out.cmd_V == 0.0f);
    assert_true(fabsf(out.s - (10.0f * 2e-5f - 1e-3f)) < 1e-9f);

    /* several requests before one step: the last value wins, all at once */
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W, 500.0f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W, 115.0f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_CMD_ON, 7.5f), CTL_OK);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_true(out.cmd_V == 7.5f);
    /* law change online: VBG s = x' < 0 with relvel > 0 -> OFF */
    assert_int_equal(ctl_set_param(&ctl, CTL_P_LAW, 2.0f), CTL_OK);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_int_equal(ctl.cfg.law, CTL_LAW_VBG);
    assert_true(out.cmd_V == 0.0f);
    assert_int_equal(ctl.counters.params_accepted, 5u);
    assert_int_equal(ctl.counters.params_rejected, 0u);
    assert_int_equal(out.flags & CTL_F_PARAM_REJECTED, 0u);
}

static void test_param_rejection_counted_and_flagged(void **state)
{
    (void)state;
    ctl_t ctl;
    init_ideal(&ctl);
    const struct { ctl_param_t id; float v; ctl_status_t st; } cases[] = {
        {CTL_P_W, -1.0f, CTL_E_RANGE},       {CTL_P_W, 2e6f, CTL_E_RANGE},
        {CTL_P_W, NAN, CTL_E_RANGE},         {CTL_P_W, INFINITY, CTL_E_RANGE},
        {CTL_P_LAW, 4.0f, CTL_E_RANGE},      {CTL_P_LAW, 1.5f, CTL_E_RANGE},
        {CTL_P_LAW, -1.0f, CTL_E_RANGE},     {CTL_P_CMD_ON, 10.5f, CTL_E_RANGE},
        {CTL_P_CMD_OFF, -0.01f, CTL_E_RANGE}, {CTL_P_CMD_FAILSAFE, NAN, CTL_E_RANGE},
        {(ctl_param_t)99, 1.0f, CTL_E_UNKNOWN}, {CTL_P_COUNT, 1.0f, CTL_E_UNKNOWN},
    };
    const size_t n = sizeof cases / sizeof cases[0];
    for (size_t i = 0; i < n; ++i) {
        assert_int_equal(ctl_set_param(&ctl, cases[i].id, cases[i].v), cases[i].st);
    }
    assert_int_equal(ctl.counters.params_rejected, (uint32_t)n);
    assert_int_equal(ctl.counters.params_accepted, 0u);
    assert_false(ctl.pending_dirty);
    ctl_out_t out;
    const ctl_in_t in = ideal_in(2e-5f, -1e-3f, 1e-2f);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_true(out.flags & CTL_F_PARAM_REJECTED); /* reported once ... */
    assert_true(ctl.cfg.w_per_s == 115.0f && ctl.cfg.law == CTL_LAW_DAVBG && ctl.cfg.cmd_on_V == 10.0f);
    assert_true(out.cmd_V == 10.0f);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_int_equal(out.flags & CTL_F_PARAM_REJECTED, 0u); /* ... then cleared */
    /* boundaries are accepted */
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W, 0.0f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W, 1e6f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_CMD_ON, 10.0f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_LAW, 0.0f), CTL_OK);
    print_message("%zu bad parameter requests refused and counted; boundaries accepted\n", n);
}

/* snapshot of the filter states: bad samples must not touch them */
static int states_equal(const ctl_t *a, const ctl_t *b)
{
    return memcmp(&a->vel_filt, &b->vel_filt, sizeof a->vel_filt) == 0 &&
           memcmp(&a->disp_filt, &b->disp_filt, sizeof a->disp_filt) == 0 &&
           memcmp(&a->relvel_filt, &b->relvel_filt, sizeof a->relvel_filt) == 0 &&
           a->lvdt_prev_m == b->lvdt_prev_m;
}

static void test_bad_inputs_rejected_output_held(void **state)
{
    (void)state;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    ctl_t ctl;
    assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
    ctl_out_t out, good;
    for (int i = 0; i < 400; ++i) {
        ctl_in_t in = rig_sample(i);
        assert_int_equal(ctl_step(&ctl, &in, &good), CTL_OK);
    }
    const struct { float a, lvdt; int nan; } bad[] = {
        {NAN, 0.0f, 1}, {INFINITY, 0.0f, 1}, {0.1f, -INFINITY, 1}, {0.1f, NAN, 1},
        {51.0f, 0.0f, 0}, {-1e9f, 0.0f, 0}, {0.1f, 0.0051f, 0}, {0.1f, -0.01f, 0},
    };
    /* interleave good samples so the stale limit (5) is never reached */
    uint32_t n_nan = 0, n_range = 0;
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        ctl_t before = ctl;
        ctl_in_t in = accel_in(bad[k].a, bad[k].lvdt);
        assert_int_equal(ctl_step(&ctl, &in, &out), CTL_E_INPUT);
        assert_true(isfinite(out.cmd_V) && out.cmd_V >= 0.0f && out.cmd_V <= 10.0f);
        assert_true(out.cmd_V == before.last.cmd_V); /* held */
        assert_true(out.disp_est_m == before.last.disp_est_m);
        assert_true(out.flags & CTL_F_INPUT_REJECTED);
        assert_int_equal(out.flags & CTL_F_FAILSAFE, 0u);
        assert_true(states_equal(&ctl, &before)); /* filters not fed */
        n_nan += (uint32_t)bad[k].nan;
        n_range += (uint32_t)!bad[k].nan;
        ctl_in_t g = rig_sample(400 + (int)k);
        assert_int_equal(ctl_step(&ctl, &g, &out), CTL_OK);
        assert_int_equal(out.flags & CTL_F_INPUT_REJECTED, 0u);
    }
    assert_int_equal(ctl.counters.rejected_nan, n_nan);
    assert_int_equal(ctl.counters.rejected_range, n_range);
    assert_int_equal(ctl.counters.failsafe_steps, 0u);
    /* the unused channel (accel_aux with LVDT relvel) is not checked */
    ctl_in_t in = rig_sample(500);
    in.accel_aux_mps2 = NAN;
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);

    /* ideal mode checks its own fields */
    ctl_t id;
    init_ideal(&id);
    ctl_in_t ii = ideal_in(NAN, 0.0f, 0.0f);
    assert_int_equal(ctl_step(&id, &ii, &out), CTL_E_INPUT);
    ii = ideal_in(0.0f, 2.0f, 0.0f); /* |vel| > vel_max_mps = 1 */
    assert_int_equal(ctl_step(&id, &ii, &out), CTL_E_INPUT);
    ii = ideal_in(0.0f, 0.0f, -INFINITY);
    assert_int_equal(ctl_step(&id, &ii, &out), CTL_E_INPUT);
    assert_int_equal(id.counters.rejected_nan, 2u);
    assert_int_equal(id.counters.rejected_range, 1u);
    /* before any good sample the held command is the fail-safe level */
    assert_true(out.cmd_V == cfg.cmd_failsafe_V);
    print_message("rejected: %u NaN/Inf, %u out of range; output held, filters untouched\n",
                  (unsigned)n_nan, (unsigned)n_range);
}

static void test_stale_failsafe_and_recovery(void **state)
{
    (void)state;
    ctl_t ctl;
    init_ideal(&ctl);
    ctl_out_t out;
    const ctl_in_t on_in = ideal_in(2e-5f, -1e-3f, 1e-2f); /* DaVBG ON: 10 V */
    assert_int_equal(ctl_step(&ctl, &on_in, &out), CTL_OK);
    assert_true(out.cmd_V == 10.0f);
    ctl_in_t missing = on_in;
    missing.valid = false;
    ctl_in_t nan_in = ideal_in(NAN, 0.0f, 0.0f);
    /* stale_limit 5: four bad samples hold, the fifth enters fail-safe */
    const ctl_in_t *seq[4] = {&missing, &nan_in, &missing, &nan_in};
    for (int i = 0; i < 4; ++i) {
        const ctl_status_t st = ctl_step(&ctl, seq[i], &out);
        assert_true(st == (seq[i] == &missing ? CTL_E_MISSING : CTL_E_INPUT));
        assert_true(out.cmd_V == 10.0f);
        assert_int_equal(out.flags & CTL_F_FAILSAFE, 0u);
    }
    for (int i = 0; i < 20; ++i) {
        assert_int_equal(ctl_step(&ctl, &missing, &out), CTL_E_STALE);
        assert_true(out.cmd_V == 5.0f);
        assert_true(out.flags & CTL_F_FAILSAFE);
        assert_true(out.flags & CTL_F_MISSING);
    }
    /* the fail-safe level is an online parameter too */
    assert_int_equal(ctl_set_param(&ctl, CTL_P_CMD_FAILSAFE, 2.0f), CTL_OK);
    assert_int_equal(ctl_step(&ctl, &nan_in, &out), CTL_E_STALE);
    assert_true(out.cmd_V == 2.0f);
    assert_true(out.flags & CTL_F_INPUT_REJECTED);
    assert_int_equal(ctl.counters.failsafe_steps, 21u);
    assert_int_equal(ctl.counters.missing, 22u);
    assert_int_equal(ctl.counters.rejected_nan, 3u);
    /* one good sample ends it */
    assert_int_equal(ctl_step(&ctl, &on_in, &out), CTL_OK);
    assert_true(out.cmd_V == 10.0f);
    assert_int_equal(out.flags & (CTL_F_FAILSAFE | CTL_F_MISSING | CTL_F_INPUT_REJECTED), 0u);
    assert_int_equal(ctl.bad_run, 0u);
    /* and the count starts again from zero */
    for (int i = 0; i < 4; ++i) {
        assert_int_equal(ctl_step(&ctl, &missing, &out), CTL_E_MISSING);
    }
    assert_int_equal(ctl_step(&ctl, &missing, &out), CTL_E_STALE);
    print_message("fail-safe after 5 bad samples, %u fail-safe steps, recovery on the first good one\n",
                  (unsigned)ctl.counters.failsafe_steps);
}

static void test_period_faults(void **state)
{
    (void)state;
    ctl_t ctl;
    init_ideal(&ctl);
    ctl_out_t out;
    const float periods[] = {0.002f, 0.0025f, 0.0015f, 0.00301f, 0.00099f, 0.0f, NAN, INFINITY, 0.004f};
    const int fault[] = {0, 0, 0, 1, 1, 1, 1, 1, 1};
    uint32_t n = 0;
    for (size_t i = 0; i < sizeof periods / sizeof periods[0]; ++i) {
        ctl_in_t in = ideal_in(2e-5f, -1e-3f, 1e-2f);
        in.period_s = periods[i];
        assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK); /* the sample is still used */
        assert_int_equal((out.flags & CTL_F_PERIOD) != 0u, fault[i]);
        assert_true(out.cmd_V == 10.0f);
        n += (uint32_t)fault[i];
    }
    assert_int_equal(ctl.counters.period_faults, n);
}

/* LVDT path: x' - xa' = -d/dt (xa - x). A ramp lvdt = -v t gives +v after
 * the LP settles; a gap of missing samples divides by the elapsed time. */
static void test_lvdt_relative_velocity(void **state)
{
    (void)state;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    cfg.relvel_lp_hz = 0.0f; /* raw backward difference */
    ctl_t ctl;
    assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
    ctl_out_t out;
    const float v = 0.02f; /* m/s */
    int i = 0;
    for (; i < 10; ++i) {
        ctl_in_t in = accel_in(0.0f, -v * T_S * (float)i);
        assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
        if (i > 0) {
            assert_true(fabsf(out.relvel_est_mps - v) < 1e-6f);
        } else {
            assert_true(out.relvel_est_mps == 0.0f); /* no previous sample */
        }
    }
    ctl_in_t miss = accel_in(0.0f, 0.0f);
    miss.valid = false;
    for (int k = 0; k < 3; ++k, ++i) {
        assert_int_equal(ctl_step(&ctl, &miss, &out), CTL_E_MISSING);
    }
    ctl_in_t in = accel_in(0.0f, -v * T_S * (float)i);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_true(fabsf(out.relvel_est_mps - v) < 1e-6f);

    /* with the default 100 Hz LP: settles to v (ramp stays inside +-5 mm) */
    ctl_config_default(&cfg);
    assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
    const float v2 = 0.005f;
    for (i = 0; i < 200; ++i) {
        ctl_in_t r = accel_in(0.0f, -v2 * T_S * (float)i);
        assert_int_equal(ctl_step(&ctl, &r, &out), CTL_OK);
    }
    assert_true(fabsf(out.relvel_est_mps - v2) < 1e-6f);
}

/* Accelerometer relative velocity: HP-integrated (a_primary - a_aux). */
static void test_accel_relative_velocity(void **state)
{
    (void)state;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    cfg.relvel_src = CTL_RELVEL_ACCEL;
    ctl_t ctl;
    assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
    ctl_out_t out;
    /* x' - xa' = R cos(wt) <=> a_p - a_aux = -R w sin(wt) */
    const double w = 2.0 * 3.14159265358979 * 23.0, R = 0.01;
    double err = 0.0;
    for (int i = 0; i < 10000; ++i) {
        const double t = i * 0.002;
        ctl_in_t in = accel_in(0.0f, 0.0f);
        in.lvdt_rel_m = NAN; /* not used in this mode */
        in.accel_aux_mps2 = (float)(R * w * sin(w * t));
        assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
        if (t > 10.0) {
            /* HP_3 phase lead at 23 Hz is 7.48 deg */
            err = fmax(err, fabs(out.relvel_est_mps - R * cos(w * t + 7.48 * 3.14159265358979 / 180.0)));
        }
    }
    print_message("accel relvel: max error %.2e m/s on a %.0f mm/s sine (after lead correction)\n", err,
                  R * 1e3);
    assert_true(err < 0.01 * R);
}

/* Accelerometer chain wiring through ctl_step: a table moving as
 * x = X sin(wt) (a = -w^2 x) must give disp_est ~ x and vel_est ~ x', each
 * advanced by the HP_3 phase lead (7.48 deg at 23 Hz), amplitude within 1 %. */
static void test_accel_chain_tracks_motion(void **state)
{
    (void)state;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    ctl_t ctl;
    assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
    const double pi = 3.14159265358979, w = 2.0 * pi * 23.0, X = 3e-5;
    const double lead = 7.48 * pi / 180.0;
    double ed = 0.0, ev = 0.0;
    ctl_out_t out;
    for (int i = 0; i < 10000; ++i) {
        const double t = i * 0.002;
        ctl_in_t in = accel_in((float)(-w * w * X * sin(w * t)), 0.0f);
        assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
        if (t > 10.0) {
            ed = fmax(ed, fabs(out.disp_est_m - X * sin(w * t + lead)));
            ev = fmax(ev, fabs(out.vel_est_mps - X * w * cos(w * t + lead)));
        }
    }
    print_message("23 Hz, %.0f um: max disp error %.2e m (%.2f %%), vel error %.2e m/s (%.2f %%)\n", X * 1e6,
                  ed, 100.0 * ed / X, ev, 100.0 * ev / (X * w));
    assert_true(ed < 0.01 * X);
    assert_true(ev < 0.01 * X * w);
}

/* Lost samples in the accelerometer chain: the integrators are stepped
 * through the gap with interpolated values at recovery (CTL_GAP_FILL_MAX).
 * Worst case over the cycle, 23 Hz, errors in % of the amplitude:
 *   lost samples          1      2      3      4
 *   no filling (before)  140    278    408    535   disp   (29/56/84/108 vel)
 *   linear               6.0   22.8   55.6  110
 *   quadratic (now)      1.6    5.9   16.4   37.3   (vel 0.5/1.3/3.4/7.4) */
static void gap_errors_at(int gap, int use_nan, int start, double *ed_pct, double *ev_pct)
{
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    ctl_t ctl;
    assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
    const double pi = 3.14159265358979, w = 2.0 * pi * 23.0, X = 3e-5;
    const double lead = 7.48 * pi / 180.0;
    double ed = 0.0, ev = 0.0;
    for (int i = 0; i < 10000; ++i) {
        const double t = i * 0.002;
        ctl_in_t in = accel_in((float)(-w * w * X * sin(w * t)), (float)(1e-4 * sin(w * t - 1.2)));
        const int lost = i >= start && i < start + gap;
        if (lost) {
            if (use_nan) {
                in.accel_primary_mps2 = NAN;
            } else {
                in.valid = false;
            }
        }
        ctl_out_t out;
        const ctl_status_t st = ctl_step(&ctl, &in, &out);
        assert_int_equal(st, lost ? (use_nan ? CTL_E_INPUT : CTL_E_MISSING) : CTL_OK);
        if (i >= start + gap) {
            ed = fmax(ed, fabs(out.disp_est_m - X * sin(w * t + lead)));
            ev = fmax(ev, fabs(out.vel_est_mps - X * w * cos(w * t + lead)));
        }
    }
    *ed_pct = 100.0 * ed / X;
    *ev_pct = 100.0 * ev / (X * w);
}

/* worst case over where in the vibration cycle the gap falls */
static void gap_errors(int gap, int use_nan, double *ed_pct, double *ev_pct)
{
    *ed_pct = 0.0;
    *ev_pct = 0.0;
    for (int start = 6000; start < 6022; start += 2) { /* 22 samples ~ one 23 Hz cycle */
        double ed, ev;
        gap_errors_at(gap, use_nan, start, &ed, &ev);
        *ed_pct = fmax(*ed_pct, ed);
        *ev_pct = fmax(*ev_pct, ev);
    }
}

static void test_lost_samples_are_bridged(void **state)
{
    (void)state;
    const double max_disp_pct[5] = {1.0, 3.0, 10.0, 25.0, 50.0};
    for (int gap = 0; gap <= 4; ++gap) {
        for (int use_nan = 0; use_nan <= 1; ++use_nan) {
            double ed, ev;
            gap_errors(gap, use_nan, &ed, &ev);
            print_message("%d %s sample(s) at 23 Hz: max error after recovery disp %.1f %%, vel %.1f %%\n", gap,
                          use_nan ? "NaN" : "missing", ed, ev);
            assert_true(ed < max_disp_pct[gap]);
            assert_true(ev < max_disp_pct[gap]);
        }
    }
}

/* Garbage in (random bit patterns: NaN, Inf, denormals, huge values, random
 * valid flags and periods) never crashes and never gives a command outside
 * [0, 10] V; every step is counted exactly once. */
static uint32_t rng_next(uint32_t *x)
{
    *x ^= *x << 13;
    *x ^= *x >> 17;
    *x ^= *x << 5;
    return *x;
}

static float rng_float(uint32_t *x)
{
    const uint32_t r = rng_next(x);
    if ((r & 3u) == 0u) { /* a quarter plausible values */
        return (float)((int32_t)(rng_next(x) % 2001u) - 1000) * 1e-5f;
    }
    float f;
    const uint32_t b = rng_next(x);
    memcpy(&f, &b, sizeof f);
    return f;
}

static void test_fuzz_never_out_of_range(void **state)
{
    (void)state;
    uint32_t seed = 12345u;
    for (int mode = 0; mode < 3; ++mode) {
        ctl_config_t cfg;
        ctl_config_default(&cfg);
        if (mode == 1) {
            cfg.sense = CTL_SENSE_IDEAL;
        } else if (mode == 2) {
            cfg.relvel_src = CTL_RELVEL_ACCEL;
        }
        ctl_t ctl;
        assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
        const int n = 100000;
        for (int i = 0; i < n; ++i) {
            ctl_in_t in;
            in.period_s = (rng_next(&seed) & 1u) ? T_S : rng_float(&seed);
            in.seq = (uint32_t)i;
            in.valid = (rng_next(&seed) & 7u) != 0u;
            in.accel_primary_mps2 = rng_float(&seed);
            in.accel_aux_mps2 = rng_float(&seed);
            in.lvdt_rel_m = rng_float(&seed);
            in.disp_m = rng_float(&seed);
            in.vel_mps = rng_float(&seed);
            in.relvel_mps = rng_float(&seed);
            if ((i % 97) == 0) {
                (void)ctl_set_param(&ctl, (ctl_param_t)(rng_next(&seed) % 8u), rng_float(&seed));
            }
            ctl_out_t out;
            (void)ctl_step(&ctl, &in, &out);
            assert_true(isfinite(out.cmd_V) && out.cmd_V >= 0.0f && out.cmd_V <= 10.0f);
            assert_true(isfinite(out.disp_est_m) && isfinite(out.vel_est_mps) && isfinite(out.relvel_est_mps));
        }
        const ctl_counters_t *c = &ctl.counters;
        assert_int_equal(c->steps, (uint32_t)n);
        print_message("mode %d: %d garbage steps: %u NaN/Inf, %u range, %u missing, %u fail-safe, "
                      "%u period faults, %u/%u params accepted/rejected\n",
                      mode, n, (unsigned)c->rejected_nan, (unsigned)c->rejected_range, (unsigned)c->missing,
                      (unsigned)c->failsafe_steps, (unsigned)c->period_faults, (unsigned)c->params_accepted,
                      (unsigned)c->params_rejected);
        /* every step is either good or rejected/missing exactly once */
        assert_true(c->rejected_nan + c->rejected_range + c->missing <= c->steps);
    }
}

/* Two controllers fed the same data give the same bits; ctl_reset returns
 * a controller to its freshly initialised behaviour. */
static void test_determinism_and_reset(void **state)
{
    (void)state;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    ctl_t a, b;
    assert_int_equal(ctl_init(&a, &cfg), CTL_OK);
    assert_int_equal(ctl_init(&b, &cfg), CTL_OK);
    for (int i = 0; i < 3000; ++i) {
        ctl_in_t in = rig_sample(i);
        ctl_out_t oa, ob;
        ctl_step(&a, &in, &oa);
        ctl_step(&b, &in, &ob);
        assert_memory_equal(&oa, &ob, sizeof oa);
    }
    ctl_reset(&a);
    assert_int_equal(a.counters.steps, 0u);
    ctl_t c;
    assert_int_equal(ctl_init(&c, &cfg), CTL_OK);
    for (int i = 0; i < 1000; ++i) {
        ctl_in_t in = rig_sample(i);
        ctl_out_t oa, oc;
        ctl_step(&a, &in, &oa);
        ctl_step(&c, &in, &oc);
        assert_memory_equal(&oa, &oc, sizeof oa);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_and_config_check),
        cmocka_unit_test(test_status_names),
        cmocka_unit_test(test_online_w_change_next_step),
        cmocka_unit_test(test_param_rejection_counted_and_flagged),
        cmocka_unit_test(test_bad_inputs_rejected_output_held),
        cmocka_unit_test(test_stale_failsafe_and_recovery),
        cmocka_unit_test(test_period_faults),
        cmocka_unit_test(test_lvdt_relative_velocity),
        cmocka_unit_test(test_accel_relative_velocity),
        cmocka_unit_test(test_accel_chain_tracks_motion),
        cmocka_unit_test(test_lost_samples_are_bridged),
        cmocka_unit_test(test_fuzz_never_out_of_range),
        cmocka_unit_test(test_determinism_and_reset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
