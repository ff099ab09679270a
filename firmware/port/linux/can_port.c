/* satmd-ctrl over SocketCAN (see can_port.h). */
#define _GNU_SOURCE
#include "can_port.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "satmd/can_codec.h"
#include "satmd/can_node.h"
#include "satmd_io/can_socket.h"
#include "satmd_io/rt_util.h"
#include "satmd_io/stop_signals.h"

#define SAMPLE_QUEUE 64
#define LAT_BINS 20000 /* 1 us bins: rx -> command latency histogram up to 20 ms */

typedef struct {
    can_port_opts_t o;
    bool active;
    ctl_app_t *app;
    float rate_hz;
    double period_us;

    cansock_t sock;
    canode_t node; /* frames, parameters, alive counters (satmd/can_node.h) */
    int sfd, tfd;
    double t_start_us;
    int signal;
    bool ended, stop_after_tick;
    uint64_t timer_missed;

    /* samples: lockstep FIFO in order; fixed: slot 0 = newest */
    canc_sample_t q[SAMPLE_QUEUE];
    uint64_t q_rx_ns[SAMPLE_QUEUE];
    unsigned q_head, q_n;
    canc_sample_t cur;
    bool cur_taken;        /* a sample was taken this tick (answer its seq) */
    uint64_t cur_rx_ns;    /* kernel receive time of its RIG_SYNC */
    double tick_mono_us;   /* lockstep: when the tick started */
    uint64_t tick_t_us;
    int64_t last_seq;
    uint64_t samples_skipped;  /* superseded before a step used them (fixed) */
    uint64_t samples_overflow; /* lockstep queue full: oldest dropped */
    bool aligned; /* fixed mode: timer phase-locked to the samples (align_us) */

    uint64_t status_every;

    uint32_t lat_hist[LAT_BINS + 1];
    uint64_t lat_n;
    double lat_sum_us, lat_max_us;
    char rt_note[160];
} can_state_t;

static can_state_t s;


bool can_port_active(void) { return s.active; }

/* ---- receive ------------------------------------------------------------ */
/* fixed mode with align_us: the first tick align_us after the first complete sample,
 * then every period (both on CLOCK_MONOTONIC), once per run */
static void align_timer(void)
{
    if (rt_timer_align(s.tfd, (double)s.rate_hz, s.o.align_us)) {
        s.aligned = true;
        size_t len = strlen(s.rt_note);
        snprintf(s.rt_note + len, sizeof s.rt_note - len, "; ticks %.0f us after samples", s.o.align_us);
    }
}

static void enqueue_sample(const canc_sample_t *smp, uint64_t rx_ns)
{
    if ((smp->sync_flags & CANC_SYNC_LAST) && s.o.exit_on_last && !s.o.lockstep)
        s.stop_after_tick = true;
    if (!s.o.lockstep) {
        if (s.o.align_us > 0.0 && !s.aligned)
            align_timer();
        if (s.q_n > 0)
            s.samples_skipped++;
        s.q[0] = *smp;
        s.q_rx_ns[0] = rx_ns;
        s.q_head = 0;
        s.q_n = 1;
        return;
    }
    if (s.q_n == SAMPLE_QUEUE) {
        s.samples_overflow++;
        s.q_head = (s.q_head + 1u) % SAMPLE_QUEUE;
        s.q_n--;
    }
    unsigned at = (s.q_head + s.q_n) % SAMPLE_QUEUE;
    s.q[at] = *smp;
    s.q_rx_ns[at] = rx_ns;
    s.q_n++;
}

static void drain(void)
{
    canc_frame_t f;
    uint64_t t_ns = 0;
    for (;;) {
        cansock_rx_kind_t k = cansock_recv(&s.sock, &f, &t_ns);
        if (k == CANSOCK_NONE)
            return;
        if (k == CANSOCK_FAIL) {
            fprintf(stderr, "satmd-ctrl: error: CAN receive on %s: %s\n", s.o.iface, strerror(errno));
            s.ended = true;
            return;
        }
        if (k == CANSOCK_ERROR) {
            if (!s.o.quiet)
                fprintf(stderr, "satmd-ctrl: CAN error frame on %s: %s\n", s.o.iface,
                        cansock_err_class_name(s.sock.last_err_class));
            continue;
        }
        if (k == CANSOCK_OTHER) {
            canode_count_foreign(&s.node);
            continue;
        }
        canc_sample_t smp;
        if (canode_receive(&s.node, &f, &smp) == CANODE_RX_SAMPLE)
            enqueue_sample(&smp, t_ns);
    }
}

