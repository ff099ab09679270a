/* satmd-ctrl: waiting between ticks, shared by both transports (ctrl_loop.h). */
#define _GNU_SOURCE
#include "ctrl_loop.h"

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "satmd/ctl_params.h"
#include "satmd/param_text.h"
#include "satmd_io/rt_util.h"
#include "satmd_io/stop_signals.h"

/* ---- the diagnostics ring (ctrl_log) ---------------------------------------- */
static struct {
    char line[CTRL_LOG_LINES][CTRL_LOG_LINE_MAX];
    uint16_t len[CTRL_LOG_LINES];
    uint32_t head, n; /* oldest line, lines queued */
    uint32_t off;     /* bytes of the oldest line already written */
    uint64_t dropped;
} g_log;

void ctrl_log(const char *fmt, ...)
{
    if (g_log.n == CTRL_LOG_LINES) {
        g_log.dropped++;
        return;
    }
    const uint32_t at = (g_log.head + g_log.n) % CTRL_LOG_LINES;
    char *buf = g_log.line[at];
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(buf, CTRL_LOG_LINE_MAX - 1u, fmt, ap);
    va_end(ap);
    if (k < 0)
        return;
    size_t len = (size_t)k < CTRL_LOG_LINE_MAX - 2u ? (size_t)k : CTRL_LOG_LINE_MAX - 2u;
    buf[len++] = '\n';
    g_log.len[at] = (uint16_t)len;
    g_log.n++;
}

/* write queued lines while poll says stderr takes them; wait at most timeout_ms */
static void log_write(int timeout_ms)
{
    while (g_log.n > 0) {
        struct pollfd pf = {STDERR_FILENO, POLLOUT, 0};
        if (poll(&pf, 1, timeout_ms) <= 0 || !(pf.revents & POLLOUT))
            return; /* full (or closed): the lines wait, later ones may be dropped */
        const uint32_t at = g_log.head;
        const ssize_t w = write(STDERR_FILENO, g_log.line[at] + g_log.off, g_log.len[at] - g_log.off);
        if (w <= 0)
            return;
        g_log.off += (uint32_t)w;
        if (g_log.off >= g_log.len[at]) {
            g_log.off = 0;
            g_log.head = (g_log.head + 1u) % CTRL_LOG_LINES;
            g_log.n--;
        }
    }
}

void ctrl_log_flush(void)
{
    log_write(0);
}

void ctrl_log_flush_end(int timeout_ms)
{
    log_write(timeout_ms);
}

uint64_t ctrl_log_dropped(void)
{
    return g_log.dropped;
}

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
    ctrl_log_flush(); /* between ticks, never blocking */
    struct pollfd pf[3] = {{L->sfd, POLLIN, 0}, {io_fd, POLLIN, 0}, {L->tfd, POLLIN, 0}};
    const int soon = L->wait_ms > 0 && L->wait_ms < 100;
    int r = poll(pf, L->tfd >= 0 ? 3u : 2u, soon ? L->wait_ms : 100);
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
    int ev = r == 0 ? (soon ? CTRL_EV_SOON : CTRL_EV_IDLE) : 0;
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

void ctrl_loop_banner(const ctrl_loop_t *L, const ctl_config_t *cfg, const char *transport)
{
    if (L->o->quiet)
        return;
    const ctl_param_desc_t *law = ctl_param_find("law");
    fprintf(stderr, "satmd-ctrl: %s mode, %g Hz, law %s, w %g %s; %s; %s\n",
            L->o->mode == CTRL_MODE_FIXED ? "fixed-rate" : "lockstep", (double)cfg->rate_hz,
            satmd_param_enum_name(law, (uint32_t)cfg->law), (double)cfg->w_per_s,
            ctl_param_find("w_per_s")->unit, L->rt_note, transport);
}

void ctrl_param_report(ctl_param_t id, float value, ctl_status_t status, bool quiet, char *buf,
                       size_t len)
{
    const ctl_param_desc_t *d = ctl_param_by_online_id(id);
    char range[160];
    if (d == NULL)
        snprintf(buf, len, "id %d=%g rejected: unknown parameter (online ids 0 .. %d)", (int)id,
                 (double)value, (int)CTL_P_COUNT - 1);
    else if (status == CTL_OK)
        snprintf(buf, len, "%s=%g accepted (applied at the next step)", d->key, (double)value);
    else {
        satmd_param_number_range_text(d, range, sizeof range);
        snprintf(buf, len, "%s=%g rejected: %s %s", d->key, (double)value,
                 isfinite(value) ? "outside" : "not a finite number; allowed", range);
    }
    if (!quiet)
        ctrl_log("satmd-ctrl: param %s", buf);
}
