/*
 * Cascaded biquads and their design (bilinear transform, prewarped).
 *
 * Notation: u = (1 - z^-1) / (1 + z^-1); the bilinear transform is
 * s = K u with K = wc / tan(wc T / 2), which maps the corner wc exactly.
 * Dividing every section by K^2 makes the design dimensionless in
 * t = tan(pi fc / fs), so the coefficients are well conditioned in float
 * even for corners far below the sampling rate.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl_filter.h"
#include "satmd/ctl_math.h"

float ctl_sos_step(ctl_sos_t *f, float x)
{
    float v = x * f->gain;
    for (uint8_t i = 0; i < f->n; ++i) {
        ctl_biquad_t *q = &f->sec[i];
        const float y = q->b0 * v + q->s1;
        q->s1 = (q->b1 * v - q->a1 * y) + q->s2;
        q->s2 = q->b2 * v - q->a2 * y;
        v = y;
    }
    return v;
}

void ctl_sos_reset(ctl_sos_t *f)
{
    for (uint8_t i = 0; i < CTL_SOS_MAX; ++i) {
        f->sec[i].s1 = 0.0f;
        f->sec[i].s2 = 0.0f;
    }
}

static void sos_clear(ctl_sos_t *f)
{
    f->n = 0;
    f->gain = 0.0f;
    for (uint8_t i = 0; i < CTL_SOS_MAX; ++i) {
        ctl_biquad_t *q = &f->sec[i];
        q->b0 = q->b1 = q->b2 = q->a1 = q->a2 = 0.0f;
        q->s1 = q->s2 = 0.0f;
    }
}

/* Butterworth damping of pair m (0-based) of an order-n prototype:
 * zeta = sin(pi (2m + 1) / (2n)). */
static float bw_zeta(uint8_t n, uint8_t m)
{
    const unsigned num = (2u * (unsigned)m) + 1u;
    const unsigned den = 2u * (unsigned)n;
    const float ang = CTL_PI_F * (float)num / (float)den;
    return ctl_sinf(ang);
}

/* Append a second-order section with denominator
 *   (s/wc)^2 + 2 zeta (s/wc) + 1  ->  (1+2zt+t^2) + (2t^2-2) z^-1 + (1-2zt+t^2) z^-2
 * and numerator (1 - z^-1)^nd (1 + z^-1)^(2 - nd), nd = 0..2, normalised
 * by a0. The caller accounts for the constant factors in the gain. */
static void add_pair(ctl_sos_t *f, float t, float zeta, uint8_t nd)
{
    ctl_biquad_t *q = &f->sec[f->n++];
    const float a0 = (1.0f + 2.0f * zeta * t) + t * t;
    const float inv = 1.0f / a0;
    q->a1 = (2.0f * t * t - 2.0f) * inv;
    q->a2 = ((1.0f - 2.0f * zeta * t) + t * t) * inv;
    switch (nd) {
    case 2u: q->b0 = inv; q->b1 = -2.0f * inv; q->b2 = inv; break;   /* (1-z^-1)^2 */
    case 1u: q->b0 = inv; q->b1 = 0.0f; q->b2 = -inv; break;          /* 1 - z^-2 */
    default: q->b0 = inv; q->b1 = 2.0f * inv; q->b2 = inv; break;     /* (1+z^-1)^2 */
    }
}

/* Append a first-order section with denominator (s/wc) + 1 ->
 * (1 + t) + (t - 1) z^-1 and numerator (1 - z^-1) (nd = 1) or (1 + z^-1). */
static void add_real(ctl_sos_t *f, float t, uint8_t nd)
{
    ctl_biquad_t *q = &f->sec[f->n++];
    const float inv = 1.0f / (1.0f + t);
    q->a1 = (t - 1.0f) * inv;
    q->a2 = 0.0f;
    q->b0 = inv;
    q->b1 = (nd != 0u) ? -inv : inv;
    q->b2 = 0.0f;
}

static bool args_ok(float corner_hz, float rate_hz)
{
    /* corner strictly inside (0, 0.45 fs): tan() stays well conditioned */
    return isfinite(corner_hz) && isfinite(rate_hz) && rate_hz > 0.0f &&
           corner_hz > 0.0f && corner_hz < 0.45f * rate_hz;
}

/* Zeros at DC kept per section (first order section first, if any), one
 * given up per integration, taken from the last sections first. */
