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
 * CAN (msgs/satmd.dbc through satmd/can_codec.h): OP_PARAM in, CTRL_PARAM_ACK,
 * CTRL_CMD, CTRL_STATUS and CTRL_COUNTERS out; a frame that finds no free
 * mailbox is dropped and counted, never waited for.
 */
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "../cm4.h"
#include "board_stm32f4.h"
#include "satmd/can_codec.h"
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
    canc_rx_t can_rx;
    uint8_t tx_counter[CANC_MSG_COUNT];
    uint32_t tx_dropped;
    uint32_t rx_fifo_overruns;
    uint32_t telemetry_div;
    uint8_t counter_index;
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

static void can_send(canc_msg_data_t *m)
{
    if (!port.can_up) {
        return;
    }
    m->counter = port.tx_counter[m->msg];
    canc_frame_t f;
    if (canc_encode(m, &f) == CANC_E_UNKNOWN_ID) {
        return;
    }
    if (board_can_send(f.id, f.data, f.dlc)) {
        port.tx_counter[m->msg] = (uint8_t)((m->counter + 1u) % CANC_COUNTER_MOD);
    } else {
        port.tx_dropped++;
    }
}

bool port_poll_param(ctl_param_t *id, float *value)
{
    if (!port.can_up) {
        return false;
    }
    /* the FIFO holds at most 3 frames: bounded */
    for (uint32_t n = 0u; n < 3u; ++n) {
        canc_frame_t f;
        bool overrun = false;
        const bool got = board_can_receive(&f.id, f.data, &f.dlc, &overrun);
        if (overrun) {
            port.rx_fifo_overruns++;
        }
        if (!got) {
            return false;
        }
        canc_msg_data_t m;
        if ((canc_rx_accept(&port.can_rx, &f, &m) == CANC_OK) &&
            (m.msg == CANC_MSG_OP_PARAM)) {
            *id = (ctl_param_t)m.u.param.param;
            *value = m.u.param.value;
            return true;
        }
        /* rejected frames are counted by canc_rx_accept */
    }
    return false;
}

void port_param_result(ctl_param_t id, float value, ctl_status_t status)
{
    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_CTRL_PARAM_ACK;
    m.u.ack.param = (uint8_t)id;
    m.u.ack.result = (uint8_t)status;
    m.u.ack.value = value;
    can_send(&m);
}

void port_write_command(const ctl_out_t *out)
{
    /* 0..10 V -> 0..4095 (0..3.3 V before the x3.03 stage), rounded */
    board_dac_write(dac_code(out->cmd_V));

    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_CTRL_CMD;
    m.u.cmd.cmd_V = out->cmd_V;
    m.u.cmd.seq = port.cur.seq & 0xFFFFFFu;
    m.u.cmd.mode = CANC_MODE_FIXED_RATE;
    m.u.cmd.flags = (uint8_t)out->flags;
    can_send(&m);
}

static uint32_t counter_value(const ctl_t *ctl, const ctl_loop_stats_t *stats, uint8_t idx)
{
    const canc_rx_counters_t *rc = &port.can_rx.counters;
    switch (idx) {
    case CANC_CNT_RX_OK: return rc->rx_ok;
    case CANC_CNT_RX_CRC: return rc->rx_crc;
    case CANC_CNT_RX_REPEATED: return rc->rx_repeated;
    case CANC_CNT_RX_SEQUENCE: return rc->rx_sequence;
    case CANC_CNT_RX_DLC: return rc->rx_dlc;
    case CANC_CNT_RX_UNKNOWN_ID: return rc->rx_unknown_id;
    case CANC_CNT_RX_LOST: return rc->rx_lost;
    case CANC_CNT_RX_INVALID: return rc->rx_invalid;
    case CANC_CNT_RX_KERNEL_DROPS: return port.rx_fifo_overruns;
    case CANC_CNT_TX_DROPPED: return port.tx_dropped;
    case CANC_CNT_SAMPLES_INCOMPLETE: return adc_overruns; /* ADC data overwritten */
    case CANC_CNT_STEPS: return ctl->counters.steps;
    case CANC_CNT_STEPS_MISSING: return ctl->counters.missing + tick_overruns;
    case CANC_CNT_CORE_REJECTED:
        return ctl->counters.rejected_nan + ctl->counters.rejected_range;
    case CANC_CNT_PARAMS_ACCEPTED: return stats->params_accepted;
    case CANC_CNT_PARAMS_REJECTED: return stats->params_rejected;
    default: return 0u;
    }
}

void port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out,
                            const ctl_loop_stats_t *stats)
{
    port.telemetry_div++;
    if (port.telemetry_div < TELEMETRY_EVERY) {
        return;
    }
    port.telemetry_div = 0u;

    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_CTRL_STATUS;
    m.u.status.mode = CANC_MODE_FIXED_RATE;
    m.u.status.law = (uint8_t)ctl->cfg.law;
    m.u.status.flags = (uint8_t)out->flags;
    m.u.status.w_per_s = ctl->cfg.w_per_s;
    can_send(&m);

    memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_CTRL_COUNTERS;
    m.u.counter.index = port.counter_index;
    m.u.counter.value = counter_value(ctl, stats, port.counter_index);
    can_send(&m);
    port.counter_index = (uint8_t)((port.counter_index + 1u) % (uint8_t)CANC_CNT_COUNT);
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
    canc_rx_init(&port.can_rx, 3u);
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
