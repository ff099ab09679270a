/*
 * satmd-ctrl: the satmd firmware core as a Linux process on LCM.
 *
 *   rig --SATMD_SENSOR (sensor_frame)--> satmd-ctrl --SATMD_CMD (damper_cmd)--> rig
 *   operator --SATMD_PARAMS (ctrl_params)--> satmd-ctrl --SATMD_STATUS (ctrl_status)--> spy/log
 *
 * Modes
 *   fixed     a timerfd wakes the loop at --rate (500 Hz default); each step
 *             takes the newest sensor frame received since the previous step
 *             (none: the core holds its output and counts a missing sample).
 *             SCHED_FIFO and mlockall are tried (--rt auto) and skipped when not
 *             permitted; the outcome is in ctrl_status.rt_note.
 *   lockstep  one step per received sensor frame, answered at once with that
 *             frame's sequence number; the period passed to the core is the
 *             nominal 1/rate, so the run is deterministic and bit-identical to
 *             the emulator's in-process runner of the same configuration.
 *
 * Parameters from SATMD_PARAMS are range checked and applied at the next step
 * (ctl_set_param); each rejected field is counted and described in telemetry.
 * SIGINT/SIGTERM end the loop cleanly: a last ctrl_status is published and the
 * counters are printed on stderr.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "lcmtypes/satmd_ctrl_params.h"
#include "lcmtypes/satmd_ctrl_status.h"
#include "lcmtypes/satmd_damper_cmd.h"
#include "lcmtypes/satmd_sensor_frame.h"
#include "satmd/ctl.h"
#include "satmd/ctl_app.h"
#include "satmd/port.h"

#include "satmd_io/loop_stats.h"
#include "satmd_io/rt_util.h"
#include "satmd_io/stop_signals.h"
#include "satmd_io/udpm_direct.h"

#include "can_port.h"
#include "ctrl_config.h"

#define CH_SENSOR "SATMD_SENSOR"
#define CH_CMD "SATMD_CMD"
#define CH_STATUS "SATMD_STATUS"
#define CH_PARAMS "SATMD_PARAMS"

typedef enum { MODE_FIXED = 0, MODE_LOCKSTEP = 1 } ctrl_mode_t;

#define FRAME_QUEUE 64 /* lockstep: frames waiting for their step */
#define PARAM_QUEUE 64 /* parameter fields waiting for the next tick */

/* The Linux port's state. port.h is a singleton contract (one loop per
 * process), so this lives in one static object. */
typedef struct {
    /* options */
    ctrl_mode_t mode;
    const char *url;
    double status_hz;
    int rt; /* -1 auto, 0 off, 1 on */
    int prio;
    double duration_s;
    bool exit_on_last;
    bool quiet;
    float rate_hz;

    /* LCM and loop plumbing */
    lcm_t *lcm;
    int sfd, tfd, lcm_fd;
    int rx_fd;            /* lockstep on udpm: our own receive socket (-1: liblcm's) */
    int64_t rx_foreign;   /* datagrams on it for channels this process does not take */
    int64_t rx_bad;       /* datagrams on it that are not LCM short messages */
    double t_start_us;
    int signal;
    bool stop_after_tick; /* FLAG_LAST seen (with --exit-on-last) */
    bool ended;
    int64_t timer_missed;
    double align_us;      /* fixed mode: >0 = start the timer this long after the first frame */
    bool aligned;

    /* sensor frames */
    satmd_sensor_frame fifo[FRAME_QUEUE]; /* lockstep: in order; fixed: slot 0 = newest */
    unsigned fifo_head, fifo_n;
    satmd_sensor_frame cur;  /* frame of the current tick */
    bool cur_valid;
    double cur_arrival_us;   /* lockstep: monotonic time of the tick's start */
    int64_t last_rx_seq;
    int64_t last_used_seq;

    /* parameters */
    struct { ctl_param_t id; float value; } pq[PARAM_QUEUE];
    unsigned pq_head, pq_n;

    /* counters kept by the port (the core counts its own in ctl.counters) */
    int64_t frames_received, frames_rejected_decode, frames_out_of_order;
    int64_t frames_skipped, frames_lost;
    int64_t params_accepted, params_rejected, last_request_id;
    char last_reject[200];
    char rt_note[200];

    loop_stats_t hist; /* jitter histogram for the p99 */
    uint64_t status_every;
    uint32_t ticks_seen;
} port_state_t;

