/* satmd host I/O: clocks, loop timer, real-time set-up (rt_util.h). */
#define _GNU_SOURCE
#include "satmd_io/rt_util.h"

#include <errno.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/random.h>
#include <sys/time.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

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

static struct timespec period_ts(double rate_hz)
{
    long period_ns = lround(1e9 / rate_hz);
    struct timespec ts;
    ts.tv_sec = period_ns / 1000000000L;
    ts.tv_nsec = period_ns % 1000000000L;
    return ts;
}

int rt_timer_open(double rate_hz, bool armed)
{
    int fd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK);
    if (fd < 0)
        return -1;
    struct itimerspec its;
    memset(&its, 0, sizeof its);
    if (armed) {
        its.it_interval = period_ts(rate_hz);
        its.it_value = its.it_interval;
    }
    if (timerfd_settime(fd, 0, &its, NULL) != 0) {
        int e = errno;
        close(fd);
        errno = e;
        return -1;
    }
    return fd;
}

bool rt_timer_align(int fd, double rate_hz, double delay_us)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    long long first_ns = (long long)now.tv_sec * 1000000000LL + now.tv_nsec +
                         (long long)llround(delay_us * 1e3);
    struct itimerspec its;
    memset(&its, 0, sizeof its);
    its.it_interval = period_ts(rate_hz);
    its.it_value.tv_sec = (time_t)(first_ns / 1000000000LL);
    its.it_value.tv_nsec = (long)(first_ns % 1000000000LL);
    return timerfd_settime(fd, TFD_TIMER_ABSTIME, &its, NULL) == 0;
}

/* ---- start-up deadline ---------------------------------------------------------- */
static char g_deadline_msg[256];
static size_t g_deadline_len;

static void deadline_hit(int sig)
{
    (void)sig;
    ssize_t w = write(STDERR_FILENO, g_deadline_msg, g_deadline_len);
    (void)w;
    _exit(1);
}

void rt_startup_deadline(double s, const char *what)
{
    struct itimerval it;
    memset(&it, 0, sizeof it);
    if (s > 0.0) {
        int n = snprintf(g_deadline_msg, sizeof g_deadline_msg, "%s\n", what);
        g_deadline_len = n < 0 ? 0u : (size_t)n < sizeof g_deadline_msg ? (size_t)n
                                                                           : sizeof g_deadline_msg - 1u;
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = deadline_hit;
        sigemptyset(&sa.sa_mask);
        (void)sigaction(SIGALRM, &sa, NULL);
        it.it_value.tv_sec = (time_t)s;
        it.it_value.tv_usec = (suseconds_t)((s - (double)(time_t)s) * 1e6);
        if (it.it_value.tv_sec == 0 && it.it_value.tv_usec == 0)
            it.it_value.tv_usec = 1;
    }
    (void)setitimer(ITIMER_REAL, &it, NULL);
}

/* e.g. satmd-ctrl's session id: a restarted controller announces another one, so the
 * rig can tell it from the old one and from a stray status sender */
int64_t rt_boot_nonce(void)
{
    uint64_t v = 0;
    if (getrandom(&v, sizeof v, GRND_NONBLOCK) != (ssize_t)sizeof v) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        v = ((uint64_t)ts.tv_sec * 1000000007u) ^ ((uint64_t)ts.tv_nsec << 20) ^ (uint64_t)getpid();
    }
    v &= 0x7fffffffffffffffull;
    return v ? (int64_t)v : 1;
}