/* ---- send --------------------------------------------------------------- */
bool canode_port_send(const canc_frame_t *f)
{
    return cansock_send(&s.sock, f) == 0; /* drops are counted by the socket */
}

static uint32_t sat32(uint64_t v) { return v > 0xFFFFFFFFull ? 0xFFFFFFFFu : (uint32_t)v; }

static canode_port_counters_t sock_counters(void)
{
    canode_port_counters_t pc = {s.sock.rx_kernel_drops, sat32(s.sock.rx_error_frames),
                                 sat32(s.sock.tx_retries), sat32(s.sock.tx_dropped), 0, 0};
    return pc;
}

static void send_telemetry(const ctl_t *ctl, const ctl_out_t *out)
{
    const canode_port_counters_t pc = sock_counters();
    canode_send_status(&s.node, ctl, out);
    canode_send_counters(&s.node, ctl, &pc);
}

/* ---- port.h over CAN -------------------------------------------------------- */
bool can_port_wait_tick(uint64_t *t_us)
{
    if (s.stop_after_tick)
        s.ended = true;
    while (!s.ended) {
        drain();
        if (s.o.lockstep && s.q_n > 0) {
            s.cur = s.q[s.q_head];
            s.cur_rx_ns = s.q_rx_ns[s.q_head];
            s.q_head = (s.q_head + 1u) % SAMPLE_QUEUE;
            s.q_n--;
            s.cur_taken = true;
            if ((s.cur.sync_flags & CANC_SYNC_LAST) && s.o.exit_on_last)
                s.stop_after_tick = true;
            /* the rig owns time: the tick is the sample's time seq / rate */
            s.tick_t_us = (uint64_t)llround((double)s.cur.seq * s.period_us);
            s.tick_mono_us = rt_mono_us();
            *t_us = s.tick_t_us;
            return true;
        }
        if (s.ended)
            break;
        struct pollfd pf[3] = {{s.sock.fd, POLLIN, 0}, {s.sfd, POLLIN, 0}, {s.tfd, POLLIN, 0}};
        int r = poll(pf, s.o.lockstep ? 2u : 3u, 100);
        if (r < 0 && errno != EINTR) {
            fprintf(stderr, "satmd-ctrl: error: poll: %s\n", strerror(errno));
            s.ended = true;
            break;
        }
        if (r == 0 && (s.o.lockstep || (s.o.align_us > 0.0 && !s.aligned)))
            /* idle heartbeat: a rig starting later sees the controller is up */
            send_telemetry(&s.app->ctl, &s.app->out);
        if (r > 0 && (pf[1].revents & POLLIN)) {
            s.signal = stop_signals_read(s.sfd);
            s.ended = true;
            break;
        }
        if (s.o.duration_s > 0.0 && rt_mono_us() - s.t_start_us > s.o.duration_s * 1e6) {
            s.ended = true;
            break;
        }
        if (!s.o.lockstep && r > 0 && (pf[2].revents & POLLIN)) {
            uint64_t exp = 0;
            if (read(s.tfd, &exp, sizeof exp) == (ssize_t)sizeof exp) {
                if (exp > 1)
                    s.timer_missed += exp - 1;
                drain(); /* the step sees the newest sample */
                s.cur_taken = s.q_n > 0;
                if (s.cur_taken) {
                    s.cur = s.q[0];
                    s.cur_rx_ns = s.q_rx_ns[0];
                    s.q_n = 0;
                }
                *t_us = (uint64_t)llround(rt_mono_us());
                return true;
            }
        }
    }
    return false;
}

void can_port_read_sample(ctl_in_t *in)
{
    memset(in, 0, sizeof *in);
    if (!s.cur_taken || s.cur.have != 0x7u) {
        in->valid = false;
        in->seq = s.cur_taken ? s.cur.seq : (uint32_t)(s.last_seq < 0 ? 0 : s.last_seq);
        if (s.cur_taken)
            s.last_seq = s.cur.seq;
        return;
    }
    in->valid = true;
    in->seq = s.cur.seq;
    in->accel_primary_mps2 = s.cur.accel.accel_primary_mps2;
    in->accel_aux_mps2 = s.cur.accel.accel_aux_mps2;
    in->lvdt_rel_m = s.cur.lvdt.lvdt_rel_m;
    /* a CAN rig carries measured channels only; ideal-sensor fields stay 0 */
    s.last_seq = s.cur.seq;
}

