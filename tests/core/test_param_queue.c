/*
 * The online parameter queue (satmd/ctl_param_queue.h): 100 requests for one
 * parameter between two ticks leave one request, the newest (value and tag);
 * the 99 replaced ones are counted superseded and each replaced tag is handed
 * back exactly once, so the port can answer every request; requests for every
 * known parameter never find the queue full; a queue full of distinct ids
 * still refuses and counts; accepted + rejected + superseded + pending adds
 * up to the requests pushed.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "satmd/ctl_param_queue.h"

static void test_newest_wins(void **state)
{
    (void)state;
    static ctl_param_queue_t q;
    ctl_pq_init(&q);
    uint32_t seen[100];
    memset(seen, 0, sizeof seen);
    for (uint32_t i = 0u; i < 100u; ++i) {
        uint32_t replaced = 999u;
        const ctl_pq_push_t r = ctl_pq_push(&q, CTL_P_W_PER_S, 10.0f + (float)i, 1000u + i, &replaced);
        if (i == 0u) {
            assert_int_equal(r, CTL_PQ_QUEUED);
        } else {
            assert_int_equal(r, CTL_PQ_REPLACED);
            assert_int_equal(replaced, 1000u + i - 1u); /* the one it replaced */
            seen[replaced - 1000u]++;
        }
    }
    assert_int_equal(ctl_pq_pending(&q), 1u);
    assert_int_equal(q.superseded, 99u);
    assert_int_equal(q.dropped, 0u);
    ctl_param_t id;
    float v;
    uint32_t tag;
    assert_true(ctl_pq_pop(&q, &id, &v, &tag));
    assert_int_equal(id, CTL_P_W_PER_S);
    assert_true(v == 109.0f);
    assert_int_equal(tag, 1099u);
    seen[tag - 1000u]++;
    for (uint32_t i = 0u; i < 100u; ++i)
        assert_int_equal(seen[i], 1u); /* every request answered once: none lost */
    assert_false(ctl_pq_pop(&q, &id, &v, NULL));
}

static void test_every_parameter_fits(void **state)
{
    (void)state;
    static ctl_param_queue_t q;
    ctl_pq_init(&q);
    uint32_t pushed = 0u;
    for (uint32_t round = 0u; round < 50u; ++round) {
        for (uint32_t p = 0u; p < (uint32_t)CTL_P_COUNT; ++p) {
            const ctl_pq_push_t r = ctl_pq_push(&q, (ctl_param_t)p, (float)round, round, NULL);
            assert_int_not_equal(r, CTL_PQ_FULL);
            pushed++;
        }
    }
    assert_int_equal(ctl_pq_pending(&q), (uint32_t)CTL_P_COUNT);
    /* order of first arrival is kept, each with its newest value */
    ctl_param_t id;
    float v;
    uint32_t tag;
    for (uint32_t p = 0u; p < (uint32_t)CTL_P_COUNT; ++p) {
        assert_true(ctl_pq_pop(&q, &id, &v, &tag));
        assert_int_equal(id, p);
        assert_true(v == 49.0f && tag == 49u);
        ctl_pq_count(&q, (p == 0u) ? CTL_E_RANGE : CTL_OK);
    }
    assert_int_equal(q.accepted, (uint32_t)CTL_P_COUNT - 1u);
    assert_int_equal(q.rejected, 1u);
    assert_int_equal(q.accepted + q.rejected + q.superseded + ctl_pq_pending(&q), pushed);
}

static void test_full_of_distinct_ids(void **state)
{
    (void)state;
    static ctl_param_queue_t q;
    ctl_pq_init(&q);
    for (uint32_t i = 0u; i < CTL_PARAM_QUEUE_LEN; ++i)
        assert_int_equal(ctl_pq_push(&q, (ctl_param_t)(100u + i), 1.0f, i, NULL), CTL_PQ_QUEUED);
    assert_int_equal(ctl_pq_push(&q, (ctl_param_t)7u, 1.0f, 77u, NULL), CTL_PQ_FULL);
    assert_true(q.dropped == 1u && q.rejected == 1u && q.superseded == 0u);
    /* a request for a parameter still queued is taken even now */
    uint32_t replaced = 0u;
    assert_int_equal(ctl_pq_push(&q, (ctl_param_t)100u, 2.0f, 88u, &replaced), CTL_PQ_REPLACED);
    assert_int_equal(replaced, 0u);
    ctl_param_t id;
    float v;
    uint32_t tag;
    assert_true(ctl_pq_pop(&q, &id, &v, &tag));
    assert_true(id == (ctl_param_t)100u && v == 2.0f && tag == 88u);
    /* wrap-around: the slot is reused, ids stay unique */
    assert_int_equal(ctl_pq_push(&q, CTL_P_LAW, 3.0f, 9u, NULL), CTL_PQ_QUEUED);
    assert_int_equal(ctl_pq_push(&q, CTL_P_LAW, 4.0f, 10u, NULL), CTL_PQ_REPLACED);
    assert_int_equal(ctl_pq_pending(&q), CTL_PARAM_QUEUE_LEN);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_newest_wins),
        cmocka_unit_test(test_every_parameter_fits),
        cmocka_unit_test(test_full_of_distinct_ids),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
