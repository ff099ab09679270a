/*
 * The parameter table (satmd/ctl_params.h): every entry's default passes the
 * check, its range edges are accepted and values just outside rejected (by
 * the value check, by ctl_config_check naming the entry, and online by
 * ctl_set_param), keys and aliases are found, online ids are the wire's.
 * Online changes take effect at the next step, not before; refusals are
 * counted and flagged once.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "satmd/ctl.h"
#include "satmd/ctl_params.h"
#include "test_util.h"

#define RATE 500.0f

static bool is_int_type(const ctl_param_desc_t *d)
{
    return d->type != CTL_PTYPE_FLOAT;
}

/* the value just below (dir < 0) or above (dir > 0) v for this entry */
static float next_to(const ctl_param_desc_t *d, float v, int dir)
{
    if (is_int_type(d)) {
        return v + (float)dir;
    }
    return nextafterf(v, dir < 0 ? -INFINITY : INFINITY);
}

/* ctl_config_check on the defaults with one field set to v (corners low
 * enough that every rate_hz in range keeps them valid) */
static const char *config_with(const ctl_param_desc_t *d, float v)
{
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    cfg.hp_corner_hz = 0.5f;
    cfg.relvel_lp_hz = 0.0f;
    ctl_param_put(&cfg, d, v);
    const char *field = NULL;
    (void)ctl_config_check(&cfg, &field);
    return field;
}

static void expect_ok(const ctl_param_desc_t *d, float v)
{
    if (ctl_param_check(d, v, RATE) != CTL_OK) {
        fail_msg("%s: %.9g should be accepted", d->key, (double)v);
    }
    assert_null(config_with(d, v));
}

static void expect_bad(const ctl_param_desc_t *d, float v, bool via_config)
{
    if (ctl_param_check(d, v, RATE) != CTL_E_RANGE) {
        fail_msg("%s: %.9g should be rejected", d->key, (double)v);
    }
    if (via_config) {
        const char *field = config_with(d, v);
        assert_non_null(field);
        assert_string_equal(field, d->key);
    }
}

static void test_defaults_pass(void **state)
{
    (void)state;
    const ctl_param_desc_t *t = ctl_params_table();
    assert_int_equal(ctl_params_count(), 44u); /* 16, the fail-safe re-arm, the automatic law's 26, stuck_limit */
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    for (size_t i = 0u; i < ctl_params_count(); ++i) {
        assert_int_equal(ctl_param_check(&t[i], t[i].def, RATE), CTL_OK);
        assert_true(ctl_param_get(&cfg, &t[i]) == t[i].def);
    }
    const ctl_param_desc_t *bad = &t[0];
    assert_int_equal(ctl_params_check_config(&cfg, &bad), CTL_OK);
    assert_null(bad);
    /* the defaults as documented in ctl.h */
    assert_true(cfg.rate_hz == 500.0f && cfg.sense == CTL_SENSE_ACCEL && cfg.hp_corner_hz == 1.5f);
    assert_true(cfg.hp_order == 3u && cfg.relvel_src == CTL_RELVEL_LVDT);
    assert_true(cfg.relvel_lp_hz == 100.0f && cfg.law == CTL_LAW_DAVBG && cfg.w_per_s == 115.0f);
    assert_true(cfg.cmd_on_V == 10.0f && cfg.cmd_off_V == 0.0f && cfg.cmd_passive_V == 5.0f);
    assert_true(cfg.cmd_failsafe_V == 5.0f && cfg.stale_limit == 5u);
    assert_true(cfg.accel_max_mps2 == 50.0f && cfg.disp_max_m == 0.005f && cfg.vel_max_mps == 1.0f);
}

