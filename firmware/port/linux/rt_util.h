/*
 * satmd-ctrl: clocks and real-time set-up shared by its LCM and CAN transports.
 */
#ifndef SATMD_RT_UTIL_H
#define SATMD_RT_UTIL_H

#include <stddef.h>
#include <stdint.h>

/* CLOCK_MONOTONIC [us] */
double rt_mono_us(void);
/* CLOCK_REALTIME [ns] */
uint64_t rt_real_ns(void);
/* CLOCK_REALTIME [us] (LCM utime) */
int64_t rt_wall_utime(void);

/* Try SCHED_FIFO at `prio` and mlockall; write what happened ("SCHED_FIFO 80,
 * mlockall" or "... skipped (reason)") into note. Nothing is tried when
 * !wanted ("real-time scheduling not requested"). */
void rt_try_realtime(int wanted, int prio, char *note, size_t note_size);

#endif
