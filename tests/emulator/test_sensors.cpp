// Sensor model: charge-amplifier low-pass, ADC quantisation and clipping, noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <vector>

#include "helpers.hpp"
#include "satmd_emu/sensors.hpp"

using namespace satmd::emu;
using namespace satmd::emu::test;

namespace {

SensorConfig sensors(int bits, double noise = 0) {
    RigConfig rc = config("fw-davbg", {"sensors.adc_bits=" + std::to_string(bits),
                                       "sensors.accel_noise_mps2=" + std::to_string(noise)});
    return rc.sensors;
}

// Amplitude of the table accelerometer channel for a unit sine at f_hz.
double lp_gain(double f_hz) {
    const double rate = 20000;
    SensorModel sm(sensors(0), rate, 1);
    RigState s;
    double a = 0, b = 0;
    const int n_settle = 20000, n_meas = 40000; // 2 s of 1 Hz multiples
    for (int n = 0; n < n_settle + n_meas; ++n) {
        const double t = n / rate;
        const double u = std::sin(2 * M_PI * f_hz * t);
        sm.update(u, 0, 0);
        if (n >= n_settle) {
            const SensorFrame fr = sm.sample(s, t, n, 1 / rate);
            a += fr.accel_primary_mps2 * std::cos(2 * M_PI * f_hz * t);
            b += fr.accel_primary_mps2 * std::sin(2 * M_PI * f_hz * t);
        }
    }
    return 2 * std::hypot(a, b) / n_meas;
}

} // namespace

TEST(Sensors, ChargeAmpLowPassMinus3dBAt100Hz) {
    EXPECT_NEAR(lp_gain(100), 1 / std::sqrt(2.0), 2e-3);
    EXPECT_NEAR(lp_gain(10), 1.0, 1e-3);   // 2nd-order Butterworth: flat below the corner
    EXPECT_NEAR(lp_gain(23), 1.0, 2e-3);
    EXPECT_NEAR(lp_gain(400), 1.0 / 16.03, 2e-3); // -24 dB at 2 octaves
}

TEST(Sensors, AdcStepIsRangeOver2PowBitsAndClips) {
    SensorConfig c = sensors(16);
    SensorModel sm(c, 20000, 1);
    RigState s;
    const double step_lvdt = 2 * c.lvdt_aux_range_m / 65536.0; // 2.5 mm class: 76.3 nm
    EXPECT_NEAR(step_lvdt, 7.62939453125e-8, 1e-18);
    std::set<long long> codes;
    for (int i = 0; i < 1000; ++i) {
        s.q << 0, 0, i * 1.3e-9, 0; // aux relative displacement ramp 0 .. 1.3 um
        const SensorFrame f = sm.sample(s, 0, i, 0.002);
        const double code = f.lvdt_rel_m / step_lvdt;
        EXPECT_NEAR(code, std::round(code), 1e-3) << i; // on the grid (float of the grid value)
        EXPECT_LE(std::fabs(f.lvdt_rel_m - i * 1.3e-9), 0.5 * step_lvdt * 1.001);
        codes.insert(std::llround(code));
    }
    EXPECT_EQ(codes.size(), 18u); // 1.3 um / 76.3 nm + 1
    EXPECT_EQ(sm.counters().clipped, 0u);
    s.q << 0, 0, 3e-3, 0; // beyond the +-2.5 mm range
    const SensorFrame f = sm.sample(s, 0, 0, 0.002);
    EXPECT_NEAR(f.lvdt_rel_m, 2.5e-3 - step_lvdt, 1e-9);
    EXPECT_EQ(sm.counters().clipped, 1u);
    // 0 bits: no quantisation
    SensorModel raw(sensors(0), 20000, 1);
    s.q << 1.234567e-4, 0, 0, 0;
    EXPECT_FLOAT_EQ(raw.sample(s, 0, 0, 0.002).lvdt_primary_m, 1.234567e-4f);
}

