/* satmd host I/O: loop timing statistics. See loop_stats.h. */
#include "satmd_io/loop_stats.h"

#include <math.h>
#include <string.h>

void us_hist_add(us_hist_t *h, double v_us)
{
    long bin = (long)v_us;
    if (bin >= US_HIST_BINS)
        bin = US_HIST_BINS - 1;
    h->bins[bin]++;
    h->n++;
    if (v_us > h->max_us)
        h->max_us = v_us;
}

double us_hist_quantile(const us_hist_t *h, double q)
{
    if (h->n == 0)
        return 0.0;
    uint64_t want = (uint64_t)ceil(q * (double)h->n);
    if (want < 1)
        want = 1;
    uint64_t acc = 0;
    for (long i = 0; i < US_HIST_BINS; i++) {
        acc += h->bins[i];
        if (acc >= want)
            return (double)i + 1.0; /* upper edge of the bin: conservative */
    }
    return (double)US_HIST_BINS;
}

void loop_stats_init(loop_stats_t *s, double nominal_period_us)
{
    memset(s, 0, sizeof *s);
    s->nominal_us = nominal_period_us;
}

void loop_stats_period(loop_stats_t *s, double period_us)
{
    us_hist_add(&s->jitter, fabs(period_us - s->nominal_us));
    s->period_last_us = period_us;
    s->period_sum_win_us += period_us;
    s->n_win++;
}

double loop_stats_jitter_q(const loop_stats_t *s, double q)
{
    return us_hist_quantile(&s->jitter, q);
}

double loop_stats_window(loop_stats_t *s)
{
    double m = s->n_win ? s->period_sum_win_us / (double)s->n_win : s->period_last_us;
    s->period_sum_win_us = 0.0;
    s->n_win = 0;
    return m;
}
