/*
 * satmd-ctrl over LCM (the default transport): the driver for port.h on LCM
 * messages; the frames and parameter requests wait in the application's FIFO
 * and queue (satmd/ctl_app.h).
 *
 *   rig --SATMD_SENSOR (sensor_frame)--> satmd-ctrl --SATMD_CMD (damper_cmd)--> rig
 *   operator --SATMD_PARAMS (ctrl_params)--> satmd-ctrl --SATMD_STATUS (ctrl_status)--> spy/log
 *   operator --SATMD_CONFIG (ctrl_config_req)--> satmd-ctrl --SATMD_CONFIG_ACK (ctrl_config_ack)
 *                                                satmd-ctrl --SATMD_PARAM_CHANGE (ctrl_param_change)
 *
 * Modes and signals: satmd_ctrl.c. Writes (SATMD_PARAMS, and every
 * SATMD_CONFIG request but a read) are taken only from the sender id of
 * --allow-writes (off by default). Parameters from SATMD_PARAMS are range
 * checked and applied at the next step (ctl_set_param); each field is
 * answered on SATMD_CONFIG_ACK, counted and a refusal described in telemetry
 * (last_reject); every accepted change is announced on SATMD_PARAM_CHANGE.
 */
#define _GNU_SOURCE
#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "lcmtypes/satmd_ctrl_status.h"
#include "lcmtypes/satmd_damper_cmd.h"
#include "lcmtypes/satmd_sensor_frame.h"
#include "satmd/ctl.h"
#include "satmd/ctl_app.h"
#include "satmd/seq_window.h"
#include "satmd_io/loop_stats.h"
#include "satmd_io/rt_util.h"
#include "satmd_io/udpm_direct.h"

#include "ctrl_config.h"
#include "ctrl_frame.h"
#include "ctrl_lcm_params.h"
#include "ctrl_lcm_req.h"
#include "ctrl_loop.h"
#include "ctrl_opts.h"

#define CH_SENSOR "SATMD_SENSOR"
#define CH_CMD "SATMD_CMD"
#define CH_STATUS "SATMD_STATUS"
#define CH_PARAMS "SATMD_PARAMS"
#define CH_CONFIG "SATMD_CONFIG"

#define DRAIN_MAX 256      /* datagrams per receive call: the socket keeps the rest */

/* The transport's state. port.h is a singleton contract (one loop per
 * process), so this lives in one static object. */
typedef struct {
    const ctrl_opts_t *o;
    ctl_app_t *app;
    ctrl_loop_t loop;     /* signals, timer, duration */

    /* LCM */
    lcm_t *lcm;
    int lcm_fd;
    int rx_fd;            /* lockstep on udpm: our own receive socket (-1: liblcm's) */
    int64_t rx_foreign;   /* datagrams on it for channels this process does not take */
    int64_t rx_bad;       /* datagrams on it that are not LCM short messages */
    bool stop_after_tick; /* FLAG_LAST seen (with --exit-on-last) */

    /* sensor frames (waiting in the application's FIFO) */
    bool cur_valid;          /* the current tick has a frame */
    double cur_arrival_us;   /* lockstep: monotonic time of the tick's start */
    uint64_t tick_us;        /* lockstep: the tick's time, seq x the nominal period */
    uint64_t period_us;      /* nominal period, whole us */
    seqw_t seq;          /* received sequence: window, resync, counters */
    int64_t last_used_seq;

    lcm_reqq_t rq;           /* operator requests (SATMD_PARAMS, SATMD_CONFIG) in arrival order */
    double heartbeat_us;     /* last idle heartbeat (lockstep, or waiting to align) */
    double status_us;        /* when the last ctrl_status went out (monotonic) */
    bool commanded;          /* a damper_cmd went out */

    lcm_params_t params;     /* operator requests (SATMD_PARAMS) */
    ctrl_config_t config;    /* configuration requests (SATMD_CONFIG), the store, the guard */
    ctrl_notify_t nt;        /* answers (SATMD_CONFIG_ACK), changes (SATMD_PARAM_CHANGE) */

    /* counters kept by the port (the core counts its own in ctl.counters) */
    int64_t frames_received, frames_rejected_decode;

    loop_stats_t hist; /* jitter histogram for the p99 */
    int64_t session_id; /* this start's boot nonce, in every ctrl_status */
    uint64_t status_every;
    uint32_t ticks_seen;
} lcm_state_t;

static lcm_state_t g;

