/*
 * satmd port template: the smallest implementation of satmd/port.h.
 *
 * Every function is a documented no-op or a fake, so this file compiles and
 * links against satmd_app + satmd_core and proves the contract is complete.
 * Copy it to port/<target>/ and fill each function in; the comments say what
 * a real target does there. The demo main() runs a fixed number of ticks on
 * a fake clock and exits 0 if the loop ran them all.
 */
#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl_product.h"
#include "satmd/ctl.h"
#include "satmd/ctl_app.h"
#include "satmd/port.h"

#define TEMPLATE_TICKS 1000u

static ctl_app_t app;           /* static: no large stack frame on small targets */
static uint64_t g_fake_time_us; /* the template's clock: advances one period per tick */
static uint32_t g_ticks_left = TEMPLATE_TICKS;
static uint32_t g_period_us = 2000u;

bool port_wait_tick(uint64_t *t_us)
{
    /* real target: sleep until the timer interrupt / next absolute deadline
     * (clock_nanosleep TIMER_ABSTIME) or until the next sensor frame in
     * lockstep; return false on shutdown */
    if (g_ticks_left == 0u) {
        return false;
    }
    g_ticks_left--;
    g_fake_time_us += g_period_us;
    *t_us = g_fake_time_us;
    /* real target: hand each sample the driver received (ADC, CAN, LCM) up
     * into the application's FIFO as it comes; a tick without one is a
     * missing sample. The template reports a quiet rig, one sample a tick. */
    ctl_app_sample_t *smp = ctl_app_push_sample(&app);
    ctl_in_t *in = &smp->in;
    smp->seq = (int64_t)(g_fake_time_us / g_period_us);
    smp->stamp = g_fake_time_us;
    smp->last = false;
    in->period_s = 0.0f;
    in->seq = (uint32_t)smp->seq;
    in->valid = true;
    in->accel_primary_mps2 = 0.0f;
    in->accel_aux_mps2 = 0.0f;
    in->lvdt_rel_m = 0.0f;
    in->disp_m = 0.0f;
    in->vel_mps = 0.0f;
    in->relvel_mps = 0.0f;
    return true;
}

void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    /* real target: acknowledge the request to the host (status, its value, the
     * value it replaced); the driver pushed it (ctl_pq_push(&app.params, ...),
     * from port_wait_tick) when the host link received it */
    (void)req;
    (void)old;
    (void)status;
}

void port_write_command(const ctl_out_t *out, const ctl_app_sample_t *smp)
{
    /* real target: write out->cmd_V (0..10 V) to the DAC / command frame
     * answering smp (NULL: no sample this tick) */
    (void)out;
    (void)smp;
}

void port_publish_telemetry(const ctl_t *ctl, const ctl_out_t *out, const ctl_loop_stats_t *stats)
{
    /* real target: queue a telemetry frame (counters, estimates, stats);
     * drop, never block, when the link is busy */
    (void)ctl;
    (void)out;
    (void)stats;
}

void port_watchdog_kick(void)
{
    /* real target: refresh the independent watchdog (IWDG->KR = 0xAAAA) */
}

uint64_t port_time_us(void)
{
    /* real target: a free-running microsecond counter (DWT->CYCCNT scaled,
     * CLOCK_MONOTONIC) */
    return g_fake_time_us;
}

int main(void)
{
    ctl_config_t cfg;
    ctl_config_product(&cfg); /* what a board runs by default: the product */
    if (ctl_app_init(&app, &cfg) != CTL_OK) {
        return 2;
    }
    g_period_us = app.period_nom_us;
    const uint32_t n = ctl_app_run(&app);
    return (n == TEMPLATE_TICKS && app.stats.ticks == TEMPLATE_TICKS &&
            app.stats.watchdog_kicks == TEMPLATE_TICKS && app.ctl.counters.steps == TEMPLATE_TICKS)
               ? 0
               : 1;
}