static port_state_t g;
static ctl_app_t g_app;

/* ---- lockstep receive on udpm without liblcm's receive thread ------------------
 * (udpm_direct.h): the loop reads the group's socket itself and skips other channels
 * in place; in lockstep that removed 4 of the 6 context switches of a frame's round
 * trip on the loop's CPU. Only short (unfragmented) messages are taken: sensor_frame
 * and ctrl_params always are. */
static void on_sensor(const lcm_recv_buf_t *rbuf, const char *channel, void *user);
static void on_params(const lcm_recv_buf_t *rbuf, const char *channel, void *user);

/* Take every datagram queued on the socket; sensor frames and parameters go to the
 * same handlers liblcm would call. */
static void direct_rx_drain(void)
{
    static uint8_t buf[65536];
    for (;;) {
        ssize_t n = recv(g.rx_fd, buf, sizeof buf - 1, 0);
        if (n < 0)
            return; /* EAGAIN: drained (other errors: poll reports them again) */
        const char *ch;
        const uint8_t *payload;
        uint32_t size;
        bool fragment;
        if (!udpm_parse_short(buf, (size_t)n, &ch, &payload, &size, &fragment)) {
            /* "LC03": a fragment of a large message, never one of ours */
            if (fragment)
                g.rx_foreign++;
            else
                g.rx_bad++;
            continue;
        }
        lcm_recv_buf_t rb;
        memset(&rb, 0, sizeof rb);
        rb.data = (void *)payload;
        rb.data_size = size;
        rb.recv_utime = rt_wall_utime();
        rb.lcm = g.lcm;
        if (strcmp(ch, CH_SENSOR) == 0)
            on_sensor(&rb, ch, NULL);
        else if (strcmp(ch, CH_PARAMS) == 0)
            on_params(&rb, ch, NULL);
        else
            g.rx_foreign++;
    }
}

/* ---- LCM handlers (run inside port_wait_tick only) ---------------------------- */
static void on_sensor(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    (void)user;
    satmd_sensor_frame f;
    if (satmd_sensor_frame_decode(rbuf->data, 0, (int)rbuf->data_size, &f) < 0) {
        g.frames_rejected_decode++;
        return;
    }
    g.frames_received++;
    if (f.seq == 0 && g.last_rx_seq > 0)
        g.last_rx_seq = -1; /* the rig started a new run: its sequence restarts */
    if (g.last_rx_seq >= 0 && f.seq <= g.last_rx_seq) {
        g.frames_out_of_order++; /* older than, or a repeat of, one already seen */
        return;
    }
    if (g.last_rx_seq >= 0 && f.seq > g.last_rx_seq + 1)
        g.frames_lost += f.seq - g.last_rx_seq - 1;
    g.last_rx_seq = f.seq;

    if (g.mode == MODE_FIXED) {
        if (g.align_us > 0.0 && !g.aligned) {
            /* phase-lock the loop to the rig's sampling once: the first tick comes
             * align_us after this frame, then every period (both on CLOCK_MONOTONIC) */
            if (rt_timer_align(g.tfd, (double)g.rate_hz, g.align_us)) {
                g.aligned = true;
                size_t len = strlen(g.rt_note);
                snprintf(g.rt_note + len, sizeof g.rt_note - len, "; ticks %.0f us after frames",
                         g.align_us);
            }
        }
        if (g.fifo_n > 0)
            g.frames_skipped++; /* superseded before a step used it */
        g.fifo[0] = f;
        g.fifo_n = 1;
        return;
    }
    if (g.fifo_n == FRAME_QUEUE) {
        g.frames_skipped++; /* controller far behind: drop the oldest */
        g.fifo_head = (g.fifo_head + 1u) % FRAME_QUEUE;
        g.fifo_n--;
    }
    g.fifo[(g.fifo_head + g.fifo_n) % FRAME_QUEUE] = f;
    g.fifo_n++;
}