#define LCM_ONLINE_MSG satmd_ctrl_status
static const size_t k_status_at[CTL_P_COUNT] = {LCM_ONLINE_FIELDS(LCM_ONLINE_AT_)};
typedef char law_is_one_byte[sizeof(((satmd_ctrl_status *)NULL)->law) == 1u ? 1 : -1];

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
    if (!seqw_accept(&g.seq, f.seq))
        return; /* repeat, older, or a jump beyond the window: counted in g.seq */

    if (g.o->mode == CTRL_MODE_FIXED)
        ctrl_loop_align(&g.loop, "frames"); /* --align-us: the first tick align_us after this frame */
    /* up into the FIFO (fixed: the newest waits; lockstep: each in order) */
    ctl_app_sample_t *slot = ctl_app_push_sample(g.app);
    ctrl_frame_input(&f, &slot->in);
    slot->seq = f.seq;
    slot->stamp = (uint64_t)f.utime;
    slot->last = (f.flags & SATMD_SENSOR_FRAME_FLAG_LAST) != 0;
}

/* frames superseded or dropped before a step used them */
static int64_t frames_skipped(void)
{
    return (int64_t)g.app->stats.samples_superseded + (int64_t)g.app->stats.samples_overflow;
}

/* an operator request (SATMD_PARAMS or SATMD_CONFIG) into the queue */
static void on_request(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)user;
    const int kind = strcmp(channel, CH_PARAMS) == 0 ? REQ_PARAMS : REQ_CONFIG;
    lcm_reqq_push(&g.rq, kind, rbuf->data, rbuf->data_size);
}

/* ---- lockstep receive on udpm without liblcm's receive thread (udpm_direct.h) ----
 * The loop reads the group's socket itself and skips other channels in place: in
 * lockstep that removed 4 of the 6 context switches of a frame's round trip. Only
 * short (unfragmented) messages are taken: sensor_frame and ctrl_params always are.
 * Every datagram queued on the socket goes to the handler liblcm would call. */
static void direct_rx_drain(void)
{
    static uint8_t buf[65536];
    for (int i = 0; i < DRAIN_MAX; ++i) {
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
        else if (strcmp(ch, CH_PARAMS) == 0 || strcmp(ch, CH_CONFIG) == 0)
            on_request(&rb, ch, NULL);
        else
            g.rx_foreign++;
    }
}

/* Serve queued requests, oldest first, within the budget (REQ_PER_STEP per
 * nominal period of wall time). Between steps only: a parameter is queued
 * for the next step (ctl_set_param there); a configuration request is served
 * at once on the controller itself, after the parameters queued before it
 * (so that both apply in the order they came). */
static void req_serve(void)
{
    lcm_reqq_refill(&g.rq);
    /* a SAVE on the writer thread: answered once written; the requests after it wait */
    (void)ctrl_config_poll(&g.config, &g.app->ctl, &g.nt, 0.0);
    const lcm_req_t *r;
    while (!ctrl_config_saving(&g.config) && (r = lcm_reqq_next(&g.rq)) != NULL) {
        if (r->kind == REQ_PARAMS) {
            lcm_params_take(&g.params, r->data, r->size);
        } else {
            (void)ctl_app_take_params(g.app, UINT32_MAX); /* the ones before it first */
            ctrl_config_take(&g.config, &g.app->ctl, &g.nt, r->data, r->size);
        }
    }
    lcm_reqq_defer(&g.rq); /* the ones left wait for a later step: each counted once */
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
    m.mode = (int8_t)g.o->mode;
    for (ctl_param_entry_t e = {0u, NULL, 0.0f}; ctl_params_visit(c, NULL, &e); e.index++)
        if (e.d->online) /* the online parameters as applied now */
            lcm_online_put(&m, k_status_at, e.d, e.value);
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
    m.overruns = (int64_t)st->overruns + (int64_t)g.loop.timer_missed;
    m.rt_note = g.loop.rt_note;
    m.frames_received = g.frames_received;
    /* datagrams on the group that are not LCM count as frames that failed to decode */
    m.frames_rejected_decode = g.frames_rejected_decode + g.rx_bad;
    m.frames_rejected_nan = k->rejected_nan;
    m.frames_rejected_range = k->rejected_range;
    m.frames_rejected_stuck = k->rejected_stuck;
    m.frames_out_of_order = g.seq.out_of_order + g.seq.jumps_refused; /* all ignored */
    m.frames_skipped = frames_skipped();
    m.frames_lost = g.seq.lost;
    m.failsafe_latched = ctl->latched;
    m.rearms = (int64_t)ctl->rearms;
    m.frames_seq_refused = g.seq.jumps_refused;
    m.seq_resyncs = g.seq.resyncs;
    m.seq_restarts = g.seq.restarts;
    m.datagrams_not_lcm = g.rx_bad;
    m.steps_missing = k->missing;
    m.steps_failsafe = k->failsafe_steps;
    m.switches = k->switches;
    m.params_accepted = g.app->params.accepted;
    m.params_rejected = g.app->params.rejected;
    m.params_superseded = g.app->params.superseded;
    m.writes_denied = (int64_t)g.config.srv.auth.denied_disabled + g.config.srv.auth.denied_sender;
    m.writer_id = (int8_t)g.config.srv.auth.writer;
    m.param_changes = g.nt.changes;
    m.requests_deferred = g.rq.deferred;
    m.requests_dropped = g.rq.dropped;
    m.requests_limited = g.rq.limited;
    m.log_dropped = (int64_t)ctrl_log_dropped();
    m.last_request_id = g.params.last_request_id;
    m.auto_f_hz = ctl->laws.autos.f_hz;
    m.auto_w_per_s = ctl->laws.autos.w;
    m.last_reject = g.params.last_reject;
    m.session_id = g.session_id;
    satmd_ctrl_status_publish(g.lcm, CH_STATUS, &m);
    g.status_us = rt_mono_us();
}

