/* satmd host I/O: loop timing statistics. See loop_stats.h. */
#include "satmd_io/loop_stats.h"

#include <math.h>
#include <string.h>

void loop_stats_init(loop_stats_t *s, double nominal_period_us)
{
    memset(s, 0, sizeof *s);
    s->nominal_us = nominal_period_us;
}

void loop_stats_period(loop_stats_t *s, double period_us)
{
    double j = fabs(period_us - s->nominal_us);
    long bin = (long)j;
    if (bin >= LOOP_STATS_BINS)
        bin = LOOP_STATS_BINS - 1;
    s->hist[bin]++;
    s->n_periods++;
    s->period_last_us = period_us;
    s->period_sum_win_us += period_us;
    s->n_win++;
    if (j > s->jitter_max_us)
        s->jitter_max_us = j;
}

void loop_stats_exec(loop_stats_t *s, double exec_us)
{
    s->exec_last_us = exec_us;
    if (exec_us > s->exec_max_us)
        s->exec_max_us = exec_us;
}

double loop_stats_jitter_q(const loop_stats_t *s, double q)
{
    if (s->n_periods == 0)
        return 0.0;
    uint64_t want = (uint64_t)ceil(q * (double)s->n_periods);
    if (want < 1)
        want = 1;
    uint64_t acc = 0;
    for (long i = 0; i < LOOP_STATS_BINS; i++) {
        acc += s->hist[i];
        if (acc >= want)
            return (double)i + 1.0; /* upper edge of the bin: conservative */
    }
    return (double)LOOP_STATS_BINS;
}

double loop_stats_window(loop_stats_t *s)
{
    double m = s->n_win ? s->period_sum_win_us / (double)s->n_win : s->period_last_us;
    s->period_sum_win_us = 0.0;
    s->n_win = 0;
    return m;
}
