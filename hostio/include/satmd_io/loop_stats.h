/*
 * satmd host I/O: loop timing statistics (no allocation, O(1) per sample).
 *
 * Periods are measured by the Linux port on
 * CLOCK_MONOTONIC; jitter is |period - nominal|, kept in a 1 us histogram so
 * that the 99th percentile since start costs one scan when telemetry is sent.
 * The histogram (us_hist_t) also serves other times, e.g. satmd-ctrl's CAN
 * receive -> command latency.
 */
#ifndef SATMD_LOOP_STATS_H
#define SATMD_LOOP_STATS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define US_HIST_BINS 20000 /* 1 us bins; the last one collects everything from 19999 us */

/* Times [us] in 1 us bins. Zero it (memset) to start. */
typedef struct {
    uint64_t n;
    double max_us;
    uint32_t bins[US_HIST_BINS];
} us_hist_t;

/* Count one time v_us >= 0. */
void us_hist_add(us_hist_t *h, double v_us);
/* Quantile q (0..1) [us]: the upper edge of the bin that holds it
 * (conservative); 0 when empty. */
double us_hist_quantile(const us_hist_t *h, double q);

typedef struct {
    double nominal_us;
    double period_last_us;
    double period_sum_win_us; /* since the previous loop_stats_window() */
    uint64_t n_win;
    us_hist_t jitter; /* |period - nominal| */
} loop_stats_t;

void loop_stats_init(loop_stats_t *s, double nominal_period_us);
void loop_stats_period(loop_stats_t *s, double period_us);
/* Percentile q (0..1) of the jitter since start [us]; 0 when empty. */
double loop_stats_jitter_q(const loop_stats_t *s, double q);
/* Mean period since the previous call [us] (the last period if none). */
double loop_stats_window(loop_stats_t *s);

#ifdef __cplusplus
}
#endif

#endif