/* ---- port.h over LCM ---------------------------------------------------------- */

/* serve queued LCM messages (our socket or liblcm's) */
static void serve(void)
{
    if (g.rx_fd >= 0)
        direct_rx_drain();
    else
        lcm_handle(g.lcm);
}

/* Wait for the timer (fixed) or the next frame (lockstep), serving LCM and
 * signals meanwhile. */
static bool wait_tick(uint64_t *t_us)
{
    if (g.stop_after_tick)
        g.loop.ended = true;
    req_serve(); /* right after a step: the requests of the budget */
    while (!g.loop.ended) {
        const ctl_app_sample_t *next = ctl_app_next_sample(g.app);
        if (g.o->mode == CTRL_MODE_LOCKSTEP && next != NULL) {
            g.cur_valid = true;
            g.cur_arrival_us = rt_mono_us();
            if (next->last && g.o->exit_on_last)
                g.stop_after_tick = true;
            /* the rig owns time: the tick is the frame's sample instant, seq x the
             * period (never the wire's t_s: a hostile or corrupt value would set the
             * period and the jitter the core sees; seq passed the sequence check) */
            g.tick_us = (uint64_t)next->seq * g.period_us;
            *t_us = g.tick_us;
            return true;
        }
        /* requests waiting for budget or a SAVE to answer: wake within a period */
        g.loop.wait_ms = g.rq.n > 0 || ctrl_config_saving(&g.config)
                             ? (int)(g.period_us / 1000u) + 1 : 0;
        int ev = ctrl_loop_wait(&g.loop, g.rx_fd >= 0 ? g.rx_fd : g.lcm_fd);
        if (ev < 0)
            break;
        /* nothing for 100 ms; or, before the first frame, 100 ms of anything else (a
         * flood of requests never lets the wait go idle, and the rig waits for this
         * status before it sends frame 0) */
        const double now_us = rt_mono_us();
        const bool beat = (ev & CTRL_EV_IDLE) ||
                          (g.frames_received == 0 && now_us - g.heartbeat_us >= 100e3);
        if (beat && (g.o->mode == CTRL_MODE_LOCKSTEP || ctrl_loop_align_pending(&g.loop))) {
            g.heartbeat_us = now_us;
            /* no step is coming: requests are taken (and answered) now, between
             * steps as always, instead of waiting for the rig's next frame */
            (void)ctl_app_take_params(g.app, UINT32_MAX);
            /* idle heartbeat: a rig starting later sees the controller is up */
            publish_status(&g.app->ctl, &g.app->out, &g.app->stats);
        }
        if (ev & CTRL_EV_IO)
            serve();
        if (ev & (CTRL_EV_IO | CTRL_EV_SOON))
            req_serve(); /* before the step they came before, within the budget */
        if (ev & CTRL_EV_TIMER) {
            double now = rt_mono_us();
            /* serve what is already queued so the step sees the newest frame */
            if (g.rx_fd >= 0)
                direct_rx_drain();
            else
                for (int i = 0; i < DRAIN_MAX && lcm_handle_timeout(g.lcm, 0) > 0; ++i) {
                }
            const ctl_app_sample_t *newest = ctl_app_next_sample(g.app);
            g.cur_valid = newest != NULL;
            if (g.cur_valid && newest->last && g.o->exit_on_last)
                g.stop_after_tick = true;
            *t_us = (uint64_t)llround(now);
            return true;
        }
    }
    return false;
}