bool can_port_poll_param(ctl_param_t *id, float *value)
{
    return canode_poll_param(&s.node, id, value);
}

void can_port_param_result(ctl_param_t id, float value, ctl_status_t status)
{
    const ctl_param_info_t *pi = ctl_param_info(id);
    canode_param_result(&s.node, id, value, status);
    if (status == CTL_OK) {
        if (!s.o.quiet)
            fprintf(stderr, "satmd-ctrl: param %s=%g accepted (applied at the next step)\n",
                    pi ? pi->name : "?", (double)value);
    } else {
        if (pi != NULL)
            fprintf(stderr, "satmd-ctrl: param %s=%g rejected: allowed %g .. %g %s\n", pi->name,
                    (double)value, (double)pi->min, (double)pi->max, pi->unit);
        else
            fprintf(stderr, "satmd-ctrl: param id %d rejected: unknown (allowed 0 .. %d)\n",
                    (int)id, (int)CTL_P_COUNT - 1);
    }
}

void can_port_write_command(const ctl_out_t *out)
{
    canode_send_cmd(&s.node, out, s.cur_taken ? s.cur.seq : (uint32_t)(s.last_seq < 0 ? 0 : s.last_seq));
    if (s.cur_taken && s.cur_rx_ns != 0) {
        uint64_t now = rt_real_ns();
        double lat_us = now > s.cur_rx_ns ? (double)(now - s.cur_rx_ns) * 1e-3 : 0.0;
        unsigned bin = lat_us >= LAT_BINS ? LAT_BINS : (unsigned)lat_us;
        s.lat_hist[bin]++;
        s.lat_n++;
        s.lat_sum_us += lat_us;
        if (lat_us > s.lat_max_us)
            s.lat_max_us = lat_us;
    }
    s.cur_taken = false;
}

void can_port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out, const ctl_loop_stats_t *st)
{
    if (s.status_every && st->ticks % s.status_every == 0)
        send_telemetry(ctl, out);
}

uint64_t can_port_time_us(void)
{
    double now = rt_mono_us();
    if (s.o.lockstep)
        return s.tick_t_us + (uint64_t)llround(now - s.tick_mono_us);
    return (uint64_t)llround(now);
}

/* ---- run ---------------------------------------------------------------------- */
static double lat_quantile(double q)
{
    if (s.lat_n == 0)
        return 0.0;
    uint64_t want = (uint64_t)ceil(q * (double)s.lat_n), acc = 0;
    for (unsigned i = 0; i <= LAT_BINS; ++i) {
        acc += s.lat_hist[i];
        if (acc >= want)
            return (double)i + 0.5;
    }
    return (double)LAT_BINS;
}

static void try_realtime(void)
{
    rt_try_realtime(!(s.o.rt == 0 || (s.o.rt < 0 && s.o.lockstep)), s.o.prio, s.rt_note, sizeof s.rt_note);
}