static void dc_zeros(uint8_t zeros[CTL_SOS_MAX], uint8_t pairs, bool odd, uint8_t integrations)
{
    uint8_t nsec = 0;
    if (odd) {
        zeros[nsec++] = 1u;
    }
    for (uint8_t m = 0; m < pairs; ++m) {
        zeros[nsec++] = 2u;
    }
    uint8_t left = integrations;
    for (uint8_t i = nsec; i > 0u && left > 0u; --i) {
        while (zeros[i - 1u] > 0u && left > 0u) {
            zeros[i - 1u]--;
            left--;
        }
    }
}

/* The FIR section 1 - g (1 - z^-1)^2, g = k/12, after k integrations. */
static void add_gain_correction(ctl_sos_t *f, uint8_t integrations)
{
    ctl_biquad_t *q = &f->sec[f->n++];
    const float g = (float)integrations / 12.0f;
    q->b0 = 1.0f - g;
    q->b1 = 2.0f * g;
    q->b2 = -g;
    q->a1 = 0.0f;
    q->a2 = 0.0f;
}

/*
 * HP_n(s) / s^k. With p = s / wc the Butterworth high-pass is
 * p^n / B_n(p); dividing by s^k = wc^k p^k leaves p^(n-k) / B_n(p) / wc^k.
 * The factors of B_n become sections; each keeps some of the n - k zeros
 * at p = 0 (numerator (1 - z^-1)), the rest of its numerator degree becomes
 * (1 + z^-1) from the bilinear substitution (p = u / t). Each zero given
 * up leaves a factor t, so the overall gain is (t / wc)^k = K^-k.
 *
 * Section order: the sections keeping zeros at DC come first, so a constant
 * input (accelerometer bias) is blocked before it reaches an integrating
 * section; this keeps the internal states small.
 *
 * The trapezoidal rule integrates with exact -90 deg phase but its gain is
 * low by (wT/2)/tan(wT/2) ~ 1 - (wT)^2/12 per integration (1.6 % at 35 Hz
 * at 500 Hz). A final FIR section 1 - g (1 - z^-1)^2, g = k/12, cancels that
 * leading term; its own phase lag is about g (wT)^3 rad (0.8 deg at 35 Hz,
 * 500 Hz, k = 2). Together the filter matches the continuous transfer
 * function within 1 % / 1 deg up to fs/14.
 */
bool ctl_design_hp_integrator(ctl_sos_t *f, uint8_t order, uint8_t integrations,
                              float corner_hz, float rate_hz)
{
    if (f == NULL) {
        return false;
    }
    sos_clear(f);
    if (order < 1u || order > 6u || integrations > 2u || integrations > order ||
        !args_ok(corner_hz, rate_hz)) {
        return false;
    }
    const uint8_t pairs = (uint8_t)(order / 2u);
    const bool odd = (order % 2u) != 0u;
    const uint8_t need = (uint8_t)(pairs + (odd ? 1u : 0u) + (integrations > 0u ? 1u : 0u));
    if (need > CTL_SOS_MAX) {
        return false;
    }
    const float t = ctl_tanf(CTL_PI_F * corner_hz / rate_hz);
    const float wc = 2.0f * CTL_PI_F * corner_hz;

    uint8_t zeros[CTL_SOS_MAX];
    dc_zeros(zeros, pairs, odd, integrations);

    f->gain = 1.0f;
    uint8_t i = 0;
    if (odd) {
        add_real(f, t, zeros[i++]);
    }
    for (uint8_t m = 0; m < pairs; ++m) {
        add_pair(f, t, bw_zeta(order, m), zeros[i++]);
    }
    /* K^-k = (t / wc)^k */
    for (uint8_t k = 0; k < integrations; ++k) {
        f->gain *= t / wc;
    }
    if (integrations > 0u) {
        add_gain_correction(f, integrations);
    }
    return true;
}

bool ctl_design_lowpass(ctl_sos_t *f, uint8_t order, float corner_hz, float rate_hz)
{
    if (f == NULL) {
        return false;
    }
    sos_clear(f);
    if (order < 1u || order > 6u || !args_ok(corner_hz, rate_hz)) {
        return false;
    }
    const uint8_t pairs = (uint8_t)(order / 2u);
    const bool odd = (order % 2u) != 0u;
    if ((uint8_t)(pairs + (odd ? 1u : 0u)) > CTL_SOS_MAX) {
        return false;
    }
    const float t = ctl_tanf(CTL_PI_F * corner_hz / rate_hz);
    /* low-pass: 1 / B_n(p), p = u / t: multiply each section by t^deg */
    f->gain = 1.0f;
    if (odd) {
        add_real(f, t, 0u);
        f->gain *= t;
    }
    for (uint8_t m = 0; m < pairs; ++m) {
        add_pair(f, t, bw_zeta(order, m), 0u);
        f->gain *= t * t;
    }
    return true;
}