static void param_reject(const char *what, float value, const char *why)
{
    g.params_rejected++;
    snprintf(g.last_reject, sizeof g.last_reject, "%s=%g rejected: %s", what, (double)value, why);
    if (!g.quiet)
        fprintf(stderr, "satmd-ctrl: param %s\n", g.last_reject);
}

static void queue_param(ctl_param_t id, float value)
{
    const ctl_param_info_t *pi = ctl_param_info(id);
    if (g.pq_n == PARAM_QUEUE) {
        param_reject(pi ? pi->name : "?", value, "parameter queue full");
        return;
    }
    g.pq[(g.pq_head + g.pq_n) % PARAM_QUEUE].id = id;
    g.pq[(g.pq_head + g.pq_n) % PARAM_QUEUE].value = value;
    g.pq_n++;
}

static void on_params(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    (void)user;
    satmd_ctrl_params p;
    if (satmd_ctrl_params_decode(rbuf->data, 0, (int)rbuf->data_size, &p) < 0) {
        g.params_rejected++;
        snprintf(g.last_reject, sizeof g.last_reject,
                 "ctrl_params message of %u bytes failed to decode", (unsigned)rbuf->data_size);
        return;
    }
    g.last_request_id = p.request_id;
    const int32_t known = SATMD_CTRL_PARAMS_SET_LAW | SATMD_CTRL_PARAMS_SET_W |
                          SATMD_CTRL_PARAMS_SET_CMD_ON | SATMD_CTRL_PARAMS_SET_CMD_OFF |
                          SATMD_CTRL_PARAMS_SET_CMD_PASSIVE | SATMD_CTRL_PARAMS_SET_CMD_FAILSAFE;
    if (p.mask & ~known) {
        g.params_rejected++;
        snprintf(g.last_reject, sizeof g.last_reject,
                 "mask 0x%x has unknown bits 0x%x (allowed 0x%x); those ignored",
                 (unsigned)p.mask, (unsigned)(p.mask & ~known), (unsigned)known);
    }
    if (p.mask & SATMD_CTRL_PARAMS_SET_LAW)
        queue_param(CTL_P_LAW, (float)p.law);
    if (p.mask & SATMD_CTRL_PARAMS_SET_W)
        queue_param(CTL_P_W, p.w_per_s);
    if (p.mask & SATMD_CTRL_PARAMS_SET_CMD_ON)
        queue_param(CTL_P_CMD_ON, p.cmd_on_V);
    if (p.mask & SATMD_CTRL_PARAMS_SET_CMD_OFF)
        queue_param(CTL_P_CMD_OFF, p.cmd_off_V);
    if (p.mask & SATMD_CTRL_PARAMS_SET_CMD_PASSIVE)
        queue_param(CTL_P_CMD_PASSIVE, p.cmd_passive_V);
    if (p.mask & SATMD_CTRL_PARAMS_SET_CMD_FAILSAFE)
        queue_param(CTL_P_CMD_FAILSAFE, p.cmd_failsafe_V);
    satmd_ctrl_params_decode_cleanup(&p);
}

static void publish_status(const ctl_t *ctl, const ctl_out_t *out, const ctl_loop_stats_t *st);

/* ---- port.h ------------------------------------------------------------------- */

/* Wait for the timer (fixed) or the next frame (lockstep), serving LCM and
 * signals meanwhile. */
