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
#include "satmd/port.h"

/* the loop's answers (satmd/port.h): recorded */
static ctl_param_req_t taken[64];
static uint32_t n_taken, n_ok;

void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    (void)old;
    taken[n_taken++ % 64u] = *req;
    n_ok += (status == CTL_OK) ? 1u : 0u;
}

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
    ctl_param_req_t r;
    assert_true(ctl_pq_pop(&q, &r));
    assert_int_equal(r.id, CTL_P_W_PER_S);
    assert_true(r.value == 109.0f);
    assert_int_equal(r.tag, 1099u);
    seen[r.tag - 1000u]++;
    for (uint32_t i = 0u; i < 100u; ++i)
        assert_int_equal(seen[i], 1u); /* every request answered once: none lost */
    assert_false(ctl_pq_pop(&q, &r));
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
    /* taken by the controller in the order of first arrival, each with its newest
     * value, each outcome counted once and handed to port_param_result */
    static ctl_t ctl;
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    assert_int_equal(ctl_init(&ctl, &cfg), CTL_OK);
    n_taken = 0u;
    assert_int_equal(ctl_pq_take(&q, &ctl, UINT32_MAX), (uint32_t)CTL_P_COUNT);
    assert_int_equal(n_taken, (uint32_t)CTL_P_COUNT);
    for (uint32_t p = 0u; p < (uint32_t)CTL_P_COUNT; ++p) {
        assert_int_equal(taken[p].id, p);
        assert_true(taken[p].value == 49.0f && taken[p].tag == 49u);
    }
    assert_int_equal(q.accepted, n_ok);
    assert_int_equal(q.accepted + q.rejected, (uint32_t)CTL_P_COUNT);
    assert_true(q.accepted > 0u && q.rejected > 0u); /* w = 49 is taken, law = 49 is not */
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
    ctl_param_req_t r;
    assert_true(ctl_pq_pop(&q, &r));
    assert_true(r.id == (ctl_param_t)100u && r.value == 2.0f && r.tag == 88u);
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
