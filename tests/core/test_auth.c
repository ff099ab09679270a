/*
 * Authorised writes (satmd/ctl_auth.h, ctl_cfgsrv): after ctl_cfgsrv_init
 * every write is refused as DENIED and changes nothing, while GET still
 * answers; with writes enabled for sender 1 a write from sender 3 or an
 * anonymous one (0) is refused as SENDER and changes nothing, sender 1's is
 * applied, with the old value kept; every decision counted; the change finder
 * names exactly the entries a re-initialise changed; a re-initialise keeps the
 * online changes made outside the server (the parameter queue) and reverts
 * them only after DEFAULTS.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "satmd/ctl.h"
#include "satmd/ctl_auth.h"
#include "satmd/ctl_cfgsrv.h"

static uint8_t store[1024];

static uint32_t index_of(const char *key)
{
    return (uint32_t)(ctl_param_find(key) - ctl_params_table());
}

static void setup(ctl_t *ctl, ctl_cfgsrv_t *s)
{
    ctl_config_t c;
    ctl_config_default(&c);
    assert_int_equal(ctl_init(ctl, &c), CTL_OK);
    ctl_cfgsrv_init(s, &c, CTL_STORE_EMPTY);
}

static ctl_cfg_result_t set(ctl_cfgsrv_t *s, ctl_t *ctl, uint32_t sender, const char *key, float v,
                            float *out)
{
    return ctl_cfgsrv_handle(s, ctl, sender, CTL_CFG_SET, index_of(key), v, out, store, sizeof store);
}

static ctl_cfg_result_t op(ctl_cfgsrv_t *s, ctl_t *ctl, uint32_t sender, ctl_cfg_op_t o)
{
    return ctl_cfgsrv_handle(s, ctl, sender, o, 0u, 0.0f, NULL, store, sizeof store);
}

static void test_guard(void **state)
{
    (void)state;
    ctl_auth_t a;
    ctl_auth_init(&a, 0u);
    assert_int_equal(ctl_auth_write(&a, 1u), CTL_AUTH_DISABLED);
    ctl_auth_set_writer(&a, 4u);
    assert_int_equal(ctl_auth_write(&a, 4u), CTL_AUTH_OK);
    assert_int_equal(ctl_auth_write(&a, 3u), CTL_AUTH_SENDER);
    assert_int_equal(ctl_auth_write(&a, 0u), CTL_AUTH_SENDER); /* anonymous */
    assert_true(a.allowed == 1u && a.denied_disabled == 1u && a.denied_sender == 2u);
    ctl_auth_set_writer(&a, CTL_AUTH_SENDER_MAX + 1u); /* out of range: off, not "anyone" */
    assert_int_equal(ctl_auth_write(&a, CTL_AUTH_SENDER_MAX + 1u), CTL_AUTH_DISABLED);
    ctl_auth_init(&a, 99u);
    assert_int_equal(a.writer, 0u);
    assert_string_equal(ctl_auth_result_name(CTL_AUTH_SENDER), "sender");
}

static void test_off_by_default(void **state)
{
    (void)state;
    static ctl_t ctl;
    ctl_cfgsrv_t s;
    setup(&ctl, &s);
    float v = -1.0f;
    /* the anonymous "law = passive, every voltage 0" of a stray tool */
    assert_int_equal(set(&s, &ctl, 0u, "law", 0.0f, &v), CTL_CFG_DENIED);
    assert_true(v == (float)ctl.cfg.law); /* reads back the value in force */
    assert_int_equal(set(&s, &ctl, 1u, "cmd_on_V", 0.0f, NULL), CTL_CFG_DENIED);
    assert_int_equal(set(&s, &ctl, 1u, "hp_corner_hz", 2.5f, NULL), CTL_CFG_DENIED);
    for (int o = (int)CTL_CFG_SAVE; o < (int)CTL_CFG_OP_COUNT; ++o)
        assert_int_equal(op(&s, &ctl, 1u, (ctl_cfg_op_t)o), CTL_CFG_DENIED);
    ctl_config_t def;
    ctl_config_default(&def);
    for (size_t i = 0u; i < ctl_params_count(); ++i) /* nothing changed in force */
        assert_true(ctl_cfgsrv_in_force(&ctl, &ctl_params_table()[i]) ==
                    ctl_param_get(&def, &ctl_params_table()[i]));
    assert_false(s.pending);
    assert_int_equal(s.saves + s.reinits + s.loads, 0u);
    /* reading needs no authorisation */
    assert_int_equal(ctl_cfgsrv_handle(&s, &ctl, 0u, CTL_CFG_GET, index_of("w_per_s"), 0.0f, &v,
                                       store, sizeof store),
                     CTL_CFG_OK);
    assert_true(v == def.w_per_s);
    assert_int_equal(s.auth.denied_disabled, 8u);
    assert_int_equal(s.refused, 8u);
    assert_int_equal(s.requests, 9u);
    assert_string_equal(ctl_cfg_result_name(CTL_CFG_DENIED), "denied");
    assert_string_equal(ctl_cfg_result_name(CTL_CFG_SENDER), "sender");
}

