/*
 * satmd-ctrl over SocketCAN (--can IFACE): the driver for port.h on a raw
 * CAN socket instead of LCM. The bus logic is the CAN node (satmd/can_node.h),
 * the samples and parameter requests wait in the application's FIFO and queue
 * (satmd/ctl_app.h); this file is
 * the socket, the timing and the budget of OP_CONFIG requests.
 *
 * Frames (msgs/satmd.dbc, codec in firmware/wire/):
 *   in   RIG_ACCEL, RIG_LVDT, RIG_EXC, RIG_SYNC (one sample), RIG_TIME, OP_PARAM,
 *        OP_CONFIG
 *   out  CTRL_CMD (every step), CTRL_STATUS + CTRL_COUNTERS (status_hz), CTRL_PARAM_ACK,
 *        CTRL_CONFIG_ACK, CTRL_PARAM_CHANGE
 * OP_CONFIG is served as it arrives, between steps, within a budget of
 * CONFIG_PER_STEP per period (at least per the rig's period in lockstep), by the same configuration
 * server and file store as over LCM (ctrl_cfgfile.c: --config-file); writes
 * only from the sender of --allow-writes ID (default: off), OP_PARAM alike.
 * At a fixed rate a SAVE's write runs on the store's writer thread, as over
 * LCM (ctrl_cfgfile.h: an fsync on a busy disk outlasted the rig's 100 ms
 * controller-loss limit): the loop steps on, the SAVE is answered once the
 * write ended and the OP_CONFIGs after it wait until then (OP_PARAMs, applied
 * at the steps, do not: what the SAVE stores was taken when it was served). In lockstep the
 * write stays on the loop: the rig waits for the answer anyway, and the
 * answers keep the order a board sends them in (the HIL replays compare bytes).
 * Kernel filters pass the 0x1xx (rig) and 0x3xx (operator) blocks; within
 * them the codec rejects and counts unknown identifiers, wrong DLC, CRC
 * failures and stale / jumping alive counters.
 *
 * Modes as over LCM:
 *   fixed     timerfd at the loop rate; each step uses the newest complete
 *             sample received since the previous one (none: the core holds
 *             its output and counts a missing sample);
 *   lockstep  one step per RIG_SYNC, answered at once with its seq; the tick
 *             time is seq / rate, so the run is deterministic.
 * Bus-off: an error frame of class CAN_ERR_BUSOFF (the driver's bus-off event)
 * holds the damper at the fail-safe level, every step flagged fail-safe and
 * counted (bus_off, bus_off_steps), until an error frame of class
 * CAN_ERR_RESTARTED says the controller is back on the bus. Samples whose seq
 * the node's sequence window refuses are not stepped on (seq_* counters).
 * At the end one JSON line {"can": {...}} with every counter goes to stdout.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <linux/can/error.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "satmd/can_codec.h"
#include "satmd/can_node.h"
#include "satmd/ctl.h"
#include "satmd/ctl_app.h"
#include "satmd/ctl_params.h"
#include "satmd_io/can_socket.h"
#include "satmd_io/loop_stats.h"
#include "satmd_io/rt_util.h"

#include "ctrl_cfgfile.h"
#include "ctrl_loop.h"
#include "ctrl_opts.h"


typedef struct {
    const ctrl_opts_t *o;
    bool lockstep;
    ctl_app_t *app;
    double period_us;

    ctrl_loop_t loop; /* signals, timer, duration */
    cansock_t sock;
    canode_t node;    /* frames, parameters, alive counters (satmd/can_node.h) */
    ctrl_config_t config; /* OP_CONFIG: the configuration server and its file store */
    bool stop_after_tick;

    double tick_mono_us;   /* lockstep: when the tick started */
    uint64_t tick_t_us;
    int64_t last_seq;      /* seq of the newest sample stepped on */
    double cfg_budget, cfg_budget_t_us; /* OP_CONFIG requests that may be served now */
    bool save_pending;                  /* a SAVE being written (fixed rate): ... */
    canode_config_req_t save_req;       /* ... its request, answered when written */
    uint64_t cfg_budget_tick_us;        /* lockstep: the tick time of the last refill */
    uint64_t status_every;
    bool bus_off;              /* between a bus-off and a restarted error frame */
    uint32_t bus_off_events;   /* bus-off error frames */
    uint64_t bus_off_steps;    /* steps held at the fail-safe level while bus-off */

    us_hist_t lat; /* RIG_SYNC receive -> command sent [us] */
} can_state_t;

