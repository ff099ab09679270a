/* Portable float math for the core; see ctl_math.h for the contract. */
#include <math.h>
#include <stdint.h>

#include "satmd/ctl_math.h"

/* pi/2 split into three floats (sum within 6e-15 of pi/2). PIO2_1 has 8
 * significant bits and PIO2_2 10, so k * PIO2_1 and k * PIO2_2 are exact
 * for |k| < 2^13 (|x| < ~1.3e4): Cody-Waite reduction without extra
 * precision. */
#define PIO2_1 1.5703125f               /* 8 significant bits */
#define PIO2_2 4.8351287841796875e-4f   /* next 10 bits */
#define PIO2_3 3.1391647326017846e-7f   /* remainder, rounded to float */
#define TWO_OVER_PI 0.636619772367581343f

/* Taylor polynomials on |r| <= pi/4: truncation error < 1e-11 (sin,
 * degree 11) and < 1e-12 (cos, degree 12), far below float rounding. */
static float sin_poly(float r)
{
    const float r2 = r * r;
    float p = -2.50521083854417188e-8f;   /* -1/11! */
    p = p * r2 + 2.75573192239858907e-6f;  /*  1/9!  */
    p = p * r2 - 1.98412698412698413e-4f;  /* -1/7!  */
    p = p * r2 + 8.33333333333333333e-3f;  /*  1/5!  */
    p = p * r2 - 1.66666666666666667e-1f;  /* -1/3!  */
    return r + r * (r2 * p);
}

static float cos_poly(float r)
{
    const float r2 = r * r;
    float p = 2.08767569878680990e-9f;    /*  1/12! */
    p = p * r2 - 2.75573192239858907e-7f;  /* -1/10! */
    p = p * r2 + 2.48015873015873016e-5f;  /*  1/8!  */
    p = p * r2 - 1.38888888888888889e-3f;  /* -1/6!  */
    p = p * r2 + 4.16666666666666667e-2f;  /*  1/4!  */
    /* 1 - r2/2 + r2^2 p, with the large terms added last */
    const float h = 0.5f * r2;
    return (1.0f - h) + (r2 * r2 * p);
}

/* x = k pi/2 + r, |r| <= ~pi/4; returns k mod 4 */
static unsigned reduce_pio2(float x, float *r)
{
    float kf = x * TWO_OVER_PI;
    /* round half away from zero without lroundf (not needed: ties are
     * harmless, either neighbour gives |r| <= pi/4 + tiny) */
    kf = (kf >= 0.0f) ? (float)(int32_t)(kf + 0.5f) : (float)(int32_t)(kf - 0.5f);
    *r = ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3;
    const int32_t k = (int32_t)kf;
    return (unsigned)k & 3u;
}

void ctl_sincosf(float x, float *s, float *c)
{
    if (!isfinite(x)) {
        *s = x - x; /* NaN for NaN and +-Inf */
        *c = x - x;
        return;
    }
    /* keep k inside int32; far outside the documented domain the value is
     * not meaningful anyway, but it stays finite and deterministic */
    if (fabsf(x) > 1.0e9f) {
        x = 0.0f;
    }
    if (x == 0.0f) {
        *s = x; /* keeps the sign of zero: sin(-0) = -0 */
        *c = 1.0f;
        return;
    }
    float r;
    const unsigned q = reduce_pio2(x, &r);
    const float sr = sin_poly(r);
    const float cr = cos_poly(r);
    switch (q) {
    case 0u: *s = sr; *c = cr; break;
    case 1u: *s = cr; *c = -sr; break;
    case 2u: *s = -sr; *c = -cr; break;
    default: *s = -cr; *c = sr; break;
    }
}

float ctl_sinf(float x)
{
    float s;
    float c;
    ctl_sincosf(x, &s, &c);
    return s;
}

float ctl_cosf(float x)
{
    float s;
    float c;
    ctl_sincosf(x, &s, &c);
    return c;
}

float ctl_tanf(float x)
{
    float s;
    float c;
    ctl_sincosf(x, &s, &c);
    return s / c;
}

/* exp(x) = 2^k e^r, r = x - k ln2, |r| <= ln2/2. The scale 2^k is built
 * from the exponent bits through a union (well defined in C99). */
float ctl_expf(float x)
{
    if (x != x) {
        return x;
    }
    if (x > 88.72f) {
        return INFINITY;
    }
    if (x < -103.0f) {
        return 0.0f;
    }
    const float ln2_hi = 0.693145751953125f;        /* 16 significant bits */
    const float ln2_lo = 1.428606765330187045e-6f;
    const float inv_ln2 = 1.44269504088896341f;
    float kf = x * inv_ln2;
    kf = (kf >= 0.0f) ? (float)(int32_t)(kf + 0.5f) : (float)(int32_t)(kf - 0.5f);
    const float r = (x - kf * ln2_hi) - kf * ln2_lo;
    /* Taylor to degree 8 on |r| <= 0.347: truncation < 3e-9 */
    float p = 2.48015873015873016e-5f; /* 1/8! */
    p = p * r + 1.98412698412698413e-4f;
    p = p * r + 1.38888888888888889e-3f;
    p = p * r + 8.33333333333333333e-3f;
    p = p * r + 4.16666666666666667e-2f;
    p = p * r + 1.66666666666666667e-1f;
    p = p * r + 0.5f;
    const float er = 1.0f + (r + r * (r * p));
    int32_t k = (int32_t)kf;
    /* split the scale so each factor is a normal float (k may be -149..128) */
    float scale = 1.0f;
    union { float f; uint32_t u; } two_k;
    while (k > 127) { scale *= 2.0f; k -= 1; }
    while (k < -126) { scale *= 0.5f; k += 1; }
    const int32_t biased = k + 127; /* 1..254 after the loops above */
    two_k.u = (uint32_t)biased << 23;
    return (er * two_k.f) * scale;
}