TEST(Sensors, NoiseIsSeededWithTheStatedRms) {
    auto stats = [](uint64_t seed) {
        SensorModel sm(sensors(0, 0.05), 20000, seed);
        RigState s;
        double sum2 = 0;
        std::vector<float> first;
        for (int i = 0; i < 20000; ++i) {
            const SensorFrame f = sm.sample(s, 0, i, 0.002);
            sum2 += f.accel_aux_mps2 * f.accel_aux_mps2;
            if (i < 5) first.push_back(f.accel_aux_mps2);
        }
        return std::make_pair(std::sqrt(sum2 / 20000), first);
    };
    const auto a = stats(7), b = stats(7), c = stats(8);
    EXPECT_NEAR(a.first, 0.05, 0.05 * 0.03);
    EXPECT_EQ(a.second, b.second); // same seed, same noise
    EXPECT_NE(a.second, c.second);
}

namespace {

SensorConfig realistic(const std::vector<std::string> &extra) {
    std::vector<std::string> sets = {"sensors.adc_bits=0"};
    sets.insert(sets.end(), extra.begin(), extra.end());
    return config("fw-auto", sets).sensors;
}

// n samples of the table and auxiliary accelerometer channels at 500 Hz for
// a standing rig (10 integration steps of 5 kHz per sample)
void standing(SensorModel &sm, size_t n, std::vector<double> &table, std::vector<double> &aux) {
    RigState s;
    for (size_t k = 0; k < n; ++k) {
        for (int i = 0; i < 10; ++i) sm.update(0, 0, 0);
        const SensorFrame f = sm.sample(s, k * 0.002, static_cast<int64_t>(k), 0.002);
        table.push_back(f.accel_primary_mps2);
        aux.push_back(f.accel_aux_mps2);
    }
}

double mean(const std::vector<double> &v) {
    double s = 0;
    for (double x : v) s += x;
    return s / v.size();
}

double stdev(const std::vector<double> &v) {
    const double m = mean(v);
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / v.size());
}

double autocorr(const std::vector<double> &v, size_t lag) {
    const double m = mean(v), var = stdev(v) * stdev(v);
    double s = 0;
    for (size_t i = 0; i + lag < v.size(); ++i) s += (v[i] - m) * (v[i + lag] - m);
    return s / (v.size() - lag) / var;
}

} // namespace

TEST(Sensors, RealisticPresetIsOffForTheOtherModels) {
    for (const char *m : {"fw-davbg", "ref-op", "fw-passive"}) {
        const SensorConfig c = config(m, {}).sensors;
        EXPECT_EQ(c.accel_hp_hz + c.accel_noise_mps2 + c.accel_bias_mps2 + c.accel_drift_mps2 + c.lvdt_noise_m, 0.0) << m;
    }
    const SensorConfig a = config("fw-auto", {}).sensors;
    EXPECT_EQ(a.accel_hp_hz, 0.5);
    EXPECT_EQ(a.accel_noise_mps2, 0.005);
    EXPECT_EQ(a.accel_bias_mps2, 0.05);
    EXPECT_EQ(a.accel_drift_mps2, 0.02);
    EXPECT_EQ(a.adc_bits, 16);
}

TEST(Sensors, NoiseAndBiasHaveTheirStatistics) {
    SensorModel sm(realistic({"sensors.accel_drift_mps2=0", "sensors.accel_noise_mps2=0.01",
                              "sensors.accel_bias_mps2=0.3"}),
                   5000, 7);
    std::vector<double> t, a;
    standing(sm, 100000, t, a);
    EXPECT_NEAR(mean(t), 0.3, 3 * 0.01 / std::sqrt(1e5) + 1e-6);
    EXPECT_NEAR(mean(a), -0.3, 3 * 0.01 / std::sqrt(1e5) + 1e-6); // opposite on the auxiliary mass
    EXPECT_NEAR(stdev(t), 0.01, 0.01 * 0.02);
    EXPECT_NEAR(stdev(a), 0.01, 0.01 * 0.02);
    EXPECT_LT(std::fabs(autocorr(t, 1)), 0.02); // white
}

