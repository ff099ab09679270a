/*
 * satmd firmware core: sample validation and gap filling. See
 * satmd/ctl_input.h.
 */
#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl_input.h"
#include "satmd/ctl_types.h"

void ctl_input_derive(ctl_input_derived_t *d, const ctl_config_t *cfg)
{
    d->period_nom_s = 1.0f / cfg->rate_hz;
    /* 0 = off: the runs stay 0, below the limit 1 */
    d->stuck_limit = (cfg->stuck_limit == 0u) ? 1u : cfg->stuck_limit;
    d->stuck_inc = (cfg->stuck_limit == 0u) ? (uint32_t)0u : (uint32_t)1u;
}

void ctl_input_reset(ctl_input_state_t *s)
{
    s->bad_run = 0u;
    s->have_prev = false;
    s->have_prev2 = false;
    s->stuck_run = 0u;
    s->stuck_run_aux = 0u;
    s->accel_prev_mps2 = 0.0f;
    s->accel_aux_prev_mps2 = 0.0f;
    s->accel_prev2_mps2 = 0.0f;
    s->accel_aux_prev2_mps2 = 0.0f;
}

void ctl_input_interpolate(const ctl_config_t *c, const ctl_input_state_t *s, float a,
                           float a_aux, const ctl_gap_t *gap, ctl_fill_t *fill)
{
    const float g = (float)gap->gap;
    for (uint32_t k = 1u; k <= gap->fill; ++k) {
        /* Lagrange weights at t = k on the nodes t = -1, 0, g (quadratic
         * through the two good samples before the gap and this one), or
         * linear between the last good sample and this one */
        const float kf = (float)k;
        float w2 = 0.0f;
        float w0;
        float wg;
        if (s->have_prev2) {
            w2 = (kf * (kf - g)) / (1.0f + g);
            w0 = -((kf + 1.0f) * (kf - g)) / g;
            wg = ((kf + 1.0f) * kf) / ((g + 1.0f) * g);
        } else {
            w0 = 1.0f - kf / g;
            wg = kf / g;
        }
        fill->accel_mps2[k - 1u] = (w2 * s->accel_prev2_mps2 + w0 * s->accel_prev_mps2) + wg * a;
        if (c->relvel_src == CTL_RELVEL_ACCEL) {
            fill->accel_aux_mps2[k - 1u] =
                (w2 * s->accel_aux_prev2_mps2 + w0 * s->accel_aux_prev_mps2) + wg * a_aux;
        }
    }
}