bool port_wait_tick(uint64_t *t_us)
{
    if (can_port_active())
        return can_port_wait_tick(t_us);
    if (g.stop_after_tick)
        g.ended = true;
    while (!g.ended) {
        if (g.mode == MODE_LOCKSTEP && g.fifo_n > 0) {
            g.cur = g.fifo[g.fifo_head];
            g.fifo_head = (g.fifo_head + 1u) % FRAME_QUEUE;
            g.fifo_n--;
            g.cur_valid = true;
            g.cur_arrival_us = rt_mono_us();
            if ((g.cur.flags & SATMD_SENSOR_FRAME_FLAG_LAST) && g.exit_on_last)
                g.stop_after_tick = true;
            /* the rig owns time: the tick is the frame's rig time */
            *t_us = (uint64_t)llround(g.cur.t_s * 1e6);
            return true;
        }
        struct pollfd pf[3] = {{g.sfd, POLLIN, 0}, {g.rx_fd >= 0 ? g.rx_fd : g.lcm_fd, POLLIN, 0},
                               {g.tfd, POLLIN, 0}};
        int npf = g.tfd >= 0 ? 3 : 2;
        int r = poll(pf, (nfds_t)npf, 100);
        if (r == 0 && (g.mode == MODE_LOCKSTEP || (g.align_us > 0.0 && !g.aligned)))
            /* idle heartbeat: a rig starting later sees the controller is up */
            publish_status(&g_app.ctl, &g_app.out, &g_app.stats);
        if (r < 0 && errno != EINTR) {
            fprintf(stderr, "satmd-ctrl: error: poll: %s\n", strerror(errno));
            g.ended = true;
            break;
        }
        if (r > 0 && (pf[0].revents & POLLIN)) {
            g.signal = stop_signals_read(g.sfd);
            g.ended = true;
            break;
        }
        if (r > 0 && (pf[1].revents & POLLIN)) {
            if (g.rx_fd >= 0)
                direct_rx_drain();
            else
                lcm_handle(g.lcm);
        }
        if (g.duration_s > 0.0 && rt_mono_us() - g.t_start_us > g.duration_s * 1e6) {
            g.ended = true;
            break;
        }
        if (r > 0 && npf == 3 && (pf[2].revents & POLLIN)) {
            uint64_t expirations = 0;
            if (read(g.tfd, &expirations, sizeof expirations) == (ssize_t)sizeof expirations) {
                double now = rt_mono_us();
                if (expirations > 1)
                    g.timer_missed += (int64_t)(expirations - 1);
                /* serve what is already queued so the step sees the newest frame */
                while (lcm_handle_timeout(g.lcm, 0) > 0) {
                }
                g.cur_valid = g.fifo_n > 0;
                if (g.cur_valid) {
                    g.cur = g.fifo[0];
                    g.fifo_n = 0;
                    if ((g.cur.flags & SATMD_SENSOR_FRAME_FLAG_LAST) && g.exit_on_last)
                        g.stop_after_tick = true;
                }
                *t_us = (uint64_t)llround(now);
                return true;
            }
        }
    }
    return false;
}

void port_read_sample(ctl_in_t *in)
{
    if (can_port_active()) {
        can_port_read_sample(in);
        return;
    }
    memset(in, 0, sizeof *in);
    if (!g.cur_valid) {
        in->valid = false;
        in->seq = (uint32_t)g.last_used_seq;
        return;
    }
    const satmd_sensor_frame *f = &g.cur;
    in->valid = true;
    in->seq = (uint32_t)f->seq;
    in->accel_primary_mps2 = f->accel_primary_mps2;
    in->accel_aux_mps2 = f->accel_aux_mps2;
    in->lvdt_rel_m = f->lvdt_rel_m;
    in->disp_m = f->disp_m;
    in->vel_mps = f->vel_mps;
    in->relvel_mps = f->relvel_mps;
    g.last_used_seq = f->seq;
}

bool port_poll_param(ctl_param_t *id, float *value)
{
    if (can_port_active())
        return can_port_poll_param(id, value);
    if (g.pq_n == 0)
        return false;
    *id = g.pq[g.pq_head].id;
    *value = g.pq[g.pq_head].value;
    g.pq_head = (g.pq_head + 1u) % PARAM_QUEUE;
    g.pq_n--;
    return true;
}

void port_param_result(ctl_param_t id, float value, ctl_status_t status)
{
    if (can_port_active()) {
        can_port_param_result(id, value, status);
        return;
    }
    const ctl_param_info_t *pi = ctl_param_info(id);
    const char *name = pi ? pi->name : "?";
    if (status == CTL_OK) {
        g.params_accepted++;
        if (!g.quiet)
            fprintf(stderr, "satmd-ctrl: param %s=%g accepted (applied at the next step)\n",
                    name, (double)value);
        return;
    }
    char why[120];
    if (pi != NULL && !isfinite(value))
        snprintf(why, sizeof why, "not a finite number; allowed %g .. %g %s", (double)pi->min,
                 (double)pi->max, pi->unit);
    else if (pi != NULL)
        snprintf(why, sizeof why, "outside %g .. %g %s", (double)pi->min, (double)pi->max,
                 pi->unit);
    else
        snprintf(why, sizeof why, "unknown parameter id %d", (int)id);
    param_reject(name, value, why);
}