TEST(Sensors, DriftIsGaussMarkovWithItsRmsAndTime) {
    // tau 0.1 s = 50 samples; 4000 correlation times
    SensorModel sm(realistic({"sensors.accel_noise_mps2=0", "sensors.accel_bias_mps2=0",
                              "sensors.accel_drift_mps2=0.02", "sensors.accel_drift_tau_s=0.1"}),
                   5000, 3);
    std::vector<double> t, a;
    standing(sm, 200000, t, a);
    EXPECT_NEAR(stdev(t), 0.02, 0.02 * 0.05);
    EXPECT_NEAR(stdev(a), 0.02, 0.02 * 0.05);
    EXPECT_NEAR(autocorr(t, 50), std::exp(-1.0), 0.05);
    EXPECT_NEAR(autocorr(t, 1), std::exp(-0.02), 0.01);
    // each channel its own process
    double c = 0;
    for (size_t i = 0; i < t.size(); ++i) c += t[i] * a[i];
    EXPECT_LT(std::fabs(c / t.size()) / (stdev(t) * stdev(a)), 0.1);
    // seeded: the same seed, the same drift
    SensorModel again(realistic({"sensors.accel_noise_mps2=0", "sensors.accel_bias_mps2=0",
                                 "sensors.accel_drift_mps2=0.02", "sensors.accel_drift_tau_s=0.1"}),
                      5000, 3);
    std::vector<double> t2, a2;
    standing(again, 1000, t2, a2);
    for (size_t i = 0; i < 1000; ++i) ASSERT_EQ(t2[i], t[i]);
}

TEST(Sensors, ChargeAmpHighPassBlocksDcAndLeadsAtResonance) {
    const double rate = 20000;
    const SensorConfig c = realistic({"sensors.accel_noise_mps2=0", "sensors.accel_bias_mps2=0",
                                      "sensors.accel_drift_mps2=0"});
    // a constant 1 m/s^2 decays with the corner's time constant 1 / (2 pi 0.5 Hz)
    SensorModel dc(c, rate, 1);
    RigState s;
    double at_tau = 0, at_5tau = 0;
    const double tau = 1 / (2 * M_PI * 0.5);
    for (int n = 1; n <= static_cast<int>(5 * tau * rate); ++n) {
        dc.update(1, 0, 0);
        if (n == static_cast<int>(tau * rate)) at_tau = dc.sample(s, 0, 0, 1 / rate).accel_primary_mps2;
    }
    at_5tau = dc.sample(s, 0, 0, 1 / rate).accel_primary_mps2;
    EXPECT_NEAR(at_tau, std::exp(-1.0), 0.01);
    EXPECT_LT(std::fabs(at_5tau), 0.01);
    // at 23 Hz: a lead of atan(0.5 / 23) = 1.25 deg over the same chain without it
    auto phase = [&](const SensorConfig &cfg) {
        SensorModel sm(cfg, rate, 1);
        double re = 0, im = 0;
        for (int n = 0; n < 6 * 20000; ++n) {
            const double t = n / rate, w = 2 * M_PI * 23 * t;
            sm.update(std::sin(w), 0, 0);
            if (n < 4 * 20000) continue;
            const double y = sm.sample(s, t, n, 1 / rate).accel_primary_mps2;
            re += y * std::sin(w);
            im += y * std::cos(w);
        }
        return std::atan2(im, re) * 180 / M_PI;
    };
    SensorConfig no_hp = c;
    no_hp.accel_hp_hz = 0;
    EXPECT_NEAR(phase(c) - phase(no_hp), std::atan(0.5 / 23) * 180 / M_PI, 0.05);
}

