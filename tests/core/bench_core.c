/*
 * Firmware core benchmark (make bench): host time per ctl_step() in each
 * sensing mode, and per filter design at init. Prints figures only.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <time.h>

#include "satmd/ctl.h"
#include "satmd/ctl_filter.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static volatile float g_sink;

static double bench_step(const ctl_config_t *cfg, int n)
{
    static ctl_t ctl;
    ctl_init(&ctl, cfg);
    const double t0 = now_s();
    for (int i = 0; i < n; ++i) {
        const float ph = 0.289f * (float)(i % 1000);
        ctl_in_t in = {0};
        in.period_s = 1.0f / cfg->rate_hz;
        in.valid = true;
        in.accel_primary_mps2 = 0.7f * (ph - 144.0f) * 0.005f;
        in.accel_aux_mps2 = -in.accel_primary_mps2;
        in.lvdt_rel_m = 1e-6f * (ph - 144.0f);
        in.disp_m = 1e-7f * (ph - 144.0f);
        in.vel_mps = 1e-5f * (144.0f - ph);
        in.relvel_mps = 1e-4f * (ph - 100.0f);
        ctl_out_t out;
        ctl_step(&ctl, &in, &out);
        g_sink = out.cmd_V;
    }
    return (now_s() - t0) / n;
}

int main(void)
{
    const int n = 2000000;
    ctl_config_t cfg;

    ctl_config_default(&cfg);
    cfg.sense = CTL_SENSE_IDEAL;
    cfg.rate_hz = 20000.0f;
    const double t_ideal = bench_step(&cfg, n);

    ctl_config_default(&cfg);
    const double t_accel = bench_step(&cfg, n);

    ctl_config_default(&cfg);
    cfg.relvel_src = CTL_RELVEL_ACCEL;
    cfg.hp_order = 4u;
    const double t_accel2 = bench_step(&cfg, n);

    ctl_sos_t f;
    const double t0 = now_s();
    const int nd = 200000;
    for (int i = 0; i < nd; ++i) {
        ctl_design_hp_integrator(&f, 3u, 2u, 1.5f + 1e-6f * (float)(i % 7), 500.0f);
        g_sink = f.gain;
    }
    const double t_design = (now_s() - t0) / nd;

    printf("  %-44s %10.1f %-8s %s\n", "core: ctl_step ideal (emulator 20 kHz mode)", t_ideal * 1e9, "ns",
           "per call, host");
    printf("  %-44s %10.1f %-8s %s\n", "core: ctl_step accel + LVDT (default 500 Hz)", t_accel * 1e9, "ns",
           "per call, host");
    printf("  %-44s %10.1f %-8s %s\n", "core: ctl_step accel + accel relvel, HP4", t_accel2 * 1e9, "ns",
           "per call, host");
    printf("  %-44s %10.4f %-8s %s\n", "core: share of a 500 Hz period (default)", 100.0 * t_accel * 500.0,
           "%", "host");
    printf("  %-44s %10.1f %-8s %s\n", "core: design HP3/s^2 (init)", t_design * 1e9, "ns", "per design, host");
    printf("  %-44s %10.1f %-8s %s\n", "core: ideal steps per second", 1.0 / t_ideal / 1e6, "M/s",
           "vs 0.02 M/s needed in the 20 kHz emulator loop");
    return 0;
}
