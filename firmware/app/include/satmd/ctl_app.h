/*
 * satmd application layer: the control loop body over the port contract
 * (satmd/port.h), the sample FIFO and the parameter queue its drivers fill
 * (events upward: see port.h). One ctl_app_step() is one loop period:
 *   port_wait_tick -> the queued parameter requests into ctl_set_param
 *   (port_param_result) -> the oldest sample of the FIFO (none: a missing
 *   sample) -> ctl_step
 *   -> port_write_command -> port_publish_telemetry
 *   -> port_watchdog_kick (only if on time)
 * The caller owns the ctl_app_t (static storage on a microcontroller).
 */
#ifndef SATMD_CTL_APP_H
#define SATMD_CTL_APP_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_param_queue.h"

#ifdef __cplusplus
extern "C" {
#endif

/* bound on parameter requests handled per tick, so a flood cannot starve
 * the loop; the rest wait for the next tick */
#define CTL_APP_MAX_PARAMS_PER_TICK 8u

/* samples waiting for their step (a microcontroller's build sets 1) */
#ifndef CTL_APP_FIFO_LEN
#define CTL_APP_FIFO_LEN 64u
#endif

/* One received sample: the controller's input and what the port answers it with. */
typedef struct {
    ctl_in_t in;      /* period_s is set by the loop */
    int64_t seq;      /* the wire's sequence number, as received */
    uint64_t stamp;   /* the port's: receive time, the frame's time stamp */
    bool last;        /* the rig's last sample (a replay's end) */
} ctl_app_sample_t;

typedef struct {
    uint32_t ticks;            /* completed loop periods */
    uint32_t exec_us;          /* work time of the last tick [us] (tick -> telemetry done) */
    uint32_t exec_max_us;      /* maximum work time [us] */
    uint32_t period_us;        /* last measured tick-to-tick period [us] */
    uint32_t period_min_us;    /* minimum measured period [us] (UINT32_MAX before 2 ticks) */
    uint32_t period_max_us;    /* maximum measured period [us] */
    uint32_t jitter_us;        /* |period - nominal| of the last tick [us] */
    uint32_t jitter_max_us;    /* maximum |period - nominal| [us] */
    uint32_t overruns;         /* ticks whose work exceeded the nominal period */
    uint32_t watchdog_kicks;   /* port_watchdog_kick() calls */
    uint32_t samples_superseded; /* newest-only FIFO: replaced before a step used it */
    uint32_t samples_overflow;   /* FIFO full: the oldest dropped */
    uint64_t t_us;             /* time stamp of the last tick [us] */
} ctl_loop_stats_t;

typedef struct {
    ctl_t ctl;
    ctl_loop_stats_t stats;
    ctl_out_t out;             /* last command */
    ctl_status_t status;       /* last ctl_step() status */
    uint32_t period_nom_us;    /* nominal period [us] */
    bool have_tick;
    bool newest_only;          /* FIFO keeps the newest sample only (a fixed-rate loop) */
    ctl_app_sample_t fifo[CTL_APP_FIFO_LEN]; /* received samples, oldest at fifo_head */
    uint32_t fifo_head;
    uint32_t fifo_n;
    ctl_in_t missing;          /* a step without a sample (valid false; not on the stack,
                                  the loop's deepest path runs below ctl_app_step) */
    ctl_param_queue_t params;  /* online requests the drivers pushed (ctl_pq_push, while
                                  port_wait_tick waits), and the count of their outcomes */
} ctl_app_t;

/* Initialise the controller from cfg (validated) and clear the stats. */
ctl_status_t ctl_app_init(ctl_app_t *app, const ctl_config_t *cfg);

/* Which samples wait for a step: every one in order (false, the state after
 * ctl_app_init: lockstep, one step per sample) or the newest only (true: a
 * fixed-rate loop steps on the newest sample since the previous step). With
 * CTL_APP_FIFO_LEN 1 both keep the newest (only the counter differs). */
void ctl_app_keep_newest(ctl_app_t *app, bool newest_only);

/* A received sample, from the port's driver (called while port_wait_tick
 * waits): the slot it goes into, to be filled completely (every field of in
 * but period_s, and seq, stamp, last) before the next call into the app. A
 * full FIFO drops its oldest sample (samples_overflow); a newest-only one
 * replaces the waiting sample (samples_superseded). */
ctl_app_sample_t *ctl_app_push_sample(ctl_app_t *app);

/* The oldest waiting sample (the one the next step takes), or NULL. */
const ctl_app_sample_t *ctl_app_next_sample(const ctl_app_t *app);

/* Hand up to max queued parameter requests (app->params) to ctl_set_param,
 * each outcome to port_param_result (ctl_pq_take); the number taken. Each
 * step takes up to CTL_APP_MAX_PARAMS_PER_TICK; a port whose loop is idle
 * (no step coming) takes them all, between steps, so that each is answered. */
uint32_t ctl_app_take_params(ctl_app_t *app, uint32_t max);

/* Run one loop period. Returns false when port_wait_tick() ended the loop
 * (nothing else was done then). */
bool ctl_app_step(ctl_app_t *app);

/* ctl_app_step() until the port ends the loop; returns the ticks run. */
uint32_t ctl_app_run(ctl_app_t *app);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_APP_H */