static void test_range_edges(void **state)
{
    (void)state;
    const ctl_param_desc_t *t = ctl_params_table();
    for (size_t i = 0u; i < ctl_params_count(); ++i) {
        const ctl_param_desc_t *d = &t[i];
        /* below the minimum; unsigned fields cannot hold negative values */
        const bool below_fits = !is_int_type(d) || d->min >= 1.0f;
        if (d->min_exclusive) {
            expect_bad(d, d->min, true);
            expect_ok(d, next_to(d, d->min, +1));
        } else {
            expect_ok(d, d->min);
            expect_bad(d, next_to(d, d->min, -1), below_fits);
        }
        if (isfinite(d->max)) {
            expect_ok(d, d->max);
            expect_bad(d, next_to(d, d->max, +1), true);
        }
        if (d->max_rate_frac > 0.0f) {
            const float lim = d->max_rate_frac * RATE;
            expect_bad(d, lim, true);
            expect_ok(d, next_to(d, lim, -1));
            /* without a rate the relative bound is left out */
            assert_int_equal(ctl_param_check(d, lim, 0.0f), CTL_OK);
        }
        expect_bad(d, NAN, !is_int_type(d));
        expect_bad(d, INFINITY, !is_int_type(d));
        expect_bad(d, -INFINITY, false);
        if (is_int_type(d)) {
            expect_bad(d, d->min + 0.5f, false);
        }
        if (d->type == CTL_PTYPE_ENUM) {
            assert_true(d->min == 0.0f && d->max == (float)(d->n_values - 1u));
            assert_non_null(d->values);
        } else {
            assert_null(d->values);
        }
    }
}

static void test_lookup(void **state)
{
    (void)state;
    const ctl_param_desc_t *t = ctl_params_table();
    for (size_t i = 0u; i < ctl_params_count(); ++i) {
        assert_ptr_equal(ctl_param_find(t[i].key), &t[i]);
        if (t[i].alias != NULL) {
            assert_ptr_equal(ctl_param_find(t[i].alias), &t[i]);
        }
        assert_non_null(t[i].unit);
        assert_non_null(t[i].help);
        if (i > 0u) {
            assert_true(t[i].offset > t[i - 1u].offset); /* field order */
        }
    }
    static const char *const aliases[][2] = {
        {"w", "w_per_s"},          {"algorithm", "law"},         {"hp_hz", "hp_corner_hz"},
        {"relvel", "relvel_src"},  {"sensing", "sense"},         {"cmd_on", "cmd_on_V"},
        {"cmd_off", "cmd_off_V"},  {"cmd_passive", "cmd_passive_V"},
        {"cmd_failsafe", "cmd_failsafe_V"},
    };
    for (size_t i = 0u; i < sizeof aliases / sizeof aliases[0]; ++i) {
        const ctl_param_desc_t *d = ctl_param_find(aliases[i][0]);
        assert_non_null(d);
        assert_string_equal(d->key, aliases[i][1]);
    }
    assert_string_equal(ctl_param_find_n("w_per_s=3", 7u)->key, "w_per_s");
    assert_string_equal(ctl_param_find_n("w=3", 1u)->key, "w_per_s");
    assert_null(ctl_param_find_n("w_per_s", 5u));
    assert_null(ctl_param_find("nope"));
    assert_null(ctl_param_find(""));
    assert_null(ctl_param_find(NULL));
    /* the unit is the one the key's suffix names */
    static const char *const units[][2] = {
        {"rate_hz", "Hz"},       {"w_per_s", "1/s"},          {"cmd_on_V", "V"},
        {"disp_max_m", "m"},     {"vel_max_mps", "m/s"},      {"accel_max_mps2", "m/s^2"},
        {"law", ""},             {"stale_limit", ""},
    };
    for (size_t i = 0u; i < sizeof units / sizeof units[0]; ++i) {
        assert_string_equal(ctl_param_find(units[i][0])->unit, units[i][1]);
    }
}

