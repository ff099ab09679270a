/*
 * satmd/port.h on a Cortex-M4F board, over the board layer of board.h, and
 * main(). One implementation for every board directory (stm32f4/, s32k144/,
 * mps2/ for the qemu replay). Each tick's sample goes up into the
 * application's FIFO (satmd/ctl_app.h, one slot on a board), each OP_PARAM
 * into its parameter queue (through the CAN node).
 *
 * Timing: the board's timer starts the ADC conversions; their interrupt calls
 * port_cm_tick(), which latches the results and a 1 MHz time stamp and marks
 * a tick. The loop (ctl_app, thread mode) sleeps in port_wait_tick() until
 * then, so the control step runs with interrupts enabled and the interrupt
 * stays a few dozen instructions. A tick that arrives before the loop took
 * the previous one is an overrun: counted, and it withholds the watchdog.
 *
 * Sensors (docs/physics.md, Sensors): ADC counts scaled by the board's
 * calibration table (board_info.scale); a reading at either rail means a
 * clipped or open input and is passed on as NaN so the core rejects and
 * counts it. With hardware in the loop (SATMD_HIL_CAN, board_hil_strap) the
 * samples come from the emulator's CAN sensor frames instead
 * (port_cortexm_hil.c).
 * CAN (msgs/satmd.dbc): the node of satmd/can_node.h. OP_PARAM and OP_CONFIG
 * in (and the RIG_* sensor frames with hardware in the loop), CTRL_PARAM_ACK,
 * CTRL_CONFIG_ACK, CTRL_PARAM_CHANGE, CTRL_CMD, CTRL_STATUS and
 * CTRL_COUNTERS out; a frame that finds no free buffer is dropped and
 * counted, never waited for, and the next frame of that message reuses its
 * alive counter. OP_CONFIG is served where it is received, between steps, by
 * the CAN node on the board's configuration server and store
 * (canode_port_config, port_cortexm_cfg.c); writes (OP_PARAM, every OP_CONFIG
 * but GET) only from sender SATMD_WRITER_ID, through the server's one write
 * guard, off when the image is built without it.
 */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "board.h"
#include "cm4.h"
#include "port_cm.h"
#include "satmd/can_codec.h"
#include "satmd/can_node.h"
#include "satmd/ctl.h"
#include "satmd/ctl_app.h"
#include "satmd/port.h"

#ifndef SATMD_WRITER_ID
#define SATMD_WRITER_ID 0u /* writes off; a build sets -DSATMD_WRITER_ID=1..15 */
#endif

port_cm_t port_cm;

static ctl_app_t app; /* the loop: main() starts it, the CAN path reads its controller */

/* ---- tick latch (written by the board's tick interrupt) ----------------------- */

static volatile port_cm_latch_t latch;
static volatile bool tick_pending;
static volatile uint32_t tick_overruns;
static volatile uint32_t adc_overruns;

void port_cm_tick(const uint16_t raw[BOARD_N_ADC], uint32_t t_us32)
{
    if (tick_pending && !port_cm.hil) {
        tick_overruns++; /* loop still busy with the previous tick (with hardware in
                            the loop the rig sets the pace: ticks are only a timeout) */
    }
    latch.raw[0] = raw[0];
    latch.raw[1] = raw[1];
    latch.raw[2] = raw[2];
    latch.t_us32 = t_us32;
    latch.seq++;
    tick_pending = true;
}

void port_cm_adc_overrun(void) { adc_overruns++; }

static bool take_tick(void)
{
    cm4_irq_disable();
    const bool t = tick_pending;
    tick_pending = false;
    cm4_irq_enable();
    return t;
}

/* ---- time ---------------------------------------------------------------------- */

/* Extend a 32-bit reading (wraps after 71 min) to 64 bits by its distance
 * from the previous reading, taken as signed: right for readings up to 35 min
 * apart in either direction. (A tick's time stamp, latched by the interrupt,
 * can be older than the loop's last port_time_us() after an overrun; a plain
 * "smaller means wrapped" test would add 71 minutes.) */
static uint64_t extend_us(uint32_t lo)
{
    const uint32_t d = lo - (uint32_t)port_cm.time_us;
    if (d < 0x80000000u) {
        port_cm.time_us += d;
    } else {
        port_cm.time_us -= (uint64_t)(0u - d);
    }
    return port_cm.time_us;
}

uint64_t port_time_us(void) { return extend_us(board_time_us32()); }

/* ---- sensors from the ADC ------------------------------------------------------------ */

static float adc_to_unit(const board_scale_t *sc, uint16_t count)
{
    if ((count == 0u) || (count >= board_info.adc_full_count)) {
        return NAN;
    }
    return ((float)count - sc->zero_count) * sc->per_count;
}

static bool can_drain(void);

