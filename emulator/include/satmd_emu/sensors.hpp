// satmd emulator: the rig's sensors (docs/physics.md, sensors).
//
// Accelerometers (table, auxiliary mass, shaker armature) through charge
// amplifiers modelled as an optional 1st-order high-pass (accel_hp_hz) and a
// 2nd-order Butterworth low-pass (-3 dB at accel_lp_hz), run at the
// integration rate, then an offset (constant bias + Gauss-Markov drift) and
// white noise; LVDTs (table to ground, auxiliary mass to table) unfiltered.
// Every channel is sampled by an ADC of adc_bits over +/- its range (step
// 2 range / 2^bits, clipped at the ends; clipped samples are counted). The
// noise and the drift are seeded, from separate generators.
#ifndef SATMD_EMU_SENSORS_HPP
#define SATMD_EMU_SENSORS_HPP

#include <cmath>
#include <cstdint>
#include <random>

#include "satmd_emu/config.hpp"
#include "satmd_emu/link.hpp"
#include "satmd_emu/physics.hpp"

namespace satmd::emu {

// Second-order section in transposed direct form II (double).
struct Biquad {
    double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
    double s1 = 0, s2 = 0;
    double step(double x) {
        const double y = b0 * x + s1;
        s1 = b1 * x - a1 * y + s2;
        s2 = b2 * x - a2 * y;
        return y;
    }
    // Butterworth low-pass, bilinear transform prewarped at the corner.
    static Biquad butter_lowpass(double corner_hz, double rate_hz);
    // 1st-order high-pass, bilinear transform prewarped at the corner.
    static Biquad first_order_highpass(double corner_hz, double rate_hz);
};

// A 1st-order Gauss-Markov process sampled every dt: d_{k+1} = a d_k +
// sigma sqrt(1 - a^2) w_k, a = exp(-dt / tau), d_0 = 0 (stationary RMS sigma).
struct GaussMarkov {
    double a = 0, gain = 0, d = 0;
    void setup(double sigma, double tau_s, double dt_s) {
        a = std::exp(-dt_s / tau_s);
        gain = sigma * std::sqrt(1.0 - a * a);
    }
};

// std::mt19937_64's numbers bit for bit (its seeding, twist and tempering, written out):
// the 312 words are twisted and tempered a block at a time in loops the compiler vectorises
// (an AVX2 clone where the CPU has it), not one tempering per call and the twist in
// libstdc++'s scalar loop. tests/emulator/test_sensors.cpp compares it with std::mt19937_64.
class Mt64 {
public:
    using result_type = uint64_t;
    static constexpr size_t kN = 312;
    explicit Mt64(uint64_t seed) {
        x_[0] = seed;
        for (size_t i = 1; i < kN; ++i) x_[i] = 6364136223846793005ULL * (x_[i - 1] ^ (x_[i - 1] >> 62)) + i;
    }
    uint64_t operator()() {
        if (p_ >= kN) refill();
        return out_[p_++];
    }
    static constexpr uint64_t min() { return 0; }
    static constexpr uint64_t max() { return ~uint64_t{0}; }
    // The next kN words at once, for a reader that takes whole blocks only (GaussStream):
    // valid when every word of the block before was taken (p_ == kN), as at the start
    const uint64_t *next_block() {
        refill();
        p_ = kN;
        return out_;
    }

private:
    void refill(); // sensors.cpp
    uint64_t x_[kN], out_[kN];
    size_t p_ = kN;
};

// One ADC channel: quantisation step and clipping.
// std::normal_distribution<double>{0, 1} on a std::mt19937_64, the same numbers bit for bit
// (libstdc++'s method, written out: Marsaglia's polar method, a pair per two uniforms, the
// second kept for the next draw; each uniform generate_canonical's (double)u64 / 2^64, the
// largest double below 1 where that rounds to 1), without generate_canonical's long double
// arithmetic. tests/emulator/test_sensors.cpp compares it with the standard library's.
class Gauss01 {
public:
    template <class G> // std::mt19937_64 or Mt64 (the same numbers)
    double operator()(G &g) {
        double r;
        if (saved_available_) {
            saved_available_ = false;
            r = saved_;
        } else {
            double x, y, r2;
            do {
                x = 2.0 * uniform(g) - 1.0;
                y = 2.0 * uniform(g) - 1.0;
                r2 = x * x + y * y;
            } while (r2 > 1.0 || r2 == 0.0);
            const double mult = std::sqrt(-2 * std::log(r2) / r2);
            saved_ = x * mult;
            saved_available_ = true;
            r = y * mult;
        }
        return r * 1.0 + 0.0; // stddev 1, mean 0, as the distribution applies them
    }

private:
    template <class G>
    static double uniform(G &g) {
        const double u = static_cast<double>(g()) * 0x1p-64; // exact: a power of two
        return u >= 1.0 ? 0x1.fffffffffffffp-1 : u;
    }
    double saved_ = 0;
    bool saved_available_ = false;
};

// Gauss01 on an Mt64 of the same seed, the same numbers bit for bit, a block of the
// generator's words at a time (sensors.cpp): each attempt of the polar method takes two
// words and a block holds 156 attempts whole, so the block's pairs are converted and tested
// side by side, the accepted ones' std::log taken one after the other and their
// multipliers (IEEE divide and square root) two at a time, and both normals of each pair
// stored in the order Gauss01 returns them. 104 -> ~35 instructions a draw (callgrind), the
// draws every sample of a run with noisy sensors takes (8 at each sample instant).
class GaussStream {
public:
    explicit GaussStream(uint64_t seed) : g_(seed) {}
    double operator()() {
        while (p_ == n_) refill(); // (a block with no accepted attempt: refill again)
        return v_[p_++];
    }

private:
    void refill(); // sensors.cpp
    Mt64 g_;
    double v_[Mt64::kN];
    int p_ = 0, n_ = 0;
};

// std::round (half away from zero) bit for bit, inline: the libm call was 1.5 % of a
// fw-auto run. |y| < 2^52: y - trunc(y) is exact; the sign of a zero result is y's.
inline double round_half_away(double y) {
    if (!(std::fabs(y) < 0x1p52)) return std::round(y); // large (already whole), inf, NaN
    double t = static_cast<double>(static_cast<int64_t>(y));
    const double d = y - t;
    if (d >= 0.5)
        t += 1.0;
    else if (d <= -0.5)
        t -= 1.0;
    return std::copysign(t, y);
}

struct AdcChannel {
    double range = 1, step = 0; // step 0: no quantisation
    AdcChannel() = default;
    AdcChannel(double range_, int bits);
    double convert(double x, uint64_t &clipped) const;
};

struct SensorCounters {
    uint64_t samples = 0;
    uint64_t clipped = 0; // channel samples clipped at the ADC range
    uint64_t dead = 0;    // samples read from a dead accelerometer channel (sensors.accel_dead)
};

class SensorModel {
public:
    SensorModel(const SensorConfig &c, double sim_rate_hz, uint64_t seed);
    // Feed the true accelerations at each integration step.
    void update(double acc_table_mps2, double acc_aux_mps2, double acc_armature_mps2) {
        if (hp_on_) {
            acc_table_mps2 = hp_table_.step(acc_table_mps2);
            acc_aux_mps2 = hp_aux_.step(acc_aux_mps2);
            acc_armature_mps2 = hp_arm_.step(acc_armature_mps2);
        }
        lp_table_out_ = lp_table_.step(acc_table_mps2);
        lp_aux_out_ = lp_aux_.step(acc_aux_mps2);
        lp_arm_out_ = lp_arm_.step(acc_armature_mps2);
    }
    // Take one sample of every channel: draws(), inputs(), each channel's adc(c).convert,
    // frame().
    SensorFrame sample(const RigState &s, double t_s, int64_t seq, double period_s);
    // The parts of sample(), for simulate_batch (sim_batch_impl.hpp), which converts the
    // channels of several runs side by side with the same operations. Channels in the
    // order: table, auxiliary and armature accelerometers, table LVDT, relative LVDT.
    struct SampleDraws {
        double off[3];   // the accelerometers' offsets (bias + drift)
        double noise[5]; // each channel's noise (0 where it has none)
    };
    // this sample's offsets and noise (the generators' draws, in sample()'s order)
    void draws(double period_s, SampleDraws &d);
    // the ADC inputs: filtered acceleration + offset + noise, position + noise
    void inputs(double x_m, double xa_m, const SampleDraws &d, double in[5]) const {
        in[0] = lp_table_out_ + d.off[0] + d.noise[0];
        in[1] = lp_aux_out_ + d.off[1] + d.noise[1];
        in[2] = lp_arm_out_ + d.off[2] + d.noise[2];
        in[3] = x_m + d.noise[3];
        in[4] = xa_m - x_m + d.noise[4];
    }
    const AdcChannel &adc(int channel) const {
        const AdcChannel *a[5] = {&adc_acc_, &adc_acc_, &adc_arm_, &adc_lvdt_table_, &adc_lvdt_aux_};
        return *a[channel];
    }
    // the frame of the converted channels (clipped: how many of them the ADC clipped)
    SensorFrame frame(const RigState &s, double t_s, int64_t seq, double period_s, const double conv[5],
                      uint64_t clipped);
    // The filters update() runs: simulate_batch (sim_batch.hpp) runs these same filters for
    // several runs side by side.
    bool highpass_on() const { return hp_on_; }
    const Biquad &highpass() const { return hp_table_; }
    const Biquad &lowpass() const { return lp_table_; }
    const SensorCounters &counters() const { return counters_; }

private:
    double noise(double rms) { return rms > 0 ? rms * gauss_() : 0.0; }
    // offsets of the three accelerometers (bias + drift) for this sample
    void offsets(double period_s, double out[3]);
    SensorConfig c_;
    bool hp_on_;
    Biquad hp_table_, hp_aux_, hp_arm_;
    Biquad lp_table_, lp_aux_, lp_arm_;
    double lp_table_out_ = 0, lp_aux_out_ = 0, lp_arm_out_ = 0;
    AdcChannel adc_acc_, adc_arm_, adc_lvdt_table_, adc_lvdt_aux_;
    GaussMarkov drift_[3];
    double drift_dt_ = -1;
    // std::normal_distribution<double>{0, 1}'s numbers on std::mt19937_64 (the drift's
    // generator seeded with seed ^ "drift", the noise's with seed)
    GaussStream gauss_drift_, gauss_;
    SensorCounters counters_;
};

// The ideal (truth) frame of a state: measured channels = exact values.
inline SensorFrame ideal_frame(const RigState &s, double acc_table_mps2, double acc_aux_mps2, double force_N,
                        double armature_mass_kg, double t_s, int64_t seq, double period_s) {
    SensorFrame f;
    f.seq = seq;
    f.t_s = t_s;
    f.period_s = static_cast<float>(period_s);
    f.accel_primary_mps2 = static_cast<float>(acc_table_mps2);
    f.accel_aux_mps2 = static_cast<float>(acc_aux_mps2);
    f.accel_shaker_mps2 = static_cast<float>(force_N / armature_mass_kg);
    f.force_N = static_cast<float>(force_N);
    f.lvdt_primary_m = static_cast<float>(s.q[0]);
    f.lvdt_rel_m = static_cast<float>(s.q[2] - s.q[0]);
    f.disp_m = static_cast<float>(s.q[0]);
    f.vel_mps = static_cast<float>(s.q[1]);
    f.relvel_mps = static_cast<float>(s.q[1] - s.q[3]);
    return f;
}

} // namespace satmd::emu

#endif
