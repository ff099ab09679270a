/*
 * satmd firmware core: portable float math.
 *
 * The Cortex-M image must compute the same bits as the host build, so the
 * core never calls libm's transcendental functions (their implementations
 * differ between glibc and newlib). These are written with float operations
 * only (add, mul, and the IEEE-exact fabsf), a Cody-Waite range reduction and
 * fixed polynomials, evaluated in a fixed order; compiled with
 * -ffp-contract=off every IEEE-754 single-precision machine gives identical
 * results.
 *
 * Accuracy (measured by tests/core against double-precision libm):
 *   ctl_sinf, ctl_cosf: |x| <= 1e4 rad, absolute error <= 1.5e-7 (measured 9e-8)
 *   ctl_tanf:           0 < x <= 0.45 pi, relative error <= 3e-7 (measured 2.2e-7);
 *                       |x| <= 1e3 with |cos x| >= 0.1, error <= 3e-7 max(1, |tan x|)
 *   ctl_expf:           -87 <= x <= 88, relative error <= 1.5e-7 (measured 7.5e-8)
 * Outside the documented domain the result stays finite for finite input
 * (trig: accuracy degrades gracefully), NaN in gives NaN out.
 */
#ifndef SATMD_CTL_MATH_H
#define SATMD_CTL_MATH_H

#ifdef __cplusplus
extern "C" {
#endif

#define CTL_PI_F 3.14159265358979323846f

float ctl_sinf(float x);
float ctl_cosf(float x);
/* sine and cosine of the same argument, one range reduction */
void ctl_sincosf(float x, float *s, float *c);
float ctl_tanf(float x);
float ctl_expf(float x);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_MATH_H */