static bool adc_wait_tick(uint64_t *t_us)
{
    /* test and sleep with interrupts masked: WFI still wakes on the pending
     * interrupt, so a tick arriving between the test and the WFI cannot be
     * slept through */
    cm4_irq_disable();
    while (!tick_pending) {
        cm4_wfi();
        cm4_irq_enable(); /* let the interrupt run */
        cm4_irq_disable();
    }
    port_cm.cur.raw[0] = latch.raw[0];
    port_cm.cur.raw[1] = latch.raw[1];
    port_cm.cur.raw[2] = latch.raw[2];
    port_cm.cur.t_us32 = latch.t_us32;
    port_cm.cur.seq = latch.seq;
    tick_pending = false;
    cm4_irq_enable();
    *t_us = extend_us(port_cm.cur.t_us32);
    /* the tick's sample up into the FIFO, valid unless no conversion came since the last */
    ctl_app_sample_t *slot = ctl_app_push_sample(&app);
    ctl_in_t *in = &slot->in;
    memset(in, 0, sizeof *in);
    in->seq = port_cm.cur.seq;
    in->valid = (port_cm.cur.seq != port_cm.last_seq);
    port_cm.last_seq = port_cm.cur.seq;
    in->accel_primary_mps2 = adc_to_unit(&board_info.scale[0], port_cm.cur.raw[0]);
    in->accel_aux_mps2 = adc_to_unit(&board_info.scale[1], port_cm.cur.raw[1]);
    in->lvdt_rel_m = adc_to_unit(&board_info.scale[2], port_cm.cur.raw[2]);
    slot->seq = (int64_t)port_cm.cur.seq;
    slot->stamp = 0u;
    slot->last = false;
    if (port_cm.can_up) {
        (void)can_drain(); /* the filter passes OP_PARAM and OP_CONFIG only: up before the step */
    }
    return true; /* the controller never ends its loop */
}

/* hardware in the loop: the next sample from the rig's frames, or a board tick
 * long after the last one (port_cortexm_hil.c's rules); false when a replay ends */
static bool hil_wait_tick(uint64_t *t_us)
{
    for (;;) {
        if ((take_tick() && port_cm_hil_event(PORT_CM_HIL_TICK, 0u)) ||
            (can_drain() && port_cm_hil_event(PORT_CM_HIL_SAMPLE, port_cm.h.rx_seq))) {
            *t_us = port_cm.h.t_us;
            return true;
        }
        if (board_can_rx_ended()) {
            return false;
        }
    }
}

bool port_wait_tick(uint64_t *t_us)
{
    if (SATMD_HIL_CAN && port_cm.hil) {
        return hil_wait_tick(t_us);
    }
    return adc_wait_tick(t_us);
}

/* ---- CAN ---------------------------------------------------------------------------------- */

/* the node's send function: one free buffer or nothing */
bool canode_port_send(const canc_frame_t *f)
{
    if (!port_cm.can_up) {
        return false;
    }
    if (board_can_send(f)) {
        return true;
    }
    port_cm.tx_dropped++;
    return false;
}

/* Read every frame the board holds into the CAN node; a completed sample goes
 * into the FIFO and the function returns true (stops there); each OP_CONFIG is
 * served at once (the change pairs of what it changed in force, then the ack).
 * At most 8 frames per call: the receive buffers hold fewer, so this is bounded. */
static bool can_drain(void)
{
    for (uint32_t n = 0u; n < 8u; ++n) {
        canc_frame_t f;
        bool overrun = false;
        const bool got = board_can_receive(&f, &overrun);
        if (overrun) {
            port_cm.rx_fifo_overruns++;
        }
        if (!got) {
            break;
        }
        static canc_sample_t smp; /* static: can_drain is on the loop's deepest path */
        const canode_rx_t r = canode_receive(&port_cm.can, &f, &smp);
        if (r == CANODE_RX_SAMPLE) {
            canode_sample_slot(&smp, 0u, ctl_app_push_sample(&app));
            port_cm.h.rx_seq = smp.seq;
            return true;
        }
        if (r == CANODE_RX_CONFIG) {
            static canode_config_req_t q; /* static: below it is the loop's deepest path */
            ctl_cfg_result_t res;
            while (canode_serve_config(&port_cm.can, &app.ctl, &q, &res)) {
            }
        }
    }
    return false;
}

void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    canode_param_result(&port_cm.can, req, old, status);
}

void port_write_command(const ctl_out_t *out, const ctl_app_sample_t *smp)
{
    if (SATMD_HIL_CAN && port_cm.hil) {
        canode_send_cmd(&port_cm.can, out, port_cm_hil_cmd_seq(smp));
        return; /* the emulator's rig takes the command; the output stays at 0 V */
    }
    board_cmd_write_V(out->cmd_V);
    canode_send_cmd(&port_cm.can, out, port_cm.cur.seq);
}

#define TELEMETRY_EVERY 10u /* CTRL_STATUS / CTRL_COUNTERS at 50 Hz (500 Hz loop) */