static void test_one_writer(void **state)
{
    (void)state;
    static ctl_t ctl;
    ctl_cfgsrv_t s;
    setup(&ctl, &s);
    ctl_cfgsrv_allow_writes(&s, 1u);
    const float w0 = ctl.cfg.w_per_s;
    float v = -1.0f;
    assert_int_equal(set(&s, &ctl, 3u, "w_per_s", 30.0f, &v), CTL_CFG_SENDER);
    assert_true(v == w0);
    assert_int_equal(set(&s, &ctl, 0u, "w_per_s", 30.0f, NULL), CTL_CFG_SENDER);
    assert_int_equal(op(&s, &ctl, 3u, CTL_CFG_DEFAULTS), CTL_CFG_SENDER);
    assert_int_equal(op(&s, &ctl, 3u, CTL_CFG_REARM), CTL_CFG_SENDER);
    const ctl_param_desc_t *w = ctl_param_find("w_per_s");
    assert_true(ctl_cfgsrv_in_force(&ctl, w) == w0 && !s.pending);
    /* the authorised writer: applied, old value kept */
    assert_int_equal(set(&s, &ctl, 1u, "w_per_s", 30.0f, &v), CTL_CFG_OK);
    assert_true(v == 30.0f && s.old == w0);
    assert_true(ctl_cfgsrv_in_force(&ctl, w) == 30.0f);
    float old = 0.0f, now = 0.0f; /* the one change of the SET, as the server tells it */
    assert_int_equal(ctl_cfgsrv_next_change(&s, &ctl, 0u, &old, &now), index_of("w_per_s"));
    assert_true(old == w0 && now == 30.0f);
    assert_int_equal(ctl_cfgsrv_next_change(&s, &ctl, index_of("w_per_s") + 1u, &old, &now),
                     (uint32_t)ctl_params_count());
    assert_true(s.auth.allowed == 1u && s.auth.denied_sender == 4u && s.refused == 4u);
    /* writes switched off again */
    ctl_cfgsrv_allow_writes(&s, 0u);
    assert_int_equal(set(&s, &ctl, 1u, "w_per_s", 40.0f, NULL), CTL_CFG_DENIED);
    assert_true(s.auth.denied_disabled == 1u && s.auth.denied_sender == 4u);
}

