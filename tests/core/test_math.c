/*
 * Portable float math (ctl_math.h) against double-precision libm (used here
 * in the test only), and determinism properties the target relies on.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "satmd/ctl_math.h"

static uint32_t bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* float grid over [lo, hi] with n points (exactly representable inputs) */
static float grid(double lo, double hi, int i, int n)
{
    return (float)(lo + (hi - lo) * i / (n - 1));
}

static void test_sin_cos_accuracy(void **state)
{
    (void)state;
    const double ranges[3][2] = {{-3.2, 3.2}, {-100.0, 100.0}, {-1.0e4, 1.0e4}};
    for (int r = 0; r < 3; ++r) {
        double es = 0.0, ec = 0.0;
        const int n = 200001;
        for (int i = 0; i < n; ++i) {
            const float x = grid(ranges[r][0], ranges[r][1], i, n);
            es = fmax(es, fabs((double)ctl_sinf(x) - sin((double)x)));
            ec = fmax(ec, fabs((double)ctl_cosf(x) - cos((double)x)));
        }
        print_message("|x| <= %g: max abs error sin %.3e cos %.3e\n", ranges[r][1], es, ec);
        assert_true(es <= 1.5e-7);
        assert_true(ec <= 1.5e-7);
    }
}

static void test_tan_accuracy(void **state)
{
    (void)state;
    /* prewarping uses tan(pi fc / fs) with fc / fs in (0, 0.45) */
    double e = 0.0;
    const int n = 100001;
    for (int i = 1; i < n; ++i) {
        const float x = grid(0.0, 0.45 * 3.14159265358979, i, n);
        const double ref = tan((double)x);
        e = fmax(e, fabs((double)ctl_tanf(x) / ref - 1.0));
    }
    print_message("0 < x <= 0.45 pi: max rel error tan %.3e\n", e);
    assert_true(e <= 3e-7);
    /* general arguments away from the poles */
    e = 0.0;
    for (int i = 0; i < n; ++i) {
        const float x = grid(-1000.0, 1000.0, i, n);
        const double ref = tan((double)x);
        if (fabs(cos((double)x)) < 0.1) {
            continue;
        }
        e = fmax(e, fabs((double)ctl_tanf(x) - ref) / fmax(1.0, fabs(ref)));
    }
    print_message("|x| <= 1000, |cos x| >= 0.1: max error tan %.3e\n", e);
    assert_true(e <= 3e-7);
}

static void test_exp_accuracy(void **state)
{
    (void)state;
    double e = 0.0;
    const int n = 200001;
    for (int i = 0; i < n; ++i) {
        const float x = grid(-87.0, 88.0, i, n);
        e = fmax(e, fabs((double)ctl_expf(x) / exp((double)x) - 1.0));
    }
    print_message("-87 <= x <= 88: max rel error exp %.3e\n", e);
    assert_true(e <= 1.5e-7);
    assert_true(ctl_expf(0.0f) == 1.0f);
    assert_true(isinf(ctl_expf(100.0f)));
    assert_true(ctl_expf(-200.0f) == 0.0f);
    assert_true(isnan(ctl_expf(NAN)));
}

static void test_special_values(void **state)
{
    (void)state;
    assert_true(ctl_sinf(0.0f) == 0.0f);
    assert_true(ctl_cosf(0.0f) == 1.0f);
    assert_true(isnan(ctl_sinf(NAN)));
    assert_true(isnan(ctl_cosf(INFINITY)));
    assert_true(isnan(ctl_tanf(-INFINITY)));
    /* finite (if meaningless) far outside the domain */
    assert_true(isfinite(ctl_sinf(3.0e9f)));
    assert_true(isfinite(ctl_cosf(-3.0e38f)));
}

/* sin is odd and cos even bit for bit (the reduction is symmetric), and the
 * same argument always gives the same bits (no hidden state). */
static void test_determinism(void **state)
{
    (void)state;
    uint32_t h = 2166136261u; /* FNV-1a over the outputs */
    for (int i = 0; i < 20000; ++i) {
        const float x = grid(0.0, 500.0, i, 20000);
        const float s = ctl_sinf(x), c = ctl_cosf(x);
        assert_int_equal(bits(ctl_sinf(-x)), bits(-s));
        assert_int_equal(bits(ctl_cosf(-x)), bits(c));
        float s2, c2;
        ctl_sincosf(x, &s2, &c2);
        assert_int_equal(bits(s2), bits(s));
        assert_int_equal(bits(c2), bits(c));
        h = (h ^ bits(s)) * 16777619u;
        h = (h ^ bits(c)) * 16777619u;
    }
    uint32_t h2 = 2166136261u;
    for (int i = 0; i < 20000; ++i) {
        const float x = grid(0.0, 500.0, i, 20000);
        h2 = (h2 ^ bits(ctl_sinf(x))) * 16777619u;
        h2 = (h2 ^ bits(ctl_cosf(x))) * 16777619u;
    }
    print_message("sin/cos hash over 20000 points: %08x\n", (unsigned)h);
    assert_int_equal(h, h2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sin_cos_accuracy),
        cmocka_unit_test(test_tan_accuracy),
        cmocka_unit_test(test_exp_accuracy),
        cmocka_unit_test(test_special_values),
        cmocka_unit_test(test_determinism),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
