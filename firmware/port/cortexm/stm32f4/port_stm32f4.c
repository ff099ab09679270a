/*
 * satmd/port.h on the STM32F407 board, and main().
 *
 * Timing: TIM2's update starts the ADC's injected conversions; their end
 * interrupt latches the three results and a 1 MHz time stamp and marks a
 * tick. The loop (ctl_app, thread mode) sleeps in port_wait_tick() until
 * then, so the whole control step runs with interrupts enabled and the ISR
 * stays a few dozen instructions. A tick that arrives before the loop took
 * the previous one is an overrun: counted, and it withholds the watchdog.
 *
 * Sensors (rig-model.md section 6) scaled from 12-bit ADC counts around
 * mid-scale; a reading at either rail means a clipped or open input and is
 * passed on as NaN so the core rejects and counts it.
 * CAN (msgs/satmd.dbc): the node of satmd/can_node.h over bxCAN. OP_PARAM in,
 * CTRL_PARAM_ACK, CTRL_CMD, CTRL_STATUS and CTRL_COUNTERS out; a frame that
 * finds no free mailbox is dropped and counted, never waited for, and the
 * next frame of that message reuses its alive counter.
 */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "../cm4.h"
#include "board_stm32f4.h"
#include "satmd/can_codec.h"
#include "satmd/can_node.h"
#include "satmd/ctl.h"
#include "satmd/ctl_app.h"
#include "satmd/port.h"
#include "stm32f4_regs.h"

/* ---- sensor scaling --------------------------------------------------------- */

typedef struct {
    float per_count; /* physical unit per ADC count */
    float mid_count; /* count of zero */
} chan_scale_t;

/* charge amplifiers: +/-50 m/s^2 over the ADC span; LVDT +/-2.5 mm */
static const chan_scale_t scale_accel = {100.0f / 4095.0f, 2047.5f};
static const chan_scale_t scale_lvdt = {5.0e-3f / 4095.0f, 2047.5f};

static float adc_to_unit(const chan_scale_t *sc, uint16_t count)
{
    if ((count == 0u) || (count >= BOARD_ADC_FULL_SCALE)) {
        return NAN;
    }
    return ((float)count - sc->mid_count) * sc->per_count;
}

static uint32_t dac_code(float cmd_V);

/* ---- tick latch (written by the ADC interrupt) -------------------------------- */

typedef struct {
    uint16_t raw[3];
    uint32_t t_us32;
    uint32_t seq;
} latch_t;

static volatile latch_t latch;
static volatile bool tick_pending;
static volatile uint32_t tick_overruns;
static volatile uint32_t adc_overruns;

void ADC_IRQHandler(void);
void ADC_IRQHandler(void)
{
    const uint32_t sr = ADC_SR(ADC1_BASE);
    if ((sr & ADC_SR_OVR) != 0u) {
        ADC_SR(ADC1_BASE) = ~ADC_SR_OVR;
        adc_overruns++;
    }
    if ((sr & ADC_SR_JEOC) == 0u) {
        return;
    }
    ADC_SR(ADC1_BASE) = ~ADC_SR_JEOC; /* rc_w0 */
    if (tick_pending) {
        tick_overruns++; /* loop still busy with the previous tick */
    }
    latch.raw[0] = (uint16_t)ADC_JDR(ADC1_BASE, 0u);
    latch.raw[1] = (uint16_t)ADC_JDR(ADC1_BASE, 1u);
    latch.raw[2] = (uint16_t)ADC_JDR(ADC1_BASE, 2u);
    latch.t_us32 = board_time_us32();
    latch.seq++;
    tick_pending = true;
}

/* ---- port state --------------------------------------------------------------------- */

typedef struct {
    latch_t cur;          /* the tick being processed */
    uint32_t last_seq;    /* seq handed to the core last time */
    uint64_t time_us;     /* last extended reading of the 1 MHz time base */
    bool can_up;
    canode_t can;         /* the CAN node: parameters, telemetry, alive counters */
    uint32_t tx_dropped;
    uint32_t rx_fifo_overruns;
    uint32_t telemetry_div;
} port_state_t;

static port_state_t port;

#define TELEMETRY_EVERY 10u /* CTRL_STATUS / CTRL_COUNTERS at 50 Hz */

/* Extend a 32-bit TIM5 reading (wraps after 71 min) to 64 bits by its
 * distance from the previous reading, taken as signed: right for readings
 * up to 35 min apart in either direction. (A tick's time stamp, latched by
 * the ISR, can be older than the loop's last port_time_us() after an
 * overrun; a plain "smaller means wrapped" test would add 71 minutes.) */
static uint64_t extend_us(uint32_t lo)
{
    const uint32_t d = lo - (uint32_t)port.time_us;
    if (d < 0x80000000u) {
        port.time_us += d;
    } else {
        port.time_us -= (uint64_t)(0u - d);
    }
    return port.time_us;
}

uint64_t port_time_us(void) { return extend_us(board_time_us32()); }

bool port_wait_tick(uint64_t *t_us)
{
    /* test and sleep with interrupts masked: WFI still wakes on the pending
     * ADC interrupt, so a tick arriving between the test and the WFI cannot
     * be slept through */
    cm4_irq_disable();
    while (!tick_pending) {
        cm4_wfi();
        cm4_irq_enable(); /* let the ISR run */
        cm4_irq_disable();
    }
    port.cur.raw[0] = latch.raw[0];
    port.cur.raw[1] = latch.raw[1];
    port.cur.raw[2] = latch.raw[2];
    port.cur.t_us32 = latch.t_us32;
    port.cur.seq = latch.seq;
    tick_pending = false;
    cm4_irq_enable();
    *t_us = extend_us(port.cur.t_us32);
    return true; /* the controller never ends its loop */
}

