/*
 * satmd-ctrl: what both transports (ctrl_lcm.c, ctrl_can.c) wait on between
 * ticks: SIGINT/SIGTERM, the --duration limit, the loop timer of fixed mode
 * (optionally phase-locked to the first frame, --align-us), and the
 * transport's own file descriptor. Also the real-time set-up and the
 * transport table that main() chooses from.
 */
#ifndef SATMD_CTRL_LOOP_H
#define SATMD_CTRL_LOOP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_app.h"

#include "ctrl_opts.h"

typedef struct {
    const ctrl_opts_t *o;
    double rate_hz;
    int sfd;              /* stop signals */
    int tfd;              /* fixed mode: loop timer; -1 in lockstep */
    double t_start_us;    /* CLOCK_MONOTONIC at the start of the loop */
    int signal;           /* the signal that ended the loop, 0 if none */
    bool ended;
    bool aligned;         /* --align-us: the timer has been started */
    uint64_t timer_missed; /* timer expirations no tick was run for */
    int wait_ms;          /* > 0: the next wait ends after this long (CTRL_EV_SOON); 0: 100 ms */
    char rt_note[200];    /* what the real-time set-up did, for telemetry */
} ctrl_loop_t;

/* Signals, real-time scheduling (before any thread is created) and, in
 * fixed mode, the timer (left stopped with --align-us). 1 on failure, with
 * the reason on stderr; 0 when set up. */
int ctrl_loop_open(ctrl_loop_t *L, const ctrl_opts_t *o, double rate_hz);
void ctrl_loop_close(ctrl_loop_t *L);

/* Start the loop clock (for --duration). */
void ctrl_loop_start(ctrl_loop_t *L);

/* --align-us: start the timer align_us from now, once per run ("what" names
 * the transport's frames in the note). */
void ctrl_loop_align(ctrl_loop_t *L, const char *what);
/* true while --align-us waits for its first frame */
bool ctrl_loop_align_pending(const ctrl_loop_t *L);

#define CTRL_EV_IO 1    /* io_fd readable */
#define CTRL_EV_TIMER 2 /* a timer expiration (read) */
#define CTRL_EV_IDLE 4  /* nothing for 100 ms */
#define CTRL_EV_SOON 8  /* nothing for L->wait_ms (when set) */

/* Wait once for io_fd, the timer or a signal. Returns CTRL_EV_* bits, or -1
 * when the loop is to end (signal, duration reached, poll error: L->ended). */
int ctrl_loop_wait(ctrl_loop_t *L, int io_fd);

/* "SIGINT", "SIGTERM", last_what (when stopped after the last frame) or "duration" */
const char *ctrl_loop_stop_reason(const ctrl_loop_t *L, bool stopped_on_last,
                                  const char *last_what);

/* How often telemetry goes out: every n-th tick (0: only at the ends). */
uint64_t ctrl_loop_status_every(const ctrl_opts_t *o, float rate_hz);

/* The start-up line on stderr (unless --quiet): mode, rate, law, weight, the
 * real-time note and where the transport listens ("LCM udpm://...", "CAN vcan0"). */
void ctrl_loop_banner(const ctrl_loop_t *L, const ctl_config_t *cfg, const char *transport);

/* The outcome of an online parameter request as one line into buf, e.g.
 *   "w_per_s=200 accepted (applied at the next step)"
 *   "w_per_s=-5 rejected: outside 0 .. 1e+06 1/s"
 *   "law=7 rejected: outside 0 .. 3 (passive, dbg, vbg, davbg)"
 *   "id 9=1 rejected: unknown parameter (online ids 0 .. 5)"
 * (ranges from the parameter table), and as "satmd-ctrl: param <line>"
 * through ctrl_log unless quiet. */
void ctrl_param_report(ctl_param_t id, float value, ctl_status_t status, bool quiet, char *buf,
                       size_t len);

/* ---- diagnostics from inside the loop ------------------------------------
 * Nothing the loop does may block on I/O it does not own, and stderr is
 * whatever the launcher gave (a pipe it may never read, a terminal on hold).
 * Lines from inside the loop go into a fixed ring (CTRL_LOG_LINES lines of at
 * most CTRL_LOG_LINE_MAX bytes); ctrl_log_flush writes them out between ticks
 * only while stderr accepts them without blocking (poll POLLOUT, at most
 * PIPE_BUF bytes per write); a line that finds the ring full is dropped and
 * counted (ctrl_log_dropped: ctrl_status.log_dropped, the stop line). */
#define CTRL_LOG_LINES 64u
#define CTRL_LOG_LINE_MAX 320u

/* One line (no newline needed) into the ring. */
void ctrl_log(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* Write queued lines while stderr takes them without blocking. */
void ctrl_log_flush(void);
/* At the end of the run (outside the loop): wait up to timeout_ms for stderr. */
void ctrl_log_flush_end(int timeout_ms);
/* lines dropped because the ring was full */
uint64_t ctrl_log_dropped(void);

/* ---- transports ---------------------------------------------------------- */
/* The port.h functions of one transport (ctrl_port.c forwards to them). */
typedef struct {
    bool (*wait_tick)(uint64_t *t_us);
    void (*param_result)(const ctl_param_req_t *req, float old, ctl_status_t status);
    void (*write_command)(const ctl_out_t *out, const ctl_app_sample_t *smp);
    void (*publish_telemetry)(const ctl_t *ctl, const ctl_out_t *out,
                              const ctl_loop_stats_t *stats);
    uint64_t (*time_us)(void);
} ctrl_port_ops_t;

typedef struct {
    const char *name;
    /* set up, ctl_app_run(app), report, tear down; the process exit code */
    int (*run)(ctl_app_t *app, const ctrl_opts_t *o);
    ctrl_port_ops_t port;
} ctrl_transport_t;

extern const ctrl_transport_t ctrl_lcm_transport; /* ctrl_lcm.c */
extern const ctrl_transport_t ctrl_can_transport; /* ctrl_can.c */

/* Route port.h to these functions (ctrl_port.c). */
void ctrl_port_use(const ctrl_port_ops_t *ops);

#endif
