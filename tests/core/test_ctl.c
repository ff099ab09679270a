/*
 * Controller behaviour a user relies on: NaN/Inf/out-of-range inputs
 * rejected and counted with a valid held output, stale inputs -> fail-safe
 * and recovery, period faults, garbage never leaves the 0..10 V range,
 * determinism and reset. (Parameters: test_params.c; the signal chain:
 * test_chain.c.)
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "satmd/ctl.h"
#include "test_util.h"

/* snapshot of the filter states: bad samples must not touch them */
static int states_equal(const ctl_t *a, const ctl_t *b)
{
    return memcmp(&a->chain.vel_filt, &b->chain.vel_filt, sizeof a->chain.vel_filt) == 0 &&
           memcmp(&a->chain.disp_filt, &b->chain.disp_filt, sizeof a->chain.disp_filt) == 0 &&
           memcmp(&a->chain.relvel_filt, &b->chain.relvel_filt, sizeof a->chain.relvel_filt) == 0 &&
           a->chain.lvdt_prev_m == b->chain.lvdt_prev_m;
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

static void test_status_names(void **state)
{
    (void)state;
    assert_string_equal(ctl_status_name(CTL_OK), "ok");
    assert_string_equal(ctl_status_name(CTL_E_STALE), "stale");
    assert_string_equal(ctl_status_name(CTL_E_RANGE), "range");
    assert_string_equal(ctl_status_name((ctl_status_t)42), "?");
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
    assert_int_equal(ctl_set_param(&ctl, CTL_P_CMD_FAILSAFE_V, 2.0f), CTL_OK);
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
    assert_int_equal(ctl.input.bad_run, 0u);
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
                      "%u period faults\n",
                      mode, n, (unsigned)c->rejected_nan, (unsigned)c->rejected_range, (unsigned)c->missing,
                      (unsigned)c->failsafe_steps, (unsigned)c->period_faults);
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
        cmocka_unit_test(test_status_names),
        cmocka_unit_test(test_bad_inputs_rejected_output_held),
        cmocka_unit_test(test_stale_failsafe_and_recovery),
        cmocka_unit_test(test_period_faults),
        cmocka_unit_test(test_fuzz_never_out_of_range),
        cmocka_unit_test(test_determinism_and_reset),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
