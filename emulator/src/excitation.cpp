// satmd emulator: the excitation force (docs/physics.md, excitation).
#include "satmd_emu/excitation.hpp"

#include <algorithm>
#include <cmath>

namespace satmd::emu {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;

// The phase law a kind follows: an unbalance runs up or down as a chirp does,
// dwells as a sine or steps as kind steps.
ExcitationKind phase_law(const ExcitationConfig &c) {
    if (c.kind != ExcitationKind::Unbalance) return c.kind;
    switch (c.profile) {
    case SpeedProfile::Steady: return ExcitationKind::Sine;
    case SpeedProfile::Steps: return ExcitationKind::Steps;
    default: return ExcitationKind::Chirp;
    }
}

double sweep_rate(const ExcitationConfig &c) { // Hz/s, 0 but for a chirp (or an unbalance's ramp)
    return phase_law(c) == ExcitationKind::Chirp ? (c.f_stop_hz - c.f_start_hz) / c.duration_s : 0.0;
}
} // namespace

namespace {
// the table's force at t (table_force_N; inline for ExcitationGrid::fill_table)
[[gnu::always_inline]] inline double table_at(const double *f, size_t size, double rate_hz, double t0_s, bool cubic,
                                              double t_s) {
    const double x = (t_s - t0_s) * rate_hz;
    const auto n = static_cast<double>(size);
    if (!(x >= 0.0) || x > n - 1.0) return 0.0;
    const auto i = static_cast<size_t>(x);
    const double u = x - static_cast<double>(i);
    const size_t last = size - 1;
    const double p1 = f[i], p2 = f[std::min(i + 1, last)];
    if (!cubic) return p1 + u * (p2 - p1);
    // Catmull-Rom: through every sample, continuous slope
    const double p0 = i > 0 ? f[i - 1] : p1, p3 = f[std::min(i + 2, last)];
    return p1 + 0.5 * u * (p2 - p0 + u * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + u * (3.0 * (p1 - p2) + p3 - p0)));
}
} // namespace

double table_force_N(const ForceTable &tb, double t_s) {
    return table_at(tb.f_N.data(), tb.f_N.size(), tb.rate_hz, tb.t0_s, tb.cubic, t_s);
}

void ExcitationGrid::fill_table(double *out, size_t n) {
    const ExcitationConfig &c = exc_.config();
    const ForceTable &tb = *c.table;
    const double *f = tb.f_N.data();
    const size_t size = tb.f_N.size();
    const double rate = tb.rate_hz, t0 = tb.t0_s, dt = dt_;
    const bool cubic = tb.cubic, ramped = c.kind == ExcitationKind::Random; // force_N's cases
    uint64_t j = j_;
    for (size_t i = 0; i < n; ++i, ++j) {
        const double t = static_cast<double>(j) * dt;
        const double v = table_at(f, size, rate, t0, cubic, t);
        out[i] = ramped ? exc_.ramp(t) * v : v;
    }
    j_ = j;
}

Excitation::Excitation(const ExcitationConfig &c) : c_(c) {
    double ph = 0.0;
    for (size_t i = 0; i < c_.steps.size(); ++i) {
        seg_phase_.push_back(ph);
        if (i + 1 < c_.steps.size()) ph += kTwoPi * c_.steps[i].f_hz * (c_.steps[i + 1].t_s - c_.steps[i].t_s);
    }
}

size_t Excitation::segment(double t) const {
    const auto it = std::upper_bound(c_.steps.begin(), c_.steps.end(), t,
                                     [](double v, const FreqStep &s) { return v < s.t_s; });
    return it == c_.steps.begin() ? 0 : static_cast<size_t>(it - c_.steps.begin()) - 1;
}

double Excitation::phase_rad(double t) const {
    switch (phase_law(c_)) {
    case ExcitationKind::Sine: return kTwoPi * c_.freq_hz * t;
    case ExcitationKind::Chirp: return kTwoPi * (c_.f_start_hz * t + 0.5 * sweep_rate(c_) * t * t);
    case ExcitationKind::Steps: {
        const size_t i = segment(t);
        return seg_phase_[i] + kTwoPi * c_.steps[i].f_hz * (t - c_.steps[i].t_s);
    }
    default: return 0.0;
    }
}

double Excitation::inst_freq_hz(double t) const {
    switch (phase_law(c_)) {
    case ExcitationKind::Sine: return c_.freq_hz;
    case ExcitationKind::Chirp: return c_.f_start_hz + (c_.f_stop_hz - c_.f_start_hz) * t / c_.duration_s;
    case ExcitationKind::Steps: return c_.steps[segment(t)].f_hz;
    default: return 0.0;
    }
}

double Excitation::force_N(double t) const {
    switch (c_.kind) {
    case ExcitationKind::Random: return ramp(t) * table_force_N(*c_.table, t);
    case ExcitationKind::File: return table_force_N(*c_.table, t);
    case ExcitationKind::Unbalance: {
        const double w = kTwoPi * inst_freq_hz(t);
        return c_.me_kgm * w * w * ramp(t) * std::sin(phase_rad(t));
    }
    case ExcitationKind::Sine:
        if (c_.amplitude2_N > 0)
            return ramp(t) * (c_.amplitude_N * std::sin(phase_rad(t)) + c_.amplitude2_N * std::sin(kTwoPi * c_.freq2_hz * t));
        return c_.amplitude_N * ramp(t) * std::sin(phase_rad(t));
    default: return c_.amplitude_N * ramp(t) * std::sin(phase_rad(t));
    }
}

ExcitationGrid::ExcitationGrid(const ExcitationConfig &c, double dt_s)
    : exc_(c), dt_(dt_s), amp_N_(c.amplitude_N),
      phasor_(c.kind == ExcitationKind::Chirp || (c.kind == ExcitationKind::Sine && c.amplitude2_N == 0)) {
    // growth of the phase increment per point: 2 pi sweep dt^2 (0 for a sine)
    r_ = std::polar(1.0, kTwoPi * sweep_rate(c) * dt_ * dt_);
    if (phasor_) anchor();
}

void ExcitationGrid::anchor() {
    const double t = static_cast<double>(j_) * dt_;
    const double ph = exc_.phase_rad(t);
    // phi(t + dt) - phi(t) in closed form (the difference of two large
    // phases would lose digits late in a long sweep)
    const ExcitationConfig &c = exc_.config();
    const double sweep = sweep_rate(c);
    const double f_lin = c.kind == ExcitationKind::Sine ? c.freq_hz : c.f_start_hz;
    const double dph = kTwoPi * (f_lin * dt_ + sweep * (t * dt_ + 0.5 * dt_ * dt_));
    p_ = std::polar(1.0, ph);
    q_ = std::polar(1.0, dph);
}

} // namespace satmd::emu