void port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out,
                            const ctl_loop_stats_t *stats)
{
    (void)stats; /* the node counts the parameter requests itself */
    port_cm.telemetry_div++;
    if (port_cm.telemetry_div < TELEMETRY_EVERY) {
        return;
    }
    port_cm.telemetry_div = 0u;
    /* ADC data overwritten counts as an incomplete sample, a tick lost to an
     * overrun (or, in the loop, a tick without a CAN sample) as a missing step */
    const ctl_cfgsrv_t *srv = port_cm_config_server();
    const canode_port_counters_t pc = {
        port_cm.rx_fifo_overruns, 0u, 0u, port_cm.tx_dropped, adc_overruns,
        tick_overruns + port_cm.h.timeouts, 0u, srv->requests, srv->refused, port_cm_store.saves,
        port_cm_store.present ? (uint32_t)port_cm_store.boot : CANODE_STORE_NONE,
        port_cm_store.fallbacks, port_cm_store.write_failures};
    canode_send_status(&port_cm.can, ctl, out);
    canode_send_counter_next(&port_cm.can, ctl, &pc); /* one index per frame, in turn */
}

void port_watchdog_kick(void)
{
    /* ctl_app calls this only when the work fitted the period; also hold
     * back if the next tick has already arrived (the loop fell behind) */
    if (port_cm.hil || !tick_pending) {
        board_watchdog_feed();
    }
}

/* ---- faults --------------------------------------------------------------------------- */

static float failsafe_V = 5.0f; /* the configured level, set before the loop starts */

/* Any unexpected exception or interrupt (overrides startup.c's weak one):
 * put the damper at its fail-safe level, then stop feeding the watchdog,
 * which resets the part a few periods later. */
void cm4_default_handler(void)
{
    cm4_irq_disable();
    board_cmd_write_V(failsafe_V);
    board_fault_stop();
}

/* ---- main ------------------------------------------------------------------------------ */

/* CAN filters: OP_PARAM, OP_CONFIG; with hardware in the loop also the rig's sensor frames */
static const board_can_filter_t filt_param[] = {{CANC_ID_OP_PARAM, 0x7FFu},
                                                {CANC_ID_OP_CONFIG, 0x7FFu}};
static const board_can_filter_t filt_hil[] = {
    {CANC_ID_RIG_ACCEL, 0x7FFu}, {CANC_ID_RIG_LVDT, 0x7FFu}, {CANC_ID_RIG_EXC, 0x7FFu},
    {CANC_ID_RIG_SYNC, 0x7FFu},  {CANC_ID_RIG_TIME, 0x7FFu}, {CANC_ID_OP_PARAM, 0x7FFu},
    {CANC_ID_OP_CONFIG, 0x7FFu}};

static void start_can(void)
{
    /* OP_PARAM through the configuration server's write guard (SATMD_WRITER_ID) */
    const canode_cfg_t can_cfg = {CANC_MAX_DELTA,
                                  port_cm.hil ? CANC_MODE_LOCKSTEP : CANC_MODE_FIXED_RATE, false,
                                  &port_cm_config_server()->auth, &app.params};
    canode_init(&port_cm.can, &can_cfg);
    port_cm.can_up = port_cm.hil ? board_can_init(filt_hil, 7u) : board_can_init(filt_param, 2u);
}

int main(void)
{
    (void)board_clock_init(); /* off-crystal still runs: timing from the internal oscillator */
    board_analog_init();
    board_cmd_write_V(0.0f);

    /* the stored block, else the product's (port_cortexm_cfg.c); static: not on the stack
     * under the loop, whose deepest path (the configuration server) needs the room */
    static ctl_config_t cfg;
    if (port_cm_boot_config(&app, &cfg) != CTL_OK) {
        /* unreachable with the built-in defaults; no watchdog armed yet,
         * so park with the damper at the fail-safe level */
        board_cmd_write_V(cfg.cmd_failsafe_V);
        board_fault_stop();
    }
    failsafe_V = cfg.cmd_failsafe_V;
    /* the strap's pull-up has settled during the filter design */
    port_cm.hil = (SATMD_HIL_CAN != 0) && board_hil_strap();
    /* the FIFO's one slot keeps the newest sample, ADC tick or CAN sample */
    start_can();
    port_cm_hil_init(cfg.rate_hz);

    const uint32_t period_us = (uint32_t)(1.0e6f / cfg.rate_hz + 0.5f);
    /* 5 periods, at least 2 ms: a stalled loop resets the part */
    const uint32_t wd_ms = (5u * period_us + 999u) / 1000u;
    (void)board_watchdog_start((wd_ms < 2u) ? 2u : wd_ms);
    board_timers_init(period_us);
    cm4_irq_enable();

    (void)ctl_app_run(&app); /* returns only when a replay ends */
    board_cmd_write_V(cfg.cmd_failsafe_V);
    board_stop(0);
    for (;;) {
        cm4_wfi();
    }
}