static can_state_t s;

/* ---- receive ------------------------------------------------------------ */
/* a sample went into the FIFO (fixed mode: the newest one waits for the timer) */
static void sample_received(const canc_sample_t *smp, uint64_t rx_ns)
{
    canode_sample_slot(smp, rx_ns, ctl_app_push_sample(s.app));
    if (s.lockstep)
        return;
    if ((smp->sync_flags & CANC_SYNC_LAST) && s.o->exit_on_last)
        s.stop_after_tick = true;
    /* --align-us: the first tick align_us after the first complete sample */
    ctrl_loop_align(&s.loop, "samples");
}

/* bus-off and back: the damper at the fail-safe level in between (told even with --quiet) */
static void error_frame(uint32_t cls)
{
    const bool was = s.bus_off;
    if (cls & CAN_ERR_BUSOFF) {
        s.bus_off = true;
        s.bus_off_events++;
    }
    if (cls & CAN_ERR_RESTARTED)
        s.bus_off = false;
    if (s.bus_off != was)
        ctrl_log("satmd-ctrl: CAN %s on %s: %s", s.bus_off ? "bus-off" : "controller restarted",
                s.o->can_iface, s.bus_off ? "damper held at the fail-safe level until the bus is back"
                                          : "the law drives the damper again");
    else if (!s.o->quiet)
        ctrl_log("satmd-ctrl: CAN error frame on %s: %s", s.o->can_iface,
                cansock_err_class_name(cls));
}

/* an OP_PARAM the node refused for its sender (answered on the bus): told
 * through the diagnostics ring unless --quiet */
static void param_refused(const canc_frame_t *f)
{
    if (s.o->quiet)
        return;
    char why[160];
    const int sender = (int)(f->data[3] & 0x0Fu);
    ctrl_config_auth_reason(s.config.srv.auth.writer, sender, why, sizeof why);
    ctrl_log("satmd-ctrl: param (CAN sender %d token %u) id %u refused: %s", sender,
            (unsigned)(f->data[3] >> 4), (unsigned)f->data[2], why);
}

/* OP_CONFIG requests served per nominal period (the node's queue holds
 * CANODE_CONFIG_QUEUE_LEN; a frame finding it full is answered FULL and counted).
 * In fixed mode the budget grows with wall time. In lockstep the rig owns time: it
 * grows with the rig's periods (the samples' time seq / rate), not with the wall
 * time the loop takes; only a rig silent for CONFIG_SILENT_US of wall time (or not
 * started) lets wall time count again, so that a lockstep controller waiting for
 * its rig still answers its operator. A replay runs many periods per 2 ms of wall
 * time: a budget of wall time alone ran dry at one request per sample after ~19
 * requests (the rest queued, then FULL), how many depending on the machine's
 * speed. So in lockstep up to CONFIG_PER_STEP requests between two samples are
 * served at once, the next CANODE_CONFIG_QUEUE_LEN before the next sample's step,
 * whatever the machine's load: a replay's answers are the same on every run. */
#define CONFIG_PER_STEP 16.0 /* above the bursts the HIL replays send (7): those stay byte-identical to the boards */
#define CONFIG_SILENT_US 100000.0 /* lockstep: a rig this long without a sample is silent */

static void refill_config_budget(void)
{
    const double now = rt_mono_us();
    double dt = now - s.cfg_budget_t_us;
    if (s.lockstep) {
        const double rig_dt = s.tick_t_us > s.cfg_budget_tick_us
                                  ? (double)(s.tick_t_us - s.cfg_budget_tick_us) : 0.0;
        const double silent_from = s.tick_mono_us > 0.0 ? s.tick_mono_us + CONFIG_SILENT_US : 0.0;
        const double wall_dt = now - fmax(s.cfg_budget_t_us, silent_from);
        dt = fmax(rig_dt, wall_dt);
    }
    s.cfg_budget = fmin(CONFIG_PER_STEP, s.cfg_budget + dt * CONFIG_PER_STEP / s.period_us);
    s.cfg_budget_t_us = now;
    s.cfg_budget_tick_us = s.tick_t_us;
}

