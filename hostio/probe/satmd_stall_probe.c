/*
 * satmd-stall-probe: the machine's stalls of one CPU, as a thread that does nothing
 * else sees them, to tell them from a loop's own.
 *
 * A real-time loop that misses its period was either kept from the CPU by something
 * above it (the hypervisor taking the virtual CPU away, an interrupt storm, the kernel's
 * real-time throttling) or was slow itself (its own work, a lock, a page fault, a
 * socket). Run on the loop's CPU at a SCHED_FIFO priority above the loop's (chrt, taskset),
 * this process sleeps to an absolute deadline every --period-us and notes each wake-up
 * that comes more than --gap-us after the one before: the CPU was not given to the
 * highest priority for that long, so neither was it to the loop. A loop stall that such
 * a gap covers is the machine's; one that none covers is the loop's. The probe's own
 * cost on that CPU is one short wake-up a period.
 *
 *   satmd-stall-probe [--period-us N] [--gap-us N] [--seconds S] OUT
 *
 * Runs --seconds (0, the default: until SIGINT or SIGTERM), then writes OUT: a header
 * line, then one line per gap, "START_UTIME END_UTIME" (wall clock, us since the epoch,
 * the clock of LCM's utime fields; from the deadline it missed to its wake-up), in the
 * order seen. Nothing is written while it runs.
 * At most 65536 gaps are kept; more are counted (the header's "lost=").
 */
#define _GNU_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#define MAX_GAPS 65536u

typedef struct {
    int64_t start_us, end_us; /* wall clock */
} gap_t;

static gap_t g_gaps[MAX_GAPS];
static volatile sig_atomic_t g_stop;

static void on_stop(int sig)
{
    (void)sig;
    g_stop = 1;
}

static int64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int64_t wall_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* an integer option in [lo, hi], or a message naming it, the value and the range */
static int parse_int(const char *name, const char *s, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi) {
        fprintf(stderr, "satmd-stall-probe: error: %s %s: not an integer in %ld..%ld\n", name,
                s, lo, hi);
        return -1;
    }
    *out = v;
    return 0;
}

static int usage(void)
{
    fprintf(stderr, "usage: satmd-stall-probe [--period-us 100..100000] [--gap-us N > period]"
                    " [--seconds 0..86400] OUT\n");
    return 2;
}

int main(int argc, char **argv)
{
    long period_us = 1000, gap_us = 3000, seconds = 0;
    const char *out = NULL;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        long *dst = NULL, lo = 0, hi = 0;
        if (strcmp(a, "--period-us") == 0)
            dst = &period_us, lo = 100, hi = 100000;
        else if (strcmp(a, "--gap-us") == 0)
            dst = &gap_us, lo = 1, hi = 10000000;
        else if (strcmp(a, "--seconds") == 0)
            dst = &seconds, lo = 0, hi = 86400;
        else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "satmd-stall-probe: error: unknown option %s\n", a);
            return usage();
        } else if (out == NULL) {
            out = a;
            continue;
        } else {
            fprintf(stderr, "satmd-stall-probe: error: one OUT file, got %s too\n", a);
            return usage();
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "satmd-stall-probe: error: %s needs a value\n", a);
            return usage();
        }
        if (parse_int(a, argv[++i], lo, hi, dst) != 0)
            return 2;
    }
    if (out == NULL)
        return usage();
    if (gap_us <= period_us) {
        fprintf(stderr, "satmd-stall-probe: error: --gap-us %ld: must exceed --period-us %ld\n",
                gap_us, period_us);
        return 2;
    }
    FILE *f = fopen(out, "w"); /* opened first: a bad path is said before the run */
    if (f == NULL) {
        fprintf(stderr, "satmd-stall-probe: error: %s: %s\n", out, strerror(errno));
        return 1;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop; /* no SA_RESTART: the sleep returns EINTR */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    (void)mlockall(MCL_CURRENT | MCL_FUTURE); /* a page fault would be a stall of its own */

    const int64_t period_ns = period_us * 1000, gap_ns = gap_us * 1000;
    const int64_t t0 = mono_ns();
    const int64_t end = seconds > 0 ? t0 + seconds * 1000000000 : INT64_MAX;
    int64_t prev = t0, next = t0, wakes = 0, longest = 0;
    uint64_t n = 0, lost = 0;
    while (!g_stop) {
        next += period_ns;
        struct timespec ts = {(time_t)(next / 1000000000), (long)(next % 1000000000)};
        int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
        if (rc != 0 && rc != EINTR) {
            fprintf(stderr, "satmd-stall-probe: error: clock_nanosleep: %s\n", strerror(rc));
            break;
        }
        const int64_t now = mono_ns();
        ++wakes;
        if (now - prev > gap_ns) {
            if (n < MAX_GAPS) {
                /* from the deadline missed (not the wake-up before it) to now, on the wall
                 * clock read now: a step of that clock (a guest's, after a pause) moves
                 * only the gaps after it */
                const int64_t wall_now = wall_ns();
                const int64_t from = next < now ? next : prev;
                g_gaps[n].start_us = (wall_now - (now - from)) / 1000;
                g_gaps[n].end_us = wall_now / 1000;
                ++n;
            } else {
                ++lost;
            }
        }
        if (now - prev > longest)
            longest = now - prev;
        prev = now;
        if (next < now) /* late: the next deadline from now, not a burst to catch up */
            next = now;
        if (now >= end)
            break;
    }
    fprintf(f, "# satmd-stall-probe period_us=%ld gap_us=%ld wakes=%" PRId64 " gaps=%" PRIu64
               " lost=%" PRIu64 " longest_us=%" PRId64 " seconds=%.3f\n",
            period_us, gap_us, wakes, n + lost, lost, longest / 1000,
            (double)(prev - t0) * 1e-9);
    for (uint64_t k = 0; k < n; ++k)
        fprintf(f, "%" PRId64 " %" PRId64 "\n", g_gaps[k].start_us, g_gaps[k].end_us);
    if (fclose(f) != 0) {
        fprintf(stderr, "satmd-stall-probe: error: %s: %s\n", out, strerror(errno));
        return 1;
    }
    return 0;
}
