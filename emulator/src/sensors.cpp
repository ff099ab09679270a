// satmd emulator: sensor model.
#include "satmd_emu/sensors.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "vec4.hpp"

namespace satmd::emu {

Biquad Biquad::butter_lowpass(double corner_hz, double rate_hz) {
    const double kPi = 3.14159265358979323846;
    const double K = std::tan(kPi * corner_hz / rate_hz);
    const double r2 = std::sqrt(2.0);
    const double norm = 1.0 / (1.0 + r2 * K + K * K);
    Biquad b;
    b.b0 = K * K * norm;
    b.b1 = 2.0 * b.b0;
    b.b2 = b.b0;
    b.a1 = 2.0 * (K * K - 1.0) * norm;
    b.a2 = (1.0 - r2 * K + K * K) * norm;
    return b;
}

Biquad Biquad::first_order_highpass(double corner_hz, double rate_hz) {
    const double kPi = 3.14159265358979323846;
    const double K = std::tan(kPi * corner_hz / rate_hz);
    Biquad b;
    b.b0 = 1.0 / (1.0 + K);
    b.b1 = -b.b0;
    b.a1 = (K - 1.0) / (1.0 + K);
    return b;
}

// std::mersenne_twister_engine<uint64_t, 64, 312, 156, 31, 0xb5026f5aa96619e9, 29,
// 0x5555555555555555, 17, 0x71d67fffeda60000, 37, 0xfff7eee000000000, 43, ...>'s
// _M_gen_rand and operator()'s tempering, for all 312 words at once (branch-free: the
// matrix term is a mask of y's low bit). A file-level function: clang takes target_clones
// only on a first declaration, and Mt64::refill is declared in the header.
__attribute__((target_clones("avx2", "default"))) static void mt64_refill(uint64_t *x, uint64_t *out) {
    constexpr size_t n = Mt64::kN, m = 156;
    constexpr uint64_t upper = ~uint64_t{0} << 31, lower = ~upper, a = 0xb5026f5aa96619e9ULL;
    for (size_t k = 0; k < n - m; ++k) {
        const uint64_t y = (x[k] & upper) | (x[k + 1] & lower);
        x[k] = x[k + m] ^ (y >> 1) ^ ((uint64_t{0} - (y & 1)) & a);
    }
    for (size_t k = n - m; k < n - 1; ++k) {
        const uint64_t y = (x[k] & upper) | (x[k + 1] & lower);
        x[k] = x[k - (n - m)] ^ (y >> 1) ^ ((uint64_t{0} - (y & 1)) & a);
    }
    const uint64_t y = (x[n - 1] & upper) | (x[0] & lower);
    x[n - 1] = x[m - 1] ^ (y >> 1) ^ ((uint64_t{0} - (y & 1)) & a);
    for (size_t k = 0; k < n; ++k) {
        uint64_t z = x[k];
        z ^= (z >> 29) & 0x5555555555555555ULL;
        z ^= (z << 17) & 0x71d67fffeda60000ULL;
        z ^= (z << 37) & 0xfff7eee000000000ULL;
        z ^= z >> 43;
        out[k] = z;
    }
}

void Mt64::refill() {
    mt64_refill(x_, out_);
    p_ = 0;
}

namespace {
// the normal draws with an AVX2 clone chosen at run time (vec4.hpp)
using vec4::v4d;
using vec4::v4i;
using vec4::v4u;

// Gauss01::uniform of 4 words: (double)w * 2^-64, below 1. (double)w as the sum of its
// exact halves, hi 2^32 + lo (each half exact through the 2^52 bias; the one rounding of
// the sum is the conversion's own), the power of two exact.
[[gnu::always_inline]] inline v4d uniform4(v4u w) {
    const v4u bias = v4u{} + 0x4330000000000000ULL; // 2^52 as a double's bits
    const v4d hi = (v4d)((w >> 32) | bias) - 0x1p52, lo = (v4d)((w & 0xffffffffULL) | bias) - 0x1p52;
    const v4d u = (hi * 0x1p32 + lo) * 0x1p-64;
    return u >= 1.0 ? v4d{} + 0x1.fffffffffffffp-1 : u;
}

// One block of 312 words: the normals of its accepted attempts, in Gauss01's order (the
// pair's y * mult, then its x * mult); returns how many (even, at most 312)
SATMD_CLONES int gauss_block(const uint64_t *w, double *out) {
    constexpr int kPairs = static_cast<int>(Mt64::kN / 2); // 156 = 39 x 4
    alignas(32) double ax[kPairs + 4], ay[kPairs + 4], ar[kPairs + 4], al[kPairs + 4];
    int n = 0;
    for (int k = 0; k < kPairs; k += 4) {
        v4u w0, w1;
        std::memcpy(&w0, w + 2 * k, sizeof w0);
        std::memcpy(&w1, w + 2 * k + 4, sizeof w1);
        const v4d x = 2.0 * uniform4(__builtin_shufflevector(w0, w1, 0, 2, 4, 6)) - 1.0;
        const v4d y = 2.0 * uniform4(__builtin_shufflevector(w0, w1, 1, 3, 5, 7)) - 1.0;
        const v4d r2 = x * x + y * y;
        const v4i keep = ~((r2 > 1.0) | (r2 == 0.0)); // Gauss01's loop ends on these
        for (int j = 0; j < 4; ++j) {
            ax[n] = x[j], ay[n] = y[j], ar[n] = r2[j];
            n += static_cast<int>(keep[j] & 1);
        }
    }
    for (int i = 0; i < n; ++i) al[i] = std::log(ar[i]);
    for (int i = n; i < ((n + 1) & ~1); ++i) al[i] = 0.0, ar[i] = 1.0, ax[i] = ay[i] = 0.0; // unused
    for (int i = 0; i < n; i += 2) {
#if defined(__SSE2__)
        const __m128d l = _mm_loadu_pd(al + i), r = _mm_loadu_pd(ar + i);
        const __m128d q = _mm_div_pd(_mm_mul_pd(_mm_set1_pd(-2.0), l), r);
        double m[2];
        _mm_storeu_pd(m, _mm_sqrt_pd(q));
#else
        const double m[2] = {std::sqrt(-2 * al[i] / ar[i]), std::sqrt(-2 * al[i + 1] / ar[i + 1])};
#endif
        for (int j = 0; j < 2; ++j) {
            out[2 * (i + j)] = ay[i + j] * m[j] * 1.0 + 0.0;
            out[2 * (i + j) + 1] = ax[i + j] * m[j] * 1.0 + 0.0;
        }
    }
    return 2 * n;
}
} // namespace

void GaussStream::refill() {
    n_ = gauss_block(g_.next_block(), v_);
    p_ = 0;
}

AdcChannel::AdcChannel(double range_, int bits) : range(range_) {
    step = bits > 0 ? 2.0 * range_ / std::ldexp(1.0, bits) : 0.0;
}

double AdcChannel::convert(double x, uint64_t &clipped) const {
    if (step <= 0) return x;
    // codes -2^(b-1) .. 2^(b-1)-1, mid-tread
    const double lo = -range, hi = range - step;
    double v = round_half_away(x / step) * step;
    if (v < lo) {
        v = lo;
        ++clipped;
    } else if (v > hi) {
        v = hi;
        ++clipped;
    }
    return v;
}

SensorModel::SensorModel(const SensorConfig &c, double sim_rate_hz, uint64_t seed)
    : c_(c), hp_on_(c.accel_hp_hz > 0),
      hp_table_(hp_on_ ? Biquad::first_order_highpass(c.accel_hp_hz, sim_rate_hz) : Biquad{}), hp_aux_(hp_table_),
      hp_arm_(hp_table_), lp_table_(Biquad::butter_lowpass(c.accel_lp_hz, sim_rate_hz)), lp_aux_(lp_table_),
      lp_arm_(lp_table_), adc_acc_(c.accel_range_mps2, c.adc_bits), adc_arm_(c.armature_range_mps2, c.adc_bits),
      adc_lvdt_table_(c.lvdt_table_range_m, c.adc_bits), adc_lvdt_aux_(c.lvdt_aux_range_m, c.adc_bits),
      gauss_drift_(seed ^ 0x6472696674ULL), gauss_(seed) {}

void SensorModel::offsets(double period_s, double out[3]) {
    const double sign[3] = {1.0, -1.0, 1.0}; // table, auxiliary, armature
    for (int i = 0; i < 3; ++i) out[i] = sign[i] * c_.accel_bias_mps2;
    if (c_.accel_drift_mps2 <= 0) return;
    if (period_s != drift_dt_) {
        drift_dt_ = period_s;
        for (auto &g : drift_) g.setup(c_.accel_drift_mps2, c_.accel_drift_tau_s, period_s);
    }
    for (int i = 0; i < 3; ++i) {
        out[i] += drift_[i].d;
        drift_[i].d = drift_[i].a * drift_[i].d + drift_[i].gain * gauss_drift_();
    }
}

void SensorModel::draws(double period_s, SampleDraws &d) {
    const double an = c_.accel_noise_mps2, ln = c_.lvdt_noise_m;
    offsets(period_s, d.off);
    // the noise generator's order: table, auxiliary, armature, the two LVDTs
    d.noise[0] = noise(an);
    d.noise[1] = noise(an);
    d.noise[2] = noise(an);
    d.noise[3] = noise(ln);
    d.noise[4] = noise(ln);
}

SensorFrame SensorModel::frame(const RigState &s, double t_s, int64_t seq, double period_s, const double conv[5],
                               uint64_t clipped) {
    SensorFrame f{};
    f.seq = seq;
    f.t_s = t_s;
    f.period_s = static_cast<float>(period_s);
    counters_.clipped += clipped;
    f.accel_primary_mps2 = static_cast<float>(conv[0]);
    f.accel_aux_mps2 = static_cast<float>(conv[1]);
    if (c_.accel_dead != DeadChannel::None && t_s >= c_.accel_dead_at_s) {
        const float v = c_.accel_dead_reads == DeadReads::Zero  ? 0.0f
                        : c_.accel_dead_reads == DeadReads::NaN ? std::numeric_limits<float>::quiet_NaN()
                                                                : static_cast<float>(-c_.accel_range_mps2);
        (c_.accel_dead == DeadChannel::Table ? f.accel_primary_mps2 : f.accel_aux_mps2) = v;
        ++counters_.dead;
    }
    const double arm = conv[2];
    f.accel_shaker_mps2 = static_cast<float>(arm);
    f.force_N = static_cast<float>(c_.armature_mass_kg * arm);
    f.lvdt_primary_m = static_cast<float>(conv[3]);
    f.lvdt_rel_m = static_cast<float>(conv[4]);
    f.disp_m = static_cast<float>(s.q[0]);
    f.vel_mps = static_cast<float>(s.q[1]);
    f.relvel_mps = static_cast<float>(s.q[1] - s.q[3]);
    ++counters_.samples;
    return f;
}

SensorFrame SensorModel::sample(const RigState &s, double t_s, int64_t seq, double period_s) {
    SampleDraws d;
    draws(period_s, d);
    double in[5];
    inputs(s.q[0], s.q[2], d, in);
    double conv[5];
    uint64_t clip = 0;
    for (int c = 0; c < 5; ++c) conv[c] = adc(c).convert(in[c], clip);
    return frame(s, t_s, seq, period_s, conv, clip);
}

} // namespace satmd::emu