/* the OP_CONFIG requests received: served between steps within the budget,
 * answered with the change pairs and CTRL_CONFIG_ACK, told through ctrl_log */
ctl_cfg_result_t canode_port_config(const canode_config_req_t *q, float *value_out,
                                    const ctl_cfgsrv_t **srv)
{
    *srv = &s.config.srv;
    return ctrl_config_serve(&s.config, &s.app->ctl, q->sender, (ctl_cfg_op_t)q->op, q->index,
                             q->value, value_out);
}

/* the log line of a request answered with result r (--quiet: none; counted in
 * CTRL_COUNTERS) */
static void config_told(const canode_config_req_t *q, ctl_cfg_result_t r)
{
    if (s.o->quiet)
        return;
    char why[400], unknown[32], key[48] = "";
    const bool entry = q->op == (uint8_t)CTL_CFG_GET || q->op == (uint8_t)CTL_CFG_SET;
    snprintf(unknown, sizeof unknown, "index %u", (unsigned)q->index);
    if (entry && q->index < ctl_params_count())
        snprintf(key, sizeof key, " %s", ctl_params_table()[q->index].key);
    else if (entry)
        snprintf(key, sizeof key, " #%u", (unsigned)q->index);
    ctrl_config_reason(&s.config, r, q->op, q->value, unknown, why, sizeof why);
    ctrl_log("satmd-ctrl: config (CAN sender %u token %u) %s%s: %s%s%s",
            (unsigned)q->sender, (unsigned)q->token, ctrl_config_op_name(q->op), key,
            ctl_cfg_result_name(r), why[0] ? ": " : "", why);
}

/* the SAVE in flight answered once its write ended, waiting up to wait s for
 * it; true when none is left in flight */
static bool save_answered(double wait)
{
    ctl_cfg_result_t r;
    if (!s.save_pending)
        return true;
    if (!ctrl_config_save_done(&s.config, &r, wait))
        return false;
    s.save_pending = false;
    canode_config_done(&s.node, &s.save_req, r, NAN, &s.config.srv, &s.app->ctl);
    config_told(&s.save_req, r);
    return true;
}

static void serve_config(void)
{
    refill_config_budget();
    if (!save_answered(0.0))
        return; /* the requests after a SAVE wait for its answer: their order is kept */
    canode_config_req_t q;
    while (s.cfg_budget >= 1.0 && canode_take_config(&s.node, &s.app->ctl, &q)) {
        s.cfg_budget -= 1.0;
        float value = NAN;
        const ctl_cfgsrv_t *srv = NULL;
        const ctl_cfg_result_t r = canode_port_config(&q, &value, &srv);
        if (ctrl_config_saving(&s.config)) { /* on the writer thread: answered when written */
            s.save_req = q;
            s.save_pending = true;
            return;
        }
        canode_config_done(&s.node, &q, r, value, srv, &s.app->ctl);
        config_told(&q, r);
    }
}

/* at most this many frames per call: a flood of operator frames cannot hold
 * the loop in here (the rest wait in the socket for the next call) */
#define DRAIN_MAX 256u

