/* Golden vectors: the synthetic sensor source; see golden.h. */
#include <stdint.h>
#include <string.h>

#include "golden.h"

#define TWO_PI_F 6.28318530717958648f

static float rand_unit(golden_sig_t *g)
{
    /* xorshift32, mapped to [-1, 1) through an exact int -> float scaling */
    uint32_t x = g->rng;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    g->rng = x;
    const int32_t v = (int32_t)(x >> 8) - 8388608; /* 24 bits, centred */
    return (float)v * (1.0f / 8388608.0f);
}

void golden_sig_init(golden_sig_t *g, float rate_hz, float f0_hz, float f1_hz,
                     uint32_t steps, uint32_t seed)
{
    g->rate_hz = rate_hz;
    g->f_hz = f0_hz;
    g->df_hz = (steps > 1u) ? ((f1_hz - f0_hz) / (float)steps) : 0.0f;
    g->c = 1.0f;
    g->s = 0.0f;
    g->amp_m = 4.0e-4f;
    g->rel_amp_m = 1.2e-3f;
    /* relative motion lags by ~100 degrees: cos, sin of 1.745 rad */
    g->rel_cos = -0.17364818f;
    g->rel_sin = 0.98480775f;
    g->rng = (seed != 0u) ? seed : 1u;
    g->seq = 0u;
}

void golden_sig_next(golden_sig_t *g, ctl_in_t *in)
{
    const float w = TWO_PI_F * g->f_hz;      /* rad/s */
    const float d = w / g->rate_hz;         /* rad per step, < 0.4 */
    /* rotate the phasor by d (Taylor to d^5: plenty for a test signal) */
    const float d2 = d * d;
    const float sd = d * (1.0f - (d2 / 6.0f) * (1.0f - d2 / 20.0f));
    const float cd = 1.0f - (d2 / 2.0f) * (1.0f - d2 / 12.0f);
    const float c = g->c * cd - g->s * sd;
    const float s = g->s * cd + g->c * sd;
    /* renormalise against slow drift (one Newton step of 1/sqrt) */
    const float r2 = c * c + s * s;
    const float k = 1.5f - 0.5f * r2;
    g->c = c * k;
    g->s = s * k;

    /* primary: x = A sin, x' = A w cos, x'' = -A w^2 sin */
    const float x = g->amp_m * g->s;
    const float xd = g->amp_m * w * g->c;
    const float xdd = -g->amp_m * w * w * g->s;
    /* relative displacement xa - x = R sin(theta - phi) */
    const float sr = g->s * g->rel_cos - g->c * g->rel_sin;
    const float cr = g->c * g->rel_cos + g->s * g->rel_sin;
    const float rel = g->rel_amp_m * sr;
    const float reld = g->rel_amp_m * w * cr;
    const float reldd = -g->rel_amp_m * w * w * sr;

    memset(in, 0, sizeof *in);
    in->period_s = 1.0f / g->rate_hz;
    in->seq = g->seq;
    in->valid = true;
    in->accel_primary_mps2 = xdd + 0.02f * rand_unit(g);
    in->accel_aux_mps2 = (xdd + reldd) + 0.02f * rand_unit(g);
    in->lvdt_rel_m = rel + 2.0e-7f * rand_unit(g);
    in->disp_m = x;
    in->vel_mps = xd;
    in->relvel_mps = -reld; /* x' - xa' */

    g->seq++;
    g->f_hz += g->df_hz;
}
