/*
 * satmd host I/O: clocks, the loop timer and real-time set-up (satmd-ctrl's
 * LCM and CAN transports).
 */
#ifndef SATMD_RT_UTIL_H
#define SATMD_RT_UTIL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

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

/* A non-blocking CLOCK_MONOTONIC timerfd with the period 1/rate_hz (rounded to
 * whole ns), first expiring one period from now, or disarmed when !armed (then
 * rt_timer_align() starts it). -1 on failure (errno). */
int rt_timer_open(double rate_hz, bool armed);

/* (Re)start the timer so that it first expires delay_us from now, then every
 * period: phase-locks the loop to a rig's sampling. false on failure. */
bool rt_timer_align(int fd, double rate_hz, double delay_us);

/* Start-up must be over within s seconds of wall time: else `what` (one line) is
 * written to stderr and the process exits with status 1 (SIGALRM; a library call
 * that blocks cannot hold a --duration off). s <= 0 disarms it. */
void rt_startup_deadline(double s, const char *what);

/* A random non-zero 63-bit id for this start (the kernel's random source; the clock
 * and the pid if it is not available). */
int64_t rt_boot_nonce(void);

#ifdef __cplusplus
}
#endif

#endif