static void param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    lcm_params_result(&g.params, req, old, status);
}

/* A rig follows the session whose statuses it has heard; a command from a sender it
 * has not heard announce itself is dropped. So the first command goes out right after a
 * status, and so does one after STATUS_GAP_US without a status: traffic on the socket
 * (a stray sender's statuses, requests) keeps the idle heartbeat from firing, and a
 * rig that heard another sender first would otherwise never learn this one. */
#define STATUS_GAP_US 500e3

static void write_command(const ctl_out_t *out, const ctl_app_sample_t *smp)
{
    if (smp != NULL)
        g.last_used_seq = smp->seq;
    if (!g.commanded || rt_mono_us() - g.status_us >= STATUS_GAP_US)
        publish_status(&g.app->ctl, &g.app->out, &g.app->stats);
    g.commanded = true;
    satmd_damper_cmd c;
    c.utime = rt_wall_utime();
    c.seq = smp != NULL ? smp->seq : -1;
    c.frame_utime = smp != NULL ? (int64_t)smp->stamp : 0;
    c.step = (int64_t)g.app->stats.ticks;
    c.cmd_V = out->cmd_V;
    c.mode = (int8_t)g.o->mode;
    c.flags = (int32_t)out->flags;
    satmd_damper_cmd_publish(g.lcm, CH_CMD, &c);
}

static void publish_telemetry(const ctl_t *ctl, const ctl_out_t *out, const ctl_loop_stats_t *st)
{
    if (st->ticks >= 2 && st->ticks != g.ticks_seen)
        loop_stats_period(&g.hist, (double)st->period_us);
    g.ticks_seen = st->ticks;
    if (g.status_every && st->ticks % g.status_every == 0)
        publish_status(ctl, out, st);
}

static uint64_t time_us(void)
{
    double now = rt_mono_us();
    if (g.o->mode == CTRL_MODE_LOCKSTEP && g.cur_valid)
        /* same time base as the ticks: the frame's sample instant plus the time spent on it */
        return g.tick_us + (uint64_t)llround(now > g.cur_arrival_us ? now - g.cur_arrival_us : 0.0);
    return (uint64_t)llround(now);
}

/* ---- run ------------------------------------------------------------------------ */
static void report(void)
{
    const ctl_counters_t *k = &g.app->ctl.counters;
    const ctl_loop_stats_t *st = &g.app->stats;
    if (!g.o->quiet && g.rx_fd >= 0)
        fprintf(stderr, "satmd-ctrl: udpm socket: %" PRId64 " datagrams of other channels skipped, %" PRId64
                        " not LCM short messages\n", g.rx_foreign, g.rx_bad);
    if (!g.o->quiet)
        fprintf(stderr,
                "satmd-ctrl: stopped (%s): %" PRIu32 " steps; frames %" PRId64 " received, %" PRId64
                " undecodable, %" PRIu32 " NaN, %" PRIu32 " out of range, %" PRIu32
                " stuck, %" PRId64 " out of order, %" PRId64 " seq jumps refused, %" PRId64 " resyncs, %" PRId64
                " restarts, %" PRId64 " skipped, %" PRId64 " lost; %" PRIu32
                " steps without a frame; params %" PRId64 " accepted, %" PRId64
                " rejected (%" PRIu32 " writes refused), %" PRId64 " superseded; requests %" PRId64
                " served, %" PRId64 " deferred, %" PRId64 " dropped (queue full), %" PRId64
                " over their sender's rate; %" PRIu64 " diagnostic lines dropped; overruns %" PRId64 "; jitter p99 %.0f us, max %" PRIu32 " us\n",
                ctrl_loop_stop_reason(&g.loop, g.stop_after_tick, "last frame"),
                st->ticks, g.frames_received, g.frames_rejected_decode, k->rejected_nan,
                k->rejected_range, k->rejected_stuck, g.seq.out_of_order, g.seq.jumps_refused,
                g.seq.resyncs,
                g.seq.restarts, frames_skipped(), g.seq.lost,
                k->missing, (int64_t)g.app->params.accepted, (int64_t)g.app->params.rejected,
                g.config.srv.auth.denied_disabled + g.config.srv.auth.denied_sender,
                (int64_t)g.app->params.superseded, g.rq.served, g.rq.deferred, g.rq.dropped,
                g.rq.limited, ctrl_log_dropped(),
                (int64_t)st->overruns + (int64_t)g.loop.timer_missed,
                loop_stats_jitter_q(&g.hist, 0.99), st->jitter_max_us);
}