static void drain(void)
{
    cansock_frame_t sf;
    uint64_t t_ns = 0;
    for (unsigned i = 0; i < DRAIN_MAX; ++i) {
        cansock_rx_kind_t k = cansock_recv(&s.sock, &sf, &t_ns);
        if (k == CANSOCK_NONE)
            return;
        if (k == CANSOCK_FAIL) {
            fprintf(stderr, "satmd-ctrl: error: CAN receive on %s: %s\n", s.o->can_iface,
                    strerror(errno));
            s.loop.ended = true;
            return;
        }
        if (k == CANSOCK_ERROR) {
            error_frame(s.sock.last_err_class);
            continue;
        }
        if (k == CANSOCK_OTHER) {
            canode_count_foreign(&s.node);
            continue;
        }
        canc_frame_t f = {sf.id, sf.dlc, {0}};
        memcpy(f.data, sf.data, sizeof f.data);
        const ctl_auth_t *guard = &s.config.srv.auth;
        const uint32_t denied = guard->denied_disabled + guard->denied_sender;
        canc_sample_t smp;
        const canode_rx_t r = canode_receive(&s.node, &f, &smp);
        if (r == CANODE_RX_SAMPLE) /* up into the application's FIFO */
            sample_received(&smp, t_ns);
        else if (r == CANODE_RX_CONFIG)
            serve_config();
        else if (r == CANODE_RX_PARAM && guard->denied_disabled + guard->denied_sender != denied)
            param_refused(&f);
    }
}

/* ---- send --------------------------------------------------------------- */
bool canode_port_send(const canc_frame_t *f)
{
    cansock_frame_t sf = {f->id, f->dlc, {0}};
    memcpy(sf.data, f->data, sizeof sf.data);
    return cansock_send(&s.sock, &sf) == 0; /* drops are counted by the socket */
}

static uint32_t sat32(uint64_t v) { return v > 0xFFFFFFFFull ? 0xFFFFFFFFu : (uint32_t)v; }

static canode_port_counters_t sock_counters(void)
{
    const ctl_cfgsrv_t *srv = &s.config.srv;
    canode_port_counters_t pc = {s.sock.rx_kernel_drops, sat32(s.sock.rx_error_frames),
                                 sat32(s.sock.tx_retries), sat32(s.sock.tx_dropped), 0, 0,
                                 s.bus_off_events, srv->requests, srv->refused, srv->saves,
                                 (uint32_t)s.config.boot_code, ctrl_config_fallbacks(&s.config),
                                 s.config.write_failures};
    return pc;
}

static void send_telemetry(const ctl_t *ctl, const ctl_out_t *out)
{
    const canode_port_counters_t pc = sock_counters();
    canode_send_status(&s.node, ctl, out);
    canode_send_counters(&s.node, ctl, &pc);
}

/* ---- port.h over CAN -------------------------------------------------------- */
/* the step about to run: held at the fail-safe level while bus-off (keeps a longer hold) */
static bool tick(void)
{
    if (s.bus_off) {
        if (s.app->ctl.settle_steps == 0u)
            ctl_hold_failsafe(&s.app->ctl, 1u);
        s.bus_off_steps++;
    }
    return true;
}

static bool wait_tick(uint64_t *t_us)
{
    if (s.stop_after_tick)
        s.loop.ended = true;
    while (!s.loop.ended) {
        drain();
        const ctl_app_sample_t *next = ctl_app_next_sample(s.app);
        if (s.lockstep && next != NULL) {
            if (next->last && s.o->exit_on_last)
                s.stop_after_tick = true;
            /* the rig owns time: the tick is the sample's time seq / rate */
            s.tick_t_us = (uint64_t)llround((double)next->seq * s.period_us);
            s.tick_mono_us = rt_mono_us();
            /* the requests queued before this sample, within the budget its
             * period added: before the step they came before (none waiting:
             * nothing changes) */
            serve_config();
            *t_us = s.tick_t_us;
            return tick();
        }
        if (s.loop.ended)
            break;
        serve_config(); /* queued ones, as the budget allows */
        /* requests waiting for budget or a SAVE's write: wake again within a period */
        s.loop.wait_ms = s.node.cfgq_n > 0 || s.save_pending ? (int)(s.period_us / 1000.0) + 1 : 0;
        int ev = ctrl_loop_wait(&s.loop, s.sock.fd);
        if (ev < 0)
            break;
        if ((ev & CTRL_EV_IDLE) && (s.lockstep || ctrl_loop_align_pending(&s.loop)))
            /* idle heartbeat: a rig starting later sees the controller is up */
            send_telemetry(&s.app->ctl, &s.app->out);
        if (ev & CTRL_EV_TIMER) {
            drain(); /* the step sees the newest sample */
            *t_us = (uint64_t)llround(rt_mono_us());
            return tick();
        }
    }
    return false;
}