TEST(Sensors, HighPassCornerCheckedAgainstTheLowPass) {
    try {
        config("fw-auto", {"sensors.accel_hp_hz=60"});
        FAIL() << "accepted";
    } catch (const ConfigError &e) {
        EXPECT_STREQ(e.what(), "sensors.accel_hp_hz=60: out of range [0, 50) for sensors.accel_lp_hz=100 (0 = no high-pass)");
    }
}

// The sensors' own normal draw and rounding give the standard library's numbers bit for bit
// (SensorModel's noise and drift, AdcChannel::convert: every run's trace depends on them).
TEST(Sensors, Gauss01IsNormalDistributionBitForBit) {
    size_t mismatches = 0, n = 0;
    for (const uint64_t seed : {1ull, 42ull, 0x6472696674ull, 123456789ull}) {
        std::mt19937_64 g1(seed), g2(seed);
        std::normal_distribution<double> ref{0.0, 1.0};
        Gauss01 mine;
        for (int i = 0; i < 1000000; ++i, ++n) {
            const double a = ref(g1), b = mine(g2);
            mismatches += std::memcmp(&a, &b, sizeof a) != 0;
        }
    }
    EXPECT_EQ(mismatches, 0u) << n << " draws";
}

// The sensors' engine (Mt64, block-tempered) is std::mt19937_64 word for word, across
// many refills, and so are the normal draws on it.
TEST(Sensors, Mt64IsStdMt19937_64WordForWord) {
    size_t mismatches = 0, n = 0;
    for (const uint64_t seed : {0ull, 1ull, 42ull, 0x6472696674ull, 0xffffffffffffffffull}) {
        std::mt19937_64 ref(seed);
        Mt64 mine(seed);
        for (int i = 0; i < 200000; ++i, ++n) mismatches += ref() != mine();
        std::mt19937_64 g1(seed);
        Mt64 g2(seed);
        Gauss01 a, b;
        for (int i = 0; i < 100000; ++i, ++n) {
            const double x = a(g1), y = b(g2);
            mismatches += std::memcmp(&x, &y, sizeof x) != 0;
        }
    }
    EXPECT_EQ(mismatches, 0u) << n << " draws";
}

// The sensors' streams (GaussStream: a block of words at a time) are the standard
// library's normal draws on std::mt19937_64, number for number, across many blocks
TEST(Sensors, GaussStreamIsNormalDistributionBitForBit) {
    size_t mismatches = 0, n = 0;
    for (const uint64_t seed : {0ull, 1ull, 42ull, 0x6472696674ull, 123456789ull, 0xffffffffffffffffull}) {
        std::mt19937_64 g(seed);
        std::normal_distribution<double> ref{0.0, 1.0};
        GaussStream mine(seed);
        for (int i = 0; i < 1000000; ++i, ++n) {
            const double a = ref(g), b = mine();
            mismatches += std::memcmp(&a, &b, sizeof a) != 0;
        }
    }
    EXPECT_EQ(mismatches, 0u) << n << " draws";
}

TEST(Sensors, RoundHalfAwayIsStdRoundBitForBit) {
    std::vector<double> xs = {0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 0.49999999999999994, -0.49999999999999994,
                              0.3, -0.3, 4503599627370495.5, -4503599627370495.5, 0x1p52, -0x1p52, 0x1p60, 1e300,
                              -1e300, std::nextafter(0.5, 0.0), std::nextafter(-0.5, 0.0), 5e-324, -5e-324,
                              INFINITY, -INFINITY, NAN};
    std::mt19937_64 g(7);
    std::uniform_real_distribution<double> u(-40000.0, 40000.0);
    for (int i = 0; i < 1000000; ++i) xs.push_back(u(g));
    for (int i = 0; i < 100000; ++i) xs.push_back(std::floor(u(g)) + 0.5); // ties
    size_t mismatches = 0;
    for (const double x : xs) {
        const double a = std::round(x), b = round_half_away(x);
        mismatches += std::memcmp(&a, &b, sizeof a) != 0 && !(std::isnan(a) && std::isnan(b));
    }
    EXPECT_EQ(mismatches, 0u);
}