void port_write_command(const ctl_out_t *out)
{
    if (can_port_active()) {
        can_port_write_command(out);
        return;
    }
    satmd_damper_cmd c;
    c.utime = rt_wall_utime();
    c.seq = g.cur_valid ? g.cur.seq : -1;
    c.frame_utime = g.cur_valid ? g.cur.utime : 0;
    c.step = (int64_t)g_app.stats.ticks;
    c.cmd_V = out->cmd_V;
    c.mode = (int8_t)g.mode;
    c.flags = (int32_t)out->flags;
    satmd_damper_cmd_publish(g.lcm, CH_CMD, &c);
}

static void publish_status(const ctl_t *ctl, const ctl_out_t *out, const ctl_loop_stats_t *st)
{
    const ctl_config_t *c = &ctl->cfg;
    const ctl_counters_t *k = &ctl->counters;
    satmd_ctrl_status m;
    memset(&m, 0, sizeof m);
    m.utime = rt_wall_utime();
    m.step = (int64_t)st->ticks;
    m.last_seq = g.last_used_seq;
    m.mode = (int8_t)g.mode;
    m.law = (int8_t)c->law;
    m.w_per_s = c->w_per_s;
    m.cmd_on_V = c->cmd_on_V;
    m.cmd_off_V = c->cmd_off_V;
    m.cmd_passive_V = c->cmd_passive_V;
    m.cmd_failsafe_V = c->cmd_failsafe_V;
    m.rate_hz = c->rate_hz;
    m.disp_est_m = out->disp_est_m;
    m.vel_est_mps = out->vel_est_mps;
    m.relvel_est_mps = out->relvel_est_mps;
    m.s = out->s;
    m.on = (out->flags & CTL_F_ON) ? 1 : 0;
    m.cmd_V = out->cmd_V;
    m.flags = (int32_t)out->flags;
    m.exec_us = (float)st->exec_us;
    m.exec_max_us = (float)st->exec_max_us;
    m.period_us = (float)st->period_us;
    m.period_mean_us = (float)loop_stats_window(&g.hist);
    m.jitter_max_us = (float)st->jitter_max_us;
    m.jitter_p99_us = (float)loop_stats_jitter_q(&g.hist, 0.99);
    m.overruns = (int64_t)st->overruns + g.timer_missed;
    m.rt_note = g.rt_note;
    m.frames_received = g.frames_received;
    m.frames_rejected_decode = g.frames_rejected_decode;
    m.frames_rejected_nan = k->rejected_nan;
    m.frames_rejected_range = k->rejected_range;
    m.frames_out_of_order = g.frames_out_of_order;
    m.frames_skipped = g.frames_skipped;
    m.frames_lost = g.frames_lost;
    m.steps_missing = k->missing;
    m.steps_failsafe = k->failsafe_steps;
    m.switches = k->switches;
    m.params_accepted = g.params_accepted;
    m.params_rejected = g.params_rejected;
    m.last_request_id = g.last_request_id;
    m.last_reject = g.last_reject;
    satmd_ctrl_status_publish(g.lcm, CH_STATUS, &m);
}

void port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out, const ctl_loop_stats_t *st)
{
    if (can_port_active()) {
        can_port_publish_telemetry(ctl, out, st);
        return;
    }
    if (st->ticks >= 2 && st->ticks != g.ticks_seen)
        loop_stats_period(&g.hist, (double)st->period_us);
    g.ticks_seen = st->ticks;
    if (g.status_every && st->ticks % g.status_every == 0)
        publish_status(ctl, out, st);
}

void port_watchdog_kick(void)
{
    /* A Linux process has no hardware watchdog; the rig's command timeout
     * (lockstep) and fail-safe voltage cover a dead controller. */
}

uint64_t port_time_us(void)
{
    if (can_port_active())
        return can_port_time_us();
    double now = rt_mono_us();
    if (g.mode == MODE_LOCKSTEP && g.cur_valid)
        /* same time base as the ticks: the frame's rig time plus the time spent on it */
        return (uint64_t)llround(g.cur.t_s * 1e6 + (now - g.cur_arrival_us));
    return (uint64_t)llround(now);
}

