/*
 * satmd host I/O: loop timing statistics (no allocation, O(1) per sample).
 *
 * Periods and execution times are measured by the Linux port on
 * CLOCK_MONOTONIC; jitter is |period - nominal|, kept in a 1 us histogram so
 * that the 99th percentile since start costs one scan when telemetry is sent.
 */
#ifndef SATMD_LOOP_STATS_H
#define SATMD_LOOP_STATS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define LOOP_STATS_BINS 20000 /* 1 us bins; the last one collects >= 20 ms */

typedef struct {
    double nominal_us;
    uint64_t n_periods;
    double period_last_us;
    double period_sum_win_us; /* since the previous loop_stats_window() */
    uint64_t n_win;
    double jitter_max_us;
    double exec_last_us;
    double exec_max_us;
    uint32_t hist[LOOP_STATS_BINS];
} loop_stats_t;

void loop_stats_init(loop_stats_t *s, double nominal_period_us);
void loop_stats_period(loop_stats_t *s, double period_us);
void loop_stats_exec(loop_stats_t *s, double exec_us);
/* Percentile q (0..1) of the jitter since start [us]; 0 when empty. */
double loop_stats_jitter_q(const loop_stats_t *s, double q);
/* Mean period since the previous call [us] (the last period if none). */
double loop_stats_window(loop_stats_t *s);

#ifdef __cplusplus
}
#endif

#endif