static void test_changes_of_reinit(void **state)
{
    (void)state;
    static ctl_t ctl;
    ctl_cfgsrv_t s;
    setup(&ctl, &s);
    ctl_cfgsrv_allow_writes(&s, 2u);
    const float hp0 = ctl.cfg.hp_corner_hz;
    assert_int_equal(set(&s, &ctl, 2u, "hp_corner_hz", 2.5f, NULL), CTL_CFG_PENDING);
    assert_true(s.old == hp0);
    assert_int_equal(set(&s, &ctl, 2u, "stale_limit", 7.0f, NULL), CTL_CFG_PENDING);
    const float stale0 = (float)ctl.cfg.stale_limit;
    assert_int_equal(op(&s, &ctl, 2u, CTL_CFG_REINIT), CTL_CFG_OK);
    /* the server tells what the REINIT replaced, with no copy of the configuration */
    const uint32_t n = (uint32_t)ctl_params_count();
    uint32_t found[4];
    float olds[4], nows[4];
    uint32_t k = 0u;
    float old = 0.0f, now = 0.0f;
    for (uint32_t i = ctl_cfgsrv_next_change(&s, &ctl, 0u, &old, &now); i < n && k < 4u;
         i = ctl_cfgsrv_next_change(&s, &ctl, i + 1u, &old, &now)) {
        olds[k] = old;
        nows[k] = now;
        found[k++] = i;
    }
    assert_int_equal(k, 2u);
    const uint32_t hp = (found[0] == index_of("hp_corner_hz")) ? 0u : 1u;
    assert_int_equal(found[hp], index_of("hp_corner_hz"));
    assert_int_equal(found[1u - hp], index_of("stale_limit"));
    assert_true(olds[hp] == hp0 && nows[hp] == 2.5f);
    assert_true(olds[1u - hp] == stale0 && nows[1u - hp] == 7.0f);
    /* the next request: nothing changed, staged follows the running configuration */
    assert_int_equal(op(&s, &ctl, 2u, CTL_CFG_REARM), CTL_CFG_RANGE);
    assert_int_equal(ctl_cfgsrv_next_change(&s, &ctl, 0u, &old, &now), n);
    assert_true(s.staged.hp_corner_hz == 2.5f && s.staged.stale_limit == 7u);
}

static void test_reinit_keeps_changes_from_the_queue(void **state)
{
    (void)state;
    static ctl_t ctl;
    ctl_cfgsrv_t s;
    setup(&ctl, &s);
    ctl_cfgsrv_allow_writes(&s, 1u);
    const float law0 = (float)ctl.cfg.law;
    /* the queue's path (OP_PARAM, ctrl_params): not through the server */
    assert_int_equal(ctl_set_param(&ctl, CTL_P_LAW, (float)CTL_LAW_VBG), CTL_OK);
    assert_int_equal(ctl_set_param(&ctl, CTL_P_CMD_ON_V, 9.0f), CTL_OK);
    ctl_in_t in;
    memset(&in, 0, sizeof in);
    in.period_s = 1.0f / ctl.cfg.rate_hz;
    in.valid = true;
    ctl_out_t out;
    (void)ctl_step(&ctl, &in, &out);
    assert_int_equal(set(&s, &ctl, 1u, "hp_corner_hz", 2.0f, NULL), CTL_CFG_PENDING);
    /* and one more after the staging */
    assert_int_equal(ctl_set_param(&ctl, CTL_P_W_PER_S, 30.0f), CTL_OK);
    assert_int_equal(op(&s, &ctl, 1u, CTL_CFG_REINIT), CTL_CFG_OK);
    assert_true(ctl.cfg.law == CTL_LAW_VBG && ctl.cfg.cmd_on_V == 9.0f && ctl.cfg.w_per_s == 30.0f);
    assert_true(ctl.cfg.hp_corner_hz == 2.0f);
    float old = 0.0f, now = 0.0f;
    assert_int_equal(ctl_cfgsrv_next_change(&s, &ctl, 0u, &old, &now), index_of("hp_corner_hz"));
    assert_int_equal(ctl_cfgsrv_next_change(&s, &ctl, index_of("hp_corner_hz") + 1u, &old, &now),
                     (uint32_t)ctl_params_count()); /* nothing else moved */
    /* DEFAULTS stages everything, the online entries too */
    assert_int_equal(op(&s, &ctl, 1u, CTL_CFG_DEFAULTS), CTL_CFG_PENDING);
    assert_int_equal(op(&s, &ctl, 1u, CTL_CFG_REINIT), CTL_CFG_OK);
    assert_true((float)ctl.cfg.law == law0 && ctl.cfg.cmd_on_V == 10.0f && ctl.cfg.w_per_s == 115.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_guard),
        cmocka_unit_test(test_off_by_default),
        cmocka_unit_test(test_one_writer),
        cmocka_unit_test(test_changes_of_reinit),
        cmocka_unit_test(test_reinit_keeps_changes_from_the_queue),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