static void test_online_ids(void **state)
{
    (void)state;
    static const char *const keys[CTL_P_COUNT] = {
        [CTL_P_LAW] = "law",           [CTL_P_W_PER_S] = "w_per_s",
        [CTL_P_CMD_ON_V] = "cmd_on_V", [CTL_P_CMD_OFF_V] = "cmd_off_V",
        [CTL_P_CMD_PASSIVE_V] = "cmd_passive_V", [CTL_P_CMD_FAILSAFE_V] = "cmd_failsafe_V",
        [CTL_P_AUTO_PHI_LO_DEG] = "auto_phi_lo_deg", [CTL_P_AUTO_PHI_HI_DEG] = "auto_phi_hi_deg",
        [CTL_P_AUTO_RC] = "auto_rc", [CTL_P_AUTO_WIDTH] = "auto_width",
        [CTL_P_AUTO_PHI_BB_DEG] = "auto_phi_bb_deg",
    };
    assert_int_equal(CTL_P_LAW, 0);
    assert_int_equal(CTL_P_CMD_FAILSAFE_V, 5);
    size_t n_online = 0u;
    const ctl_param_desc_t *t = ctl_params_table();
    for (size_t i = 0u; i < ctl_params_count(); ++i) {
        if (t[i].online) {
            n_online++;
            assert_true((unsigned)t[i].online_id < (unsigned)CTL_P_COUNT);
            assert_string_equal(keys[t[i].online_id], t[i].key);
            assert_int_equal(t[i].max_rate_frac == 0.0f, 1);
        } else {
            assert_int_equal(t[i].online_id, CTL_P_COUNT);
        }
    }
    assert_int_equal(n_online, CTL_P_COUNT);
    ctl_t ctl;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
    for (int id = 0; id < CTL_P_COUNT; ++id) {
        const ctl_param_desc_t *d = ctl_param_by_online_id((ctl_param_t)id);
        assert_non_null(d);
        assert_string_equal(d->key, keys[id]);
        assert_int_equal(ctl_set_param(&ctl, (ctl_param_t)id, d->max), CTL_OK);
        assert_true(ctl_params_value(&ctl.cfg, &ctl.pending, d) == d->max);
        assert_int_equal(ctl_set_param(&ctl, (ctl_param_t)id, next_to(d, d->max, +1)), CTL_E_RANGE);
        assert_int_equal(ctl_set_param(&ctl, (ctl_param_t)id, NAN), CTL_E_RANGE);
    }
    assert_null(ctl_param_by_online_id(CTL_P_COUNT));
    assert_null(ctl_param_by_online_id((ctl_param_t)99));
    assert_int_equal(ctl_set_param(&ctl, CTL_P_COUNT, 1.0f), CTL_E_UNKNOWN);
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
    BAD(law, (ctl_law_t)5);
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

    assert_int_equal(ctl_set_param(&ctl, CTL_P_W_PER_S, 10.0f), CTL_OK);
    /* not before the next step: the active configuration is unchanged */
    assert_true(ctl.cfg.w_per_s == 115.0f);

    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_true(ctl.cfg.w_per_s == 10.0f);
    assert_int_equal(out.flags & CTL_F_ON, 0u);
    assert_true(out.cmd_V == 0.0f);
    assert_true(fabsf(out.s - (10.0f * 2e-5f - 1e-3f)) < 1e-9f);

    /* several requests before one step: the last value wins, all at once */
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W_PER_S, 500.0f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W_PER_S, 115.0f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_CMD_ON_V, 7.5f), CTL_OK);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_true(out.cmd_V == 7.5f);
    /* law change online: VBG s = x' < 0 with relvel > 0 -> OFF */
    assert_int_equal(ctl_set_param(&ctl, CTL_P_LAW, 2.0f), CTL_OK);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_int_equal(ctl.cfg.law, CTL_LAW_VBG);
    assert_true(out.cmd_V == 0.0f);
    assert_int_equal(out.flags & CTL_F_PARAM_REJECTED, 0u);
}