/* ---- real-time set-up ----------------------------------------------------------- */
static void try_realtime(void)
{
    rt_try_realtime(!(g.rt == 0 || (g.rt < 0 && g.mode != MODE_FIXED)), g.prio, g.rt_note, sizeof g.rt_note);
}

/* ---- command line -------------------------------------------------------------- */
static void usage(FILE *f)
{
    fprintf(f,
            "usage: satmd-ctrl [options]\n"
            "  --mode fixed|lockstep   fixed: timerfd loop at --rate on the newest frame (default);\n"
            "                          lockstep: one step per received frame, answered at once\n"
            "  --rate HZ               loop rate (= --set rate_hz=HZ), default 500\n"
            "  --law NAME              passive|dbg|vbg|davbg (= --set law=NAME)\n"
            "  --w W                   DaVBG weight 1/s (= --set w_per_s=W)\n"
            "  --set KEY=VALUE         any ctl_config_t field; --print-config lists them\n"
            "  --print-config          print the resolved configuration as KEY=VALUE and exit\n"
            "  --lcm-url URL           LCM provider (default: $LCM_DEFAULT_URL or LCM's default)\n"
            "  --status-hz HZ          telemetry rate, 0 = only at exit (default 20)\n"
            "  --rt auto|on|off        SCHED_FIFO + mlockall (auto: fixed mode only; skipped\n"
            "                          when not permitted, noted in telemetry)\n"
            "  --prio N                SCHED_FIFO priority 1..99 (default 80)\n"
            "  --duration S            stop after S seconds of wall time (0 = until signalled)\n"
            "  --exit-on-last          stop after the frame flagged FLAG_LAST\n"
            "  --align-us US           fixed mode: start the timer US after the first frame, so\n"
            "                          each tick samples a fresh frame (the rig's clock is the ADC's)\n"
            "  --quiet                 no messages on stderr except errors\n"
            "  --can IFACE             SocketCAN transport on IFACE (e.g. vcan0) instead of LCM;\n"
            "                          frames of msgs/satmd.dbc (firmware/port/linux/can_port.h)\n");
}

static int bad(const char *msg)
{
    fprintf(stderr, "satmd-ctrl: error: %s\n", msg);
    return 2;
}

static int parse_double(const char *opt, const char *text, double lo, double hi, double *v)
{
    char *end = NULL;
    errno = 0;
    double d = strtod(text, &end);
    if (errno != 0 || end == text || *end != '\0' || !isfinite(d) || d < lo || d > hi) {
        fprintf(stderr, "satmd-ctrl: error: %s '%s': expected a number in %g .. %g\n", opt, text,
                lo, hi);
        return -1;
    }
    *v = d;
    return 0;
}

