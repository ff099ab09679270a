/*
 * satmd firmware core: discrete filters (cascaded biquads, float).
 *
 * Designed once at start-up from corner frequencies with the core's own
 * portable math (ctl_math.h), so host and target compute identical
 * coefficients bit for bit.
 */
#ifndef SATMD_CTL_FILTER_H
#define SATMD_CTL_FILTER_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Sections per cascade: a 6th-order design, or a 4th-order high-pass
 * integrator plus its gain-correction section (see ctl_filter.c). */
#define CTL_SOS_MAX 4u

/* One second-order section, transposed direct form II:
 *   y = b0 x + s1;  s1 = b1 x - a1 y + s2;  s2 = b2 x - a2 y */
typedef struct {
    float b0;
    float b1;
    float b2;
    float a1;
    float a2;
    float s1;
    float s2;
} ctl_biquad_t;

typedef struct {
    uint8_t n;     /* sections in use */
    float gain;    /* overall gain applied at the input */
    ctl_biquad_t sec[CTL_SOS_MAX];
} ctl_sos_t;

float ctl_sos_step(ctl_sos_t *f, float x);
void ctl_sos_reset(ctl_sos_t *f);

/* Designs (bilinear transform, prewarped at the corner).
 * All return false on an invalid argument and leave *f cleared. */

/* Butterworth high-pass of order n (1..6) followed by k (0..2) integrations:
 * H(s) = HP_n(s) / s^k, requires n >= k. k=1: accel->velocity,
 * k=2: accel->displacement. For k > 0 a last FIR section corrects the
 * trapezoidal integrator's gain (needs ceil(n/2) + 1 <= CTL_SOS_MAX, i.e.
 * n <= 6 with CTL_SOS_MAX 4). Corner in (0, 0.45 rate). */
bool ctl_design_hp_integrator(ctl_sos_t *f, uint8_t order, uint8_t integrations,
                              float corner_hz, float rate_hz);

/* Butterworth low-pass of order n (1..6), corner in (0, 0.45 rate). */
bool ctl_design_lowpass(ctl_sos_t *f, uint8_t order, float corner_hz, float rate_hz);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_FILTER_H */
