// Sensor model: charge-amplifier low-pass, ADC quantisation and clipping, noise.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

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