void port_read_sample(ctl_in_t *in)
{
    memset(in, 0, sizeof *in);
    in->seq = port.cur.seq;
    in->valid = (port.cur.seq != port.last_seq);
    port.last_seq = port.cur.seq;
    in->accel_primary_mps2 = adc_to_unit(&scale_accel, port.cur.raw[0]);
    in->accel_aux_mps2 = adc_to_unit(&scale_accel, port.cur.raw[1]);
    in->lvdt_rel_m = adc_to_unit(&scale_lvdt, port.cur.raw[2]);
}

/* ---- CAN ------------------------------------------------------------------------------ */

/* the node's send function: one free mailbox or nothing */
bool canode_port_send(const canc_frame_t *f)
{
    if (!port.can_up) {
        return false;
    }
    if (board_can_send(f->id, f->data, f->dlc)) {
        return true;
    }
    port.tx_dropped++;
    return false;
}

bool port_poll_param(ctl_param_t *id, float *value)
{
    if (!port.can_up) {
        return false;
    }
    /* refill the node's queue from the FIFO, which holds at most 3 frames: bounded */
    for (uint32_t n = 0u; (n < 3u) && (port.can.pq_n == 0u); ++n) {
        canc_frame_t f;
        bool overrun = false;
        const bool got = board_can_receive(&f.id, f.data, &f.dlc, &overrun);
        if (overrun) {
            port.rx_fifo_overruns++;
        }
        if (!got) {
            break;
        }
        canc_sample_t unused; /* the filter passes OP_PARAM only */
        (void)canode_receive(&port.can, &f, &unused);
    }
    return canode_poll_param(&port.can, id, value);
}

void port_param_result(ctl_param_t id, float value, ctl_status_t status)
{
    canode_param_result(&port.can, id, value, status);
}

void port_write_command(const ctl_out_t *out)
{
    /* 0..10 V -> 0..4095 (0..3.3 V before the x3.03 stage), rounded */
    board_dac_write(dac_code(out->cmd_V));
    canode_send_cmd(&port.can, out, port.cur.seq);
}

void port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out,
                            const ctl_loop_stats_t *stats)
{
    (void)stats; /* the node counts the parameter requests itself */
    port.telemetry_div++;
    if (port.telemetry_div < TELEMETRY_EVERY) {
        return;
    }
    port.telemetry_div = 0u;
    /* ADC data overwritten counts as an incomplete sample, a tick lost to an
     * overrun as a missing step */
    const canode_port_counters_t pc = {port.rx_fifo_overruns, 0u, 0u, port.tx_dropped,
                                       adc_overruns, tick_overruns};
    canode_send_status(&port.can, ctl, out);
    canode_send_counter_next(&port.can, ctl, &pc); /* one index per frame, in turn */
}

void port_watchdog_kick(void)
{
    /* ctl_app calls this only when the work fitted the period; also hold
     * back if the next tick has already arrived (the loop fell behind) */
    if (!tick_pending) {
        board_watchdog_feed();
    }
}

/* ---- faults --------------------------------------------------------------------------- */

/* DAC code of the configured fail-safe command, set before the loop starts */
static uint32_t failsafe_dac_code = 2048u;

static uint32_t dac_code(float cmd_V)
{
    const float code = cmd_V * ((float)BOARD_DAC_FULL_SCALE / 10.0f) + 0.5f;
    return (code > 0.0f) ? (uint32_t)code : 0u;
}

/* Any unexpected exception or interrupt (overrides startup.c's weak one):
 * put the damper at its fail-safe level, then stop feeding the watchdog,
 * which resets the part about 10 ms later. */
void cm4_default_handler(void)
{
    cm4_irq_disable();
    board_dac_write(failsafe_dac_code);
    for (;;) {
    }
}

/* ---- main ------------------------------------------------------------------------------ */

static ctl_app_t app;

int main(void)
{
    (void)board_clock_init(); /* off-crystal still runs: timing from HSI */
    board_analog_init();
    board_dac_write(0u);

    ctl_config_t cfg;
    ctl_config_default(&cfg);
    if (ctl_app_init(&app, &cfg) != CTL_OK) {
        /* unreachable with the built-in defaults; no watchdog armed yet,
         * so park with the damper at the fail-safe level */
        board_dac_write(dac_code(cfg.cmd_failsafe_V));
        for (;;) {
            cm4_wfi();
        }
    }
    failsafe_dac_code = dac_code(cfg.cmd_failsafe_V);
    const canode_cfg_t can_cfg = {3u, CANC_MODE_FIXED_RATE, false};
    canode_init(&port.can, &can_cfg);
    port.can_up = board_can_init(CANC_ID_OP_PARAM);

    const uint32_t period_us = (uint32_t)(1.0e6f / cfg.rate_hz + 0.5f);
    /* 5 periods, at least 2 ms: a stalled loop resets the part */
    const uint32_t wd_ms = (5u * period_us + 999u) / 1000u;
    (void)board_watchdog_start((wd_ms < 2u) ? 2u : wd_ms);
    board_timers_init(period_us);
    cm4_irq_enable();

    (void)ctl_app_run(&app);
    for (;;) {
        cm4_wfi(); /* not reached: port_wait_tick never ends the loop */
    }
}
