/*
 * satmd port contract: the driver a target supplies to run the control loop
 * of ctl_app.c (Linux process over LCM/SocketCAN, Cortex-M bare metal, the
 * no-op template), linked with satmd_app + satmd_core. The core never calls
 * these: ctl_step() stays pure and testable without any port.
 *
 * Events upward: the port keeps no samples and no requests. Each sample its
 * driver receives goes at once into the application's FIFO
 * (ctl_app_push_sample: the driver fills the slot, the one copy before
 * ctl_step, which runs on it in place), each online parameter request into
 * the application's queue (ctl_pq_push(&app->params, ...)); the loop hands
 * the sample back to port_write_command, the request's outcome to
 * port_param_result.
 *
 * Timing: port_wait_tick() defines the loop period: the next period boundary
 * of the port's clock, or in lockstep (an emulator owning time) a sample
 * waiting in the FIFO and its time. ctl_app derives period_s for ctl_step()
 * from successive tick time stamps.
 *
 * All functions are called from the loop's own context only (not
 * re-entrant, no locking needed between them).
 */
#ifndef SATMD_PORT_H
#define SATMD_PORT_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_app.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Block until the next loop period (or next sample in lockstep), handing
 * every sample and parameter request received meanwhile up to the
 * application (ctl_app_push_sample, ctl_pq_push), and store the
 * tick's time stamp [us, monotonic, port's time base] in *t_us. Return false
 * to end the loop (shutdown requested, end of a lockstep run). */
bool port_wait_tick(uint64_t *t_us);

/* The outcome of a queued parameter request (id, value and the driver's tag
 * as pushed), for the host to acknowledge: status CTL_OK, CTL_E_RANGE or
 * CTL_E_UNKNOWN; old is the parameter's value in force before it (NaN for an
 * unknown id). May push the next request. Never blocks. */
void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status);

/* Put the damper command on the actuator (DAC, CAN frame, LCM message).
 * out->cmd_V is within [0, 10] V; smp is the sample the step used (its seq,
 * stamp), NULL when none was waiting (a missing sample). Never blocks for
 * longer than a period. */
void port_write_command(const ctl_out_t *out, const ctl_app_sample_t *smp);

/* Publish telemetry for this tick (may decimate or drop when the link is
 * busy; must not block the loop). */
void port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out,
                            const ctl_loop_stats_t *stats);

/* Refresh the hardware/software watchdog. ctl_app calls it only on ticks
 * whose work finished within the nominal period. */
void port_watchdog_kick(void);

/* Monotonic time [us], same time base as port_wait_tick(); used to measure
 * the loop's execution time. */
uint64_t port_time_us(void);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_PORT_H */
