/*
 * Shared by the libFuzzer harnesses: a controller fed whatever the harness decoded,
 * with the one invariant every path must keep (the command is a finite voltage in
 * [0, 10] V, whatever came in). A violation aborts, which libFuzzer reports as a crash.
 */
#ifndef SATMD_FUZZ_COMMON_H
#define SATMD_FUZZ_COMMON_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "satmd/ctl.h"

/* the sender id the LCM harness allows to write; its seed request uses it */
#define FUZZ_WRITER 1

static inline void fuzz_check_out(const ctl_out_t *out)
{
    if (!(out->cmd_V >= 0.0f && out->cmd_V <= 10.0f))
        abort();
}

/* the product configuration (accelerometers, 500 Hz) */
static inline void fuzz_ctl_init(ctl_t *ctl)
{
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    cfg.sense = CTL_SENSE_ACCEL;
    if (ctl_init(ctl, &cfg) != CTL_OK)
        abort();
}

/* little-endian float from 4 bytes of the input (any bit pattern: NaN, Inf, denormals) */
static inline float fuzz_float(const uint8_t *p)
{
    uint32_t u = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

#endif
