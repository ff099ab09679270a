/*
 * Helpers shared by the core tests: samples in both sensing modes, a
 * rig-like sample sequence, a controller in ideal sensing. Include after
 * <cmocka.h>.
 */
#ifndef SATMD_TEST_CORE_UTIL_H
#define SATMD_TEST_CORE_UTIL_H

#include <math.h>
#include <stdbool.h>

#include "satmd/ctl.h"

/* the default loop period [s] */
#define T_S 0.002f

static inline ctl_in_t accel_in(float a, float lvdt)
{
    ctl_in_t in = {0};
    in.period_s = T_S;
    in.valid = true;
    in.accel_primary_mps2 = a;
    in.lvdt_rel_m = lvdt;
    return in;
}

static inline ctl_in_t ideal_in(float x, float v, float rv)
{
    ctl_in_t in = {0};
    in.period_s = T_S;
    in.valid = true;
    in.disp_m = x;
    in.vel_mps = v;
    in.relvel_mps = rv;
    return in;
}

/* a rig-like sample sequence: 23 Hz, 0.7 m/s^2 table, 100 um relative */
static inline ctl_in_t rig_sample(int i)
{
    const double ph = 2.0 * 3.14159265358979 * 23.0 * i * 0.002;
    return accel_in((float)(0.7 * sin(ph)), (float)(1e-4 * sin(ph - 1.2)));
}

/* the defaults */
static inline void init_default(ctl_t *ctl)
{
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    assert_int_equal(ctl_init(ctl, &cfg), CTL_OK);
}

/* the defaults with ideal sensing */
static inline void init_ideal(ctl_t *ctl)
{
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    cfg.sense = CTL_SENSE_IDEAL;
    assert_int_equal(ctl_init(ctl, &cfg), CTL_OK);
}

#endif /* SATMD_TEST_CORE_UTIL_H */