int main(int argc, char **argv)
{
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    g.mode = MODE_FIXED;
    g.url = getenv("LCM_DEFAULT_URL");
    g.status_hz = 20.0;
    g.rt = -1;
    g.prio = 80;
    g.last_rx_seq = -1;
    g.last_used_seq = -1;
    g.tfd = -1;
    g.rx_fd = -1;
    bool print_config = false;
    const char *can_iface = NULL; /* --can IFACE: SocketCAN instead of LCM */
    char err[768];

    enum { O_MODE = 1, O_RATE, O_LAW, O_W, O_SET, O_PRINT, O_URL, O_STATUS, O_RT, O_PRIO,
           O_DUR, O_LAST, O_QUIET, O_HELP, O_CAN, O_ALIGN };
    static const struct option opts[] = {
        {"mode", required_argument, 0, O_MODE},     {"rate", required_argument, 0, O_RATE},
        {"law", required_argument, 0, O_LAW},       {"w", required_argument, 0, O_W},
        {"set", required_argument, 0, O_SET},       {"print-config", no_argument, 0, O_PRINT},
        {"lcm-url", required_argument, 0, O_URL},   {"status-hz", required_argument, 0, O_STATUS},
        {"rt", required_argument, 0, O_RT},         {"prio", required_argument, 0, O_PRIO},
        {"duration", required_argument, 0, O_DUR},  {"exit-on-last", no_argument, 0, O_LAST},
        {"quiet", no_argument, 0, O_QUIET},         {"help", no_argument, 0, O_HELP},
        {"align-us", required_argument, 0, O_ALIGN},
        {"can", required_argument, 0, O_CAN},
        {0, 0, 0, 0}};
    int o;
    double d;
    char kv[160];
    while ((o = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (o) {
        case O_MODE:
            if (strcmp(optarg, "fixed") == 0)
                g.mode = MODE_FIXED;
            else if (strcmp(optarg, "lockstep") == 0)
                g.mode = MODE_LOCKSTEP;
            else {
                snprintf(err, sizeof err, "--mode '%s': allowed: fixed, lockstep", optarg);
                return bad(err);
            }
            break;
        case O_RATE:
        case O_LAW:
        case O_W:
        case O_SET:
            if (o == O_SET)
                snprintf(kv, sizeof kv, "%s", optarg);
            else
                snprintf(kv, sizeof kv, "%s=%s",
                         o == O_RATE ? "rate_hz" : o == O_LAW ? "law" : "w_per_s", optarg);
            if (ctrl_config_set(&cfg, kv, err, sizeof err) != 0)
                return bad(err);
            break;
        case O_PRINT:
            print_config = true;
            break;
        case O_URL:
            g.url = optarg;
            break;
        case O_STATUS:
            if (parse_double("--status-hz", optarg, 0.0, 10000.0, &g.status_hz))
                return 2;
            break;
        case O_RT:
            if (strcmp(optarg, "auto") == 0)
                g.rt = -1;
            else if (strcmp(optarg, "on") == 0)
                g.rt = 1;
            else if (strcmp(optarg, "off") == 0)
                g.rt = 0;
            else {
                snprintf(err, sizeof err, "--rt '%s': allowed: auto, on, off", optarg);
                return bad(err);
            }
            break;
        case O_PRIO:
            if (parse_double("--prio", optarg, 1.0, 99.0, &d))
                return 2;
            g.prio = (int)d;
            break;
        case O_DUR:
            if (parse_double("--duration", optarg, 0.0, 1e7, &g.duration_s))
                return 2;
            break;
        case O_LAST:
            g.exit_on_last = true;
            break;
        case O_ALIGN:
            if (parse_double("--align-us", optarg, 0.0, 1e6, &g.align_us))
                return 2;
            break;
        case O_QUIET:
            g.quiet = true;
            break;
        case O_HELP:
            usage(stdout);
            return 0;
        case O_CAN:
            can_iface = optarg;
            break;
        default:
            usage(stderr);
            return 2;
        }
    }
    if (optind < argc) {
        snprintf(err, sizeof err, "unexpected argument '%s' (see --help)", argv[optind]);
        return bad(err);
    }
    const char *field = NULL;
    if (ctl_config_check(&cfg, &field) != CTL_OK) {
        char what[256];
        ctrl_config_describe(&cfg, field, what, sizeof what);
        snprintf(err, sizeof err, "configuration rejected by the core: %s", what);
        return bad(err);
    }
    if (print_config) {
        ctrl_config_print(stdout, &cfg);
        return 0;
    }
    if (ctl_app_init(&g_app, &cfg) != CTL_OK)
        return bad("ctl_app_init failed on a checked configuration");
    g.rate_hz = cfg.rate_hz;
    g.status_every = g.status_hz > 0.0 ? (uint64_t)fmax(1.0, round(cfg.rate_hz / g.status_hz)) : 0;
    loop_stats_init(&g.hist, 1e6 / (double)cfg.rate_hz);
    if (can_iface != NULL) {
        can_port_opts_t co = {can_iface, g.mode == MODE_LOCKSTEP, g.status_hz, g.duration_s,
                              g.exit_on_last, g.quiet, g.rt, g.prio, 3, g.align_us};
        return can_port_run(&g_app, &cfg, &co);
    }

    /* signals through a signalfd, so the loop never misses one */
    g.sfd = stop_signals_open();
    if (g.sfd < 0) {
        fprintf(stderr, "satmd-ctrl: error: signalfd: %s\n", strerror(errno));
        return 1;
    }
    /* before lcm_create: LCM's receive thread inherits the scheduling policy */
    try_realtime();
    g.lcm = lcm_create(g.url);
    if (g.lcm == NULL) {
        fprintf(stderr, "satmd-ctrl: error: cannot create LCM on '%s'\n",
                g.url ? g.url : "(default)");
        return 1;
    }
    lcm_subscription_t *s_sub = NULL, *p_sub = NULL;
    if (g.mode == MODE_LOCKSTEP)
        g.rx_fd = udpm_direct_open(g.url, false);
    if (g.rx_fd < 0) {
        g.lcm_fd = lcm_get_fileno(g.lcm);
        s_sub = lcm_subscribe(g.lcm, CH_SENSOR, on_sensor, NULL);
        p_sub = lcm_subscribe(g.lcm, CH_PARAMS, on_params, NULL);
        lcm_subscription_set_queue_capacity(s_sub, 1000);
    }

    if (g.mode == MODE_FIXED) {
        /* with --align-us: armed by the first frame (on_sensor) */
        g.tfd = rt_timer_open((double)cfg.rate_hz, !(g.align_us > 0.0));
        if (g.tfd < 0) {
            fprintf(stderr, "satmd-ctrl: error: timerfd: %s\n", strerror(errno));
            return 1;
        }
    }
    if (!g.quiet)
        fprintf(stderr, "satmd-ctrl: %s mode, %g Hz, law %s, w %g 1/s; %s; LCM %s\n",
                g.mode == MODE_FIXED ? "fixed-rate" : "lockstep", (double)cfg.rate_hz,
                ctrl_law_name(cfg.law), (double)cfg.w_per_s, g.rt_note,
                g.url ? g.url : "(default)");
    if (!g.quiet && g.rx_fd >= 0)
        fprintf(stderr, "satmd-ctrl: lockstep frames read from the udpm socket directly "
                        "(SATMD_LCM_DIRECT=0: through liblcm's receive thread)\n");

    g.t_start_us = rt_mono_us();
    /* hello: the rig waits for a first status before it sends frame 0 */
    publish_status(&g_app.ctl, &g_app.out, &g_app.stats);
    (void)ctl_app_run(&g_app);

    g.cur_valid = false;
    publish_status(&g_app.ctl, &g_app.out, &g_app.stats);
    const ctl_counters_t *k = &g_app.ctl.counters;
    const ctl_loop_stats_t *st = &g_app.stats;
    if (!g.quiet && g.rx_fd >= 0)
        fprintf(stderr, "satmd-ctrl: udpm socket: %" PRId64 " datagrams of other channels skipped, %" PRId64
                        " not LCM short messages\n", g.rx_foreign, g.rx_bad);
    if (!g.quiet)
        fprintf(stderr,
                "satmd-ctrl: stopped (%s): %" PRIu32 " steps; frames %" PRId64 " received, %" PRId64
                " undecodable, %" PRIu32 " NaN, %" PRIu32 " out of range, %" PRId64
                " out of order, %" PRId64 " skipped, %" PRId64 " lost; %" PRIu32
                " steps without a frame; params %" PRId64 " accepted, %" PRId64
                " rejected; overruns %" PRId64 "; jitter p99 %.0f us, max %" PRIu32 " us\n",
                g.signal == SIGINT ? "SIGINT" : g.signal == SIGTERM ? "SIGTERM"
                : g.stop_after_tick ? "last frame" : "duration",
                st->ticks, g.frames_received, g.frames_rejected_decode, k->rejected_nan,
                k->rejected_range, g.frames_out_of_order, g.frames_skipped, g.frames_lost,
                k->missing, g.params_accepted, g.params_rejected,
                (int64_t)st->overruns + g.timer_missed, loop_stats_jitter_q(&g.hist, 0.99),
                st->jitter_max_us);
    if (s_sub != NULL)
        lcm_unsubscribe(g.lcm, s_sub);
    if (p_sub != NULL)
        lcm_unsubscribe(g.lcm, p_sub);
    if (g.rx_fd >= 0)
        close(g.rx_fd);
    lcm_destroy(g.lcm);
    if (g.tfd >= 0)
        close(g.tfd);
    close(g.sfd);
    return 0;
}
