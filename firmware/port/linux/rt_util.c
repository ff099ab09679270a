/* satmd-ctrl: clocks and real-time set-up (rt_util.h). */
#define _GNU_SOURCE
#include "rt_util.h"

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

double rt_mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec * 1e-3;
}

uint64_t rt_real_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

int64_t rt_wall_utime(void)
{
    return (int64_t)(rt_real_ns() / 1000u);
}

void rt_try_realtime(int wanted, int prio, char *note, size_t note_size)
{
    if (!wanted) {
        snprintf(note, note_size, "real-time scheduling not requested");
        return;
    }
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = prio;
    char fifo[80], lock[80];
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0)
        snprintf(fifo, sizeof fifo, "SCHED_FIFO %d", prio);
    else
        snprintf(fifo, sizeof fifo, "SCHED_FIFO skipped (%s)", strerror(errno));
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
        snprintf(lock, sizeof lock, "mlockall");
    else
        snprintf(lock, sizeof lock, "mlockall skipped (%s)", strerror(errno));
    snprintf(note, note_size, "%s, %s", fifo, lock);
}
