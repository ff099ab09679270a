/* satmd-ctrl: waiting between ticks, shared by both transports (ctrl_loop.h). */
#define _GNU_SOURCE
#include "ctrl_loop.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "satmd_io/rt_util.h"
#include "satmd_io/stop_signals.h"

int ctrl_loop_open(ctrl_loop_t *L, const ctrl_opts_t *o, double rate_hz)
{
    memset(L, 0, sizeof *L);
    L->o = o;
    L->rate_hz = rate_hz;
    L->tfd = -1;
    L->sfd = stop_signals_open();
    if (L->sfd < 0) {
        fprintf(stderr, "satmd-ctrl: error: signalfd: %s\n", strerror(errno));
        return 1;
    }
    /* before any thread exists (LCM's receive thread inherits the policy) */
    rt_try_realtime(ctrl_opts_want_rt(o), o->prio, L->rt_note, sizeof L->rt_note);
    if (o->mode == CTRL_MODE_FIXED) {
        /* with --align-us the first frame starts it (ctrl_loop_align) */
        L->tfd = rt_timer_open(rate_hz, !(o->align_us > 0.0));
        if (L->tfd < 0) {
            fprintf(stderr, "satmd-ctrl: error: timerfd: %s\n", strerror(errno));
            return 1;
        }
    }
    return 0;
}

void ctrl_loop_close(ctrl_loop_t *L)
{
    if (L->tfd >= 0)
        close(L->tfd);
    if (L->sfd >= 0)
        close(L->sfd);
    L->tfd = -1;
    L->sfd = -1;
}

void ctrl_loop_start(ctrl_loop_t *L)
{
    L->t_start_us = rt_mono_us();
}

bool ctrl_loop_align_pending(const ctrl_loop_t *L)
{
    return L->o->align_us > 0.0 && !L->aligned;
}

void ctrl_loop_align(ctrl_loop_t *L, const char *what)
{
    /* phase-lock the loop to the rig's sampling once: the first tick comes
     * align_us after this frame, then every period (both on CLOCK_MONOTONIC) */
    if (L->tfd < 0 || !ctrl_loop_align_pending(L))
        return;
    if (rt_timer_align(L->tfd, L->rate_hz, L->o->align_us)) {
        L->aligned = true;
        size_t len = strlen(L->rt_note);
        snprintf(L->rt_note + len, sizeof L->rt_note - len, "; ticks %.0f us after %s",
                 L->o->align_us, what);
    }
}

int ctrl_loop_wait(ctrl_loop_t *L, int io_fd)
{
    struct pollfd pf[3] = {{L->sfd, POLLIN, 0}, {io_fd, POLLIN, 0}, {L->tfd, POLLIN, 0}};
    int r = poll(pf, L->tfd >= 0 ? 3u : 2u, 100);
    if (r < 0 && errno != EINTR) {
        fprintf(stderr, "satmd-ctrl: error: poll: %s\n", strerror(errno));
        L->ended = true;
        return -1;
    }
    if (r > 0 && (pf[0].revents & POLLIN)) {
        L->signal = stop_signals_read(L->sfd);
        L->ended = true;
        return -1;
    }
    int ev = r == 0 ? CTRL_EV_IDLE : 0;
    if (r > 0 && (pf[1].revents & POLLIN))
        ev |= CTRL_EV_IO;
    if (L->o->duration_s > 0.0 && rt_mono_us() - L->t_start_us > L->o->duration_s * 1e6) {
        L->ended = true;
        return -1;
    }
    if (r > 0 && L->tfd >= 0 && (pf[2].revents & POLLIN)) {
        uint64_t expirations = 0;
        if (read(L->tfd, &expirations, sizeof expirations) == (ssize_t)sizeof expirations) {
            if (expirations > 1)
                L->timer_missed += expirations - 1;
            ev |= CTRL_EV_TIMER;
        }
    }
    return ev;
}

const char *ctrl_loop_stop_reason(const ctrl_loop_t *L, bool stopped_on_last,
                                  const char *last_what)
{
    return L->signal == SIGINT ? "SIGINT" : L->signal == SIGTERM ? "SIGTERM"
           : stopped_on_last ? last_what : "duration";
}

uint64_t ctrl_loop_status_every(const ctrl_opts_t *o, float rate_hz)
{
    return o->status_hz > 0.0 ? (uint64_t)fmax(1.0, round((double)rate_hz / o->status_hz)) : 0;
}