static int run(ctl_app_t *app, const ctrl_opts_t *o)
{
    const ctl_config_t *cfg = &o->cfg; /* as checked by main */
    memset(&g, 0, sizeof g);
    g.o = o;
    g.app = app;
    g.rx_fd = -1;
    ctl_app_keep_newest(app, o->mode == CTRL_MODE_FIXED);
    seqw_init(&g.seq, SEQW_WINDOW, SEQW_RESYNC_AFTER);
    g.last_used_seq = -1;
    g.session_id = rt_boot_nonce();
    g.status_every = ctrl_loop_status_every(o, cfg->rate_hz);
    g.period_us = (uint64_t)llround(1e6 / (double)cfg->rate_hz);
    if (g.period_us == 0)
        g.period_us = 1;
    lcm_reqq_init(&g.rq, &g.config.srv.auth, (double)g.period_us);
    ctrl_notify_init(&g.nt, NULL, &app->stats.ticks);
    ctrl_config_init(&g.config, o, &app->ctl.cfg);
    g.config.async = true; /* a SAVE's write off the loop (ctrl_cfgfile.h) */
    lcm_params_init(&g.params, &app->params, &g.config.srv.auth, &g.nt, &app->ctl, o->quiet);
    loop_stats_init(&g.hist, 1e6 / (double)cfg->rate_hz);
    /* signals, and real-time scheduling before lcm_create: LCM's receive
     * thread inherits the policy */
    if (ctrl_loop_open(&g.loop, o, (double)cfg->rate_hz) != 0)
        return 1;
    char late[400];
    snprintf(late, sizeof late, "satmd-ctrl: error: LCM on '%s' still not set up after "
             "--duration %g s: stopped", o->lcm_url ? o->lcm_url : "(default)", o->duration_s);
    rt_startup_deadline(o->duration_s, late); /* liblcm may block: --duration holds anyway */
    g.lcm = lcm_create(o->lcm_url);
    rt_startup_deadline(0.0, "");
    if (g.lcm == NULL) {
        fprintf(stderr, "satmd-ctrl: error: cannot create LCM on '%s'\n",
                o->lcm_url ? o->lcm_url : "(default)");
        return 1;
    }
    g.nt.lc = g.lcm;
    lcm_subscription_t *sub[3] = {NULL, NULL, NULL};
    /* both modes: what is not LCM is counted (liblcm drops it unseen) */
    g.rx_fd = udpm_direct_open(o->lcm_url, false);
    if (g.rx_fd < 0) {
        g.lcm_fd = lcm_get_fileno(g.lcm);
        sub[0] = lcm_subscribe(g.lcm, CH_SENSOR, on_sensor, NULL);
        sub[1] = lcm_subscribe(g.lcm, CH_PARAMS, on_request, NULL);
        sub[2] = lcm_subscribe(g.lcm, CH_CONFIG, on_request, NULL);
        lcm_subscription_set_queue_capacity(sub[0], 1000);
    }
    char where[300];
    snprintf(where, sizeof where, "LCM %s", o->lcm_url ? o->lcm_url : "(default)");
    ctrl_loop_banner(&g.loop, cfg, where);
    if (!o->quiet && g.rx_fd >= 0)
        fprintf(stderr, "satmd-ctrl: frames read from the udpm socket directly "
                        "(SATMD_LCM_DIRECT=0: through liblcm's receive thread)\n");

    ctrl_loop_start(&g.loop);
    /* hello: the rig waits for a first status before it sends frame 0 */
    publish_status(&app->ctl, &app->out, &app->stats);
    (void)ctl_app_run(app);

    g.cur_valid = false;
    /* a SAVE still being written: its answer, before the last status */
    if (!ctrl_config_poll(&g.config, &app->ctl, &g.nt, 10.0))
        fprintf(stderr, "satmd-ctrl: error: config save: the store's write did not end "
                        "within 10 s; unanswered\n");
    publish_status(&app->ctl, &app->out, &app->stats);
    ctrl_log_flush_end(200); /* outside the loop: the lines still queued */
    report();
    for (int i = 0; i < 3; ++i)
        if (sub[i] != NULL)
            lcm_unsubscribe(g.lcm, sub[i]);
    if (g.rx_fd >= 0)
        close(g.rx_fd);
    lcm_destroy(g.lcm);
    ctrl_loop_close(&g.loop);
    return 0;
}

const ctrl_transport_t ctrl_lcm_transport = {
    "lcm", run,
    {wait_tick, param_result, write_command, publish_telemetry, time_us}};