int can_port_run(ctl_app_t *app, const ctl_config_t *cfg, const can_port_opts_t *o)
{
    char err[300];
    memset(&s, 0, sizeof s);
    s.o = *o;
    s.app = app;
    s.rate_hz = cfg->rate_hz;
    s.period_us = 1e6 / (double)cfg->rate_hz;
    s.last_seq = -1;
    s.sfd = -1;
    s.tfd = -1;
    s.status_every = o->status_hz > 0.0 ? (uint64_t)fmax(1.0, round((double)cfg->rate_hz / o->status_hz)) : 0;
    const canode_cfg_t ncfg = {o->max_delta, o->lockstep ? CANC_MODE_LOCKSTEP : CANC_MODE_FIXED_RATE,
                               true};
    canode_init(&s.node, &ncfg);

    /* the rig block 0x1xx and the operator block 0x3xx; our own 0x0xx/0x2xx stay out */
    const cansock_filter_t filt[] = {{0x100u, 0x700u}, {0x300u, 0x700u}};
    if (cansock_open(&s.sock, o->iface, filt, 2, err, sizeof err) != 0) {
        fprintf(stderr, "satmd-ctrl: error: %s\n", err);
        return 1;
    }
    s.sfd = stop_signals_open();
    if (s.sfd < 0) {
        fprintf(stderr, "satmd-ctrl: error: signalfd: %s\n", strerror(errno));
        return 1;
    }
    try_realtime();
    if (!o->lockstep) {
        /* with align_us: armed by the first sample (align_timer) */
        s.tfd = rt_timer_open((double)cfg->rate_hz, !(o->align_us > 0.0));
        if (s.tfd < 0) {
            fprintf(stderr, "satmd-ctrl: error: timerfd: %s\n", strerror(errno));
            return 1;
        }
    }
    s.active = true;
    if (!o->quiet)
        fprintf(stderr, "satmd-ctrl: %s mode, %g Hz, law %d, w %g 1/s; %s; CAN %s\n",
                o->lockstep ? "lockstep" : "fixed-rate", (double)cfg->rate_hz, (int)cfg->law,
                (double)cfg->w_per_s, s.rt_note, o->iface);
    s.t_start_us = rt_mono_us();
    send_telemetry(&app->ctl, &app->out); /* "controller up" for a waiting rig */

    (void)ctl_app_run(app);
    s.ended = true;
    drain();
    send_telemetry(&app->ctl, &app->out);

    const canc_rx_counters_t *c = &s.node.rx.counters;
    const canode_port_counters_t pc = sock_counters();
    const ctl_counters_t *k = &app->ctl.counters;
    const ctl_loop_stats_t *st = &app->stats;
    const char *why = s.signal == SIGINT ? "SIGINT" : s.signal == SIGTERM ? "SIGTERM"
                      : s.stop_after_tick ? "last sample" : "duration";
    if (!o->quiet)
        fprintf(stderr,
                "satmd-ctrl: stopped (%s): %" PRIu32 " steps; CAN frames %" PRIu32 " ok, rejected %" PRIu32
                " crc, %" PRIu32 " repeated, %" PRIu32 " sequence, %" PRIu32 " dlc, %" PRIu32
                " unknown id; %" PRIu32 " lost, %" PRIu32 " kernel drops, %" PRIu64
                " error frames; samples %" PRIu32 " complete, %" PRIu32 " incomplete; rx->cmd latency p50 %.0f us p99 %.0f us\n",
                why, st->ticks, c->rx_ok, c->rx_crc, c->rx_repeated, c->rx_sequence, c->rx_dlc,
                c->rx_unknown_id, c->rx_lost, s.sock.rx_kernel_drops, s.sock.rx_error_frames,
                s.node.srx.complete, s.node.srx.incomplete, lat_quantile(0.5), lat_quantile(0.99));
    printf("{\"can\": {\"iface\": \"%s\", \"mode\": \"%s\", \"stop\": \"%s\", \"ticks\": %" PRIu32,
           o->iface, o->lockstep ? "lockstep" : "fixed", why, st->ticks);
    for (unsigned i = 0; i < (unsigned)CANC_CNT_COUNT; ++i)
        printf(", \"%s\": %" PRIu32, canc_counter_name((canc_counter_idx_t)i),
               canode_counter_value(&s.node, &app->ctl, &pc, (canc_counter_idx_t)i));
    printf(", \"samples_complete\": %" PRIu32 ", \"samples_skipped\": %" PRIu64
           ", \"samples_overflow\": %" PRIu64 ", \"rx_ignored\": %" PRIu64 ", \"rx_other\": %" PRIu64
           ", \"tx_frames\": %" PRIu64 ", \"tx_errors\": %" PRIu64 ", \"timer_missed\": %" PRIu64
           ", \"overruns\": %" PRIu32 ", \"core_rejected_nan\": %" PRIu32
           ", \"core_rejected_range\": %" PRIu32 ", \"switches\": %" PRIu32
           ", \"jitter_max_us\": %" PRIu32 ", \"latency_p50_us\": %.1f, \"latency_p99_us\": %.1f"
           ", \"latency_max_us\": %.1f, \"last_err_class\": \"%s\", \"rt\": \"%s\"}}\n",
           s.node.srx.complete, s.samples_skipped, s.samples_overflow, (uint64_t)s.node.rx_ignored, s.sock.rx_other,
           s.sock.tx_frames, s.sock.tx_errors, s.timer_missed, st->overruns, k->rejected_nan,
           k->rejected_range, k->switches, st->jitter_max_us, lat_quantile(0.5), lat_quantile(0.99),
           s.lat_max_us, cansock_err_class_name(s.sock.last_err_class), s.rt_note);
    fflush(stdout);
    s.active = false;
    cansock_close(&s.sock);
    if (s.tfd >= 0)
        close(s.tfd);
    close(s.sfd);
    return 0;
}