static void param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    char line[200];
    canode_param_result(&s.node, req, old, status);
    /* the acknowledgement frame carries the outcome; refusals are also
     * told on stderr, even with --quiet */
    ctrl_param_report(req->id, req->value, status, s.o->quiet && status == CTL_OK, line,
                      sizeof line);
}

static void write_command(const ctl_out_t *out, const ctl_app_sample_t *smp)
{
    if (smp != NULL)
        s.last_seq = smp->seq;
    canode_send_cmd(&s.node, out, (uint32_t)(s.last_seq < 0 ? 0 : s.last_seq));
    if (smp != NULL && smp->stamp != 0) {
        uint64_t now = rt_real_ns();
        us_hist_add(&s.lat, now > smp->stamp ? (double)(now - smp->stamp) * 1e-3 : 0.0);
    }
}

static void publish_telemetry(const ctl_t *ctl, const ctl_out_t *out, const ctl_loop_stats_t *st)
{
    if (s.status_every && st->ticks % s.status_every == 0)
        send_telemetry(ctl, out);
}

static uint64_t time_us(void)
{
    double now = rt_mono_us();
    if (s.lockstep)
        return s.tick_t_us + (uint64_t)llround(now - s.tick_mono_us);
    return (uint64_t)llround(now);
}

/* ---- run ---------------------------------------------------------------------- */
static void report(const ctl_app_t *app)
{
    const canc_rx_counters_t *c = &s.node.rx.counters;
    const canode_port_counters_t pc = sock_counters();
    const ctl_counters_t *k = &app->ctl.counters;
    const ctl_loop_stats_t *st = &app->stats;
    const char *why = ctrl_loop_stop_reason(&s.loop, s.stop_after_tick, "last sample");
    const double p50 = us_hist_quantile(&s.lat, 0.5), p99 = us_hist_quantile(&s.lat, 0.99);
    if (!s.o->quiet)
        fprintf(stderr,
                "satmd-ctrl: stopped (%s): %" PRIu32 " steps; CAN frames %" PRIu32 " ok, rejected %" PRIu32
                " crc, %" PRIu32 " repeated, %" PRIu32 " sequence, %" PRIu32 " dlc, %" PRIu32
                " unknown id; %" PRIu32 " lost, %" PRIu32 " kernel drops, %" PRIu64
                " error frames; samples %" PRIu32 " complete, %" PRIu32 " incomplete; rx->cmd latency p50 %.0f us p99 %.0f us\n",
                why, st->ticks, c->rx_ok, c->rx_crc, c->rx_repeated, c->rx_sequence, c->rx_dlc,
                c->rx_unknown_id, c->rx_lost, s.sock.rx_kernel_drops, s.sock.rx_error_frames,
                s.node.srx.complete, s.node.srx.incomplete, p50, p99);
    printf("{\"can\": {\"iface\": \"%s\", \"mode\": \"%s\", \"stop\": \"%s\", \"ticks\": %" PRIu32,
           s.o->can_iface, s.lockstep ? "lockstep" : "fixed", why, st->ticks);
    for (unsigned i = 0; i < (unsigned)CANC_CNT_COUNT; ++i)
        printf(", \"%s\": %" PRIu32, canc_counter_name((canc_counter_idx_t)i),
               canode_counter_value(&s.node, &app->ctl, &pc, (canc_counter_idx_t)i));
    printf(", \"samples_complete\": %" PRIu32 ", \"samples_skipped\": %" PRIu64
           ", \"samples_overflow\": %" PRIu64 ", \"rx_ignored\": %" PRIu64 ", \"rx_other\": %" PRIu64
           ", \"tx_frames\": %" PRIu64 ", \"tx_errors\": %" PRIu64 ", \"timer_missed\": %" PRIu64
           ", \"overruns\": %" PRIu32 ", \"core_rejected_nan\": %" PRIu32
           ", \"core_rejected_range\": %" PRIu32 ", \"switches\": %" PRIu32
           ", \"jitter_max_us\": %" PRIu32 ", \"latency_p50_us\": %.1f, \"latency_p99_us\": %.1f"
           ", \"latency_max_us\": %.1f, \"last_err_class\": \"%s\", \"bus_off_now\": %s"
           ", \"bus_off_steps\": %" PRIu64 ", \"params_early\": %" PRIu64
           ", \"log_dropped\": %" PRIu64 ", \"rt\": \"%s\"}}\n",
           s.node.srx.complete, (uint64_t)st->samples_superseded, (uint64_t)st->samples_overflow,
           (uint64_t)s.node.rx_ignored,
           s.sock.rx_other, s.sock.tx_frames, s.sock.tx_errors, s.loop.timer_missed, st->overruns,
           k->rejected_nan, k->rejected_range, k->switches, st->jitter_max_us, p50, p99,
           s.lat.max_us, cansock_err_class_name(s.sock.last_err_class), s.bus_off ? "true" : "false",
           s.bus_off_steps, (uint64_t)s.node.params_early, ctrl_log_dropped(), s.loop.rt_note);
    fflush(stdout);
}

