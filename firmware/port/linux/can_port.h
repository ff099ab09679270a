/*
 * satmd-ctrl over SocketCAN (--can IFACE): the port.h functions on a raw CAN
 * socket instead of LCM. satmd_ctrl.c parses the options and, when --can is
 * given, hands the run to can_port_run(); its port_* functions forward here
 * while can_port_active() is true.
 *
 * Frames (msgs/satmd.dbc, codec in firmware/wire/):
 *   in   RIG_ACCEL, RIG_LVDT, RIG_EXC, RIG_SYNC (one sample), RIG_TIME, OP_PARAM
 *   out  CTRL_CMD (every step), CTRL_STATUS + CTRL_COUNTERS (status_hz), CTRL_PARAM_ACK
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
 * At the end one JSON line {"can": {...}} with every counter goes to stdout.
 */
#ifndef SATMD_CAN_PORT_H
#define SATMD_CAN_PORT_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_app.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const char *iface;  /* e.g. "vcan0" */
    bool lockstep;      /* else fixed-rate */
    double status_hz;   /* CTRL_STATUS + CTRL_COUNTERS rate; 0 = only at exit */
    double duration_s;  /* stop after this wall time; 0 = until signalled / last */
    bool exit_on_last;  /* stop after the sample flagged LAST */
    bool quiet;
    int rt;             /* -1 auto (fixed mode), 0 off, 1 on: SCHED_FIFO + mlockall */
    int prio;           /* SCHED_FIFO priority */
    uint8_t max_delta;  /* E2E Profile 2 MaxDeltaCounter, 1 .. 15 */
    double align_us;    /* fixed mode: > 0 = start the timer this long after the first
                           complete sample (phase-lock to the rig's sampling, as over LCM) */
} can_port_opts_t;

/* Run the controller on CAN until the end; returns the process exit code. */
int can_port_run(ctl_app_t *app, const ctl_config_t *cfg, const can_port_opts_t *o);

bool can_port_active(void);

bool can_port_wait_tick(uint64_t *t_us);
void can_port_read_sample(ctl_in_t *in);
bool can_port_poll_param(ctl_param_t *id, float *value);
void can_port_param_result(ctl_param_t id, float value, ctl_status_t status);
void can_port_write_command(const ctl_out_t *out);
void can_port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out,
                                const ctl_loop_stats_t *stats);
uint64_t can_port_time_us(void);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CAN_PORT_H */
