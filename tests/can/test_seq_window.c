/*
 * The sequence window (firmware/wire/src/seq_window.c) as LCM and CAN use it, built
 * with -fsanitize=undefined -fno-sanitize-recover: a signed overflow aborts the test.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "satmd/seq_window.h"

static int failures;

#define CHECK(cond)                                                        \
    do {                                                                   \
        if (!(cond)) {                                                     \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
            failures++;                                                    \
        }                                                                  \
    } while (0)

/* seq 2^62 and 0 alternating: no overflow, nothing lost, the hostile frames ignored */
static void test_alternating_huge_and_zero(void)
{
    seqw_t s;
    seqw_init(&s, SEQW_WINDOW, SEQW_RESYNC_AFTER);
    for (int i = 0; i < 10; ++i) {
        (void)seqw_accept(&s, (int64_t)1 << 62);
        (void)seqw_accept(&s, 0);
    }
    CHECK(s.lost >= 0 && s.lost < SEQW_WINDOW);
    CHECK(s.jumps_refused >= 9);
}

/* one frame with seq 2^62 amid a real sequence: every later real frame is taken */
static void test_one_huge_frame_does_not_poison(void)
{
    seqw_t s;
    seqw_init(&s, SEQW_WINDOW, SEQW_RESYNC_AFTER);
    int taken = 0;
    for (int64_t q = 0; q < 100; ++q) {
        if (q == 50)
            CHECK(!seqw_accept(&s, (int64_t)1 << 62));
        taken += seqw_accept(&s, q) ? 1 : 0;
    }
    CHECK(taken == 100);
    CHECK(s.jumps_refused == 1);
    CHECK(s.lost == 0);
    CHECK(s.resyncs == 0);
}

/* a sequence that really moved (a rig restarted elsewhere) is followed after N frames */
static void test_resync_after_consistent_frames(void)
{
    seqw_t s;
    seqw_init(&s, SEQW_WINDOW, SEQW_RESYNC_AFTER);
    for (int64_t q = 0; q < 10; ++q)
        CHECK(seqw_accept(&s, q));
    int taken = 0;
    for (int64_t q = 1000000; q < 1000010; ++q)
        taken += seqw_accept(&s, q) ? 1 : 0;
    CHECK(s.resyncs == 1);
    CHECK(taken == 10 - ((int)SEQW_RESYNC_AFTER - 1));
    CHECK(s.jumps_refused == SEQW_RESYNC_AFTER - 1);
    CHECK(s.last == 1000009);
}

/* within the window: a gap is lost frames, a repeat or an old frame out of order,
 * seq 0 after a run a new run */
static void test_window_repeat_restart(void)
{
    seqw_t s;
    seqw_init(&s, SEQW_WINDOW, SEQW_RESYNC_AFTER);
    CHECK(seqw_accept(&s, 0));
    CHECK(seqw_accept(&s, 5));
    CHECK(s.lost == 4);
    CHECK(!seqw_accept(&s, 4));
    CHECK(!seqw_accept(&s, 5));
    CHECK(s.out_of_order == 2);
    CHECK(seqw_accept(&s, 5 + SEQW_WINDOW));
    CHECK(!seqw_accept(&s, 5 + 3 * SEQW_WINDOW));
    CHECK(!seqw_accept(&s, -7));
    CHECK(s.jumps_refused == 2);
    CHECK(seqw_accept(&s, 0));
    CHECK(s.restarts == 1);
}

/* the hostile frame first: the real sequence (older) takes over after N frames */
static void test_huge_first_frame(void)
{
    seqw_t s;
    seqw_init(&s, SEQW_WINDOW, SEQW_RESYNC_AFTER);
    CHECK(seqw_accept(&s, (int64_t)1 << 62));
    int taken = 0;
    for (int64_t q = 1; q <= 20; ++q)
        taken += seqw_accept(&s, q) ? 1 : 0;
    CHECK(taken == 20 - ((int)SEQW_RESYNC_AFTER - 1));
    CHECK(s.resyncs == 1);
    CHECK(s.last == 20);
    CHECK(s.out_of_order == SEQW_RESYNC_AFTER - 1);
}

int main(void)
{
    test_huge_first_frame();
    test_alternating_huge_and_zero();
    test_one_huge_frame_does_not_poison();
    test_resync_after_consistent_frames();
    test_window_repeat_restart();
    if (failures)
        fprintf(stderr, "test_seq_window: %d checks failed\n", failures);
    return failures ? 1 : 0;
}