static int run(ctl_app_t *app, const ctrl_opts_t *o)
{
    char err[300];
    const ctl_config_t *cfg = &o->cfg; /* as checked by main */
    memset(&s, 0, sizeof s);
    s.o = o;
    s.lockstep = o->mode == CTRL_MODE_LOCKSTEP;
    s.app = app;
    s.period_us = 1e6 / (double)cfg->rate_hz;
    s.last_seq = -1;
    s.status_every = ctrl_loop_status_every(o, cfg->rate_hz);
    /* OP_PARAM and OP_CONFIG through the configuration server's one write guard */
    const canode_cfg_t ncfg = {CANC_MAX_DELTA, s.lockstep ? CANC_MODE_LOCKSTEP : CANC_MODE_FIXED_RATE,
                               true, &s.config.srv.auth, &app->params};
    canode_init(&s.node, &ncfg);
    ctl_app_keep_newest(app, !s.lockstep);
    s.cfg_budget = CONFIG_PER_STEP;
    s.cfg_budget_t_us = rt_mono_us();
    ctrl_config_init(&s.config, o, cfg);
    s.config.async = !s.lockstep; /* a SAVE's write off the loop at a fixed rate (header) */

    /* the rig block 0x1xx and the operator block 0x3xx; our own 0x0xx/0x2xx stay out */
    const cansock_filter_t filt[] = {{0x100u, 0x700u}, {0x300u, 0x700u}};
    if (cansock_open(&s.sock, o->can_iface, filt, 2, err, sizeof err) != 0) {
        fprintf(stderr, "satmd-ctrl: error: %s\n", err);
        return 1;
    }
    /* a replay runs like a rig in lockstep: one sample, then our command */
    cansock_replay_lockstep(&s.sock, CANC_ID_RIG_SYNC, CANC_ID_CTRL_CMD);
    if (ctrl_loop_open(&s.loop, o, (double)cfg->rate_hz) != 0)
        return 1;
    char where[300];
    snprintf(where, sizeof where, "CAN %s", o->can_iface);
    ctrl_loop_banner(&s.loop, cfg, where);
    ctrl_loop_start(&s.loop);
    send_telemetry(&app->ctl, &app->out); /* "controller up" for a waiting rig */

    (void)ctl_app_run(app);
    s.loop.ended = true;
    drain();
    /* a SAVE still being written: its answer, then the requests queued behind it (as
     * the last drain serves them without one), before the last status */
    if (save_answered(10.0))
        serve_config();
    else
        fprintf(stderr, "satmd-ctrl: error: config save: the store's write did not end "
                        "within 10 s; unanswered\n");
    send_telemetry(&app->ctl, &app->out);
    ctrl_log_flush_end(200); /* outside the loop: the lines still queued */
    report(app);
    cansock_close(&s.sock);
    ctrl_loop_close(&s.loop);
    return 0;
}

const ctrl_transport_t ctrl_can_transport = {
    "can", run,
    {wait_tick, param_result, write_command, publish_telemetry, time_us}};