static void test_param_rejection_counted_and_flagged(void **state)
{
    (void)state;
    ctl_t ctl;
    init_ideal(&ctl);
    const struct { ctl_param_t id; float v; ctl_status_t st; } cases[] = {
        {CTL_P_W_PER_S, -1.0f, CTL_E_RANGE},   {CTL_P_W_PER_S, 2e6f, CTL_E_RANGE},
        {CTL_P_W_PER_S, NAN, CTL_E_RANGE},     {CTL_P_W_PER_S, INFINITY, CTL_E_RANGE},
        {CTL_P_LAW, 5.0f, CTL_E_RANGE},        {CTL_P_LAW, 1.5f, CTL_E_RANGE},
        {CTL_P_LAW, -1.0f, CTL_E_RANGE},       {CTL_P_CMD_ON_V, 10.5f, CTL_E_RANGE},
        {CTL_P_CMD_OFF_V, -0.01f, CTL_E_RANGE}, {CTL_P_CMD_FAILSAFE_V, NAN, CTL_E_RANGE},
        {(ctl_param_t)99, 1.0f, CTL_E_UNKNOWN}, {CTL_P_COUNT, 1.0f, CTL_E_UNKNOWN},
    };
    const size_t n = sizeof cases / sizeof cases[0];
    for (size_t i = 0; i < n; ++i) {
        assert_int_equal(ctl_set_param(&ctl, cases[i].id, cases[i].v), cases[i].st);
    }
    assert_int_equal(ctl.pending.mask, 0u); /* counted by the caller (the app's queue) */
    ctl_out_t out;
    const ctl_in_t in = ideal_in(2e-5f, -1e-3f, 1e-2f);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_true(out.flags & CTL_F_PARAM_REJECTED); /* reported once ... */
    assert_true(ctl.cfg.w_per_s == 115.0f && ctl.cfg.law == CTL_LAW_DAVBG && ctl.cfg.cmd_on_V == 10.0f);
    assert_true(out.cmd_V == 10.0f);
    assert_int_equal(ctl_step(&ctl, &in, &out), CTL_OK);
    assert_int_equal(out.flags & CTL_F_PARAM_REJECTED, 0u); /* ... then cleared */
    /* boundaries are accepted */
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W_PER_S, 0.0f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W_PER_S, 1e6f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_CMD_ON_V, 10.0f), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_LAW, 0.0f), CTL_OK);
    print_message("%zu bad parameter requests refused and counted; boundaries accepted\n", n);
}

/* The visitor (ctl_params_visit) hands every entry once, in table order, with
 * the value in force: a waiting online change over the configuration, the
 * configuration's own value without a delta, 0 without a configuration; it
 * stops past the table and from an index past it. ctl_param_index is the
 * inverse of the table's order. */
static void test_visitor_walks_the_table_with_values_in_force(void **state)
{
    (void)state;
    ctl_t ctl;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W_PER_S, 42.0f), CTL_OK); /* waits for the step */
    const ctl_param_desc_t *t = ctl_params_table();
    uint32_t n = 0u;
    for (ctl_param_entry_t e = {0u, NULL, 0.0f}; ctl_params_visit(&ctl.cfg, &ctl.pending, &e);
         e.index++) {
        assert_int_equal(e.index, n);
        assert_ptr_equal(e.d, &t[n]);
        assert_int_equal(ctl_param_index(e.d), n);
        const float want = (e.d->online && e.d->online_id == CTL_P_W_PER_S) ? 42.0f
                                                                             : ctl_param_get(&ctl.cfg, e.d);
        assert_true(e.value == want);
        ctl_param_entry_t own = {e.index, NULL, -1.0f};
        assert_true(ctl_params_visit(&ctl.cfg, NULL, &own) && own.value == ctl_param_get(&ctl.cfg, e.d));
        ctl_param_entry_t bare = {e.index, NULL, -1.0f};
        assert_true(ctl_params_visit(NULL, NULL, &bare) && bare.d == e.d && bare.value == 0.0f);
        n++;
    }
    assert_int_equal(n, ctl_params_count());
    assert_true(ctl.cfg.w_per_s == 115.0f); /* the visitor changes nothing */
    ctl_param_entry_t past = {n + 5u, NULL, 7.0f};
    assert_false(ctl_params_visit(&ctl.cfg, &ctl.pending, &past));
    assert_null(past.d);
    assert_true(past.value == 7.0f);
    assert_int_equal(ctl_param_index(NULL), ctl_params_count());
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_pass),
        cmocka_unit_test(test_defaults_and_config_check),
        cmocka_unit_test(test_online_w_change_next_step),
        cmocka_unit_test(test_param_rejection_counted_and_flagged),
        cmocka_unit_test(test_range_edges),
        cmocka_unit_test(test_lookup),
        cmocka_unit_test(test_online_ids),
        cmocka_unit_test(test_visitor_walks_the_table_with_values_in_force),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
