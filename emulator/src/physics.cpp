// satmd emulator: excitation and structure matrices (the stepper is inline
// in physics.hpp so the run loop can inline it).
#include "satmd_emu/physics.hpp"

namespace satmd::emu {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;
}

double Excitation::phase_rad(double t) const {
    if (c_.kind == ExcitationKind::Sine) return kTwoPi * c_.freq_hz * t;
    const double sweep = (c_.f_stop_hz - c_.f_start_hz) / c_.duration_s; // Hz/s
    return kTwoPi * (c_.f_start_hz * t + 0.5 * sweep * t * t);
}

double Excitation::inst_freq_hz(double t) const {
    if (c_.kind == ExcitationKind::Sine) return c_.freq_hz;
    return c_.f_start_hz + (c_.f_stop_hz - c_.f_start_hz) * t / c_.duration_s;
}

ExcitationGrid::ExcitationGrid(const ExcitationConfig &c, double dt_s)
    : exc_(c), dt_(dt_s), amp_N_(c.amplitude_N) {
    // growth of the phase increment per point: 2 pi sweep dt^2 (0 for a sine)
    const double sweep = c.kind == ExcitationKind::Sine ? 0.0 : (c.f_stop_hz - c.f_start_hz) / c.duration_s;
    r_ = std::polar(1.0, kTwoPi * sweep * dt_ * dt_);
    anchor();
}

void ExcitationGrid::anchor() {
    const double t = static_cast<double>(j_) * dt_;
    const double ph = exc_.phase_rad(t);
    // phi(t + dt) - phi(t) in closed form (the difference of two large
    // phases would lose digits late in a long sweep)
    const ExcitationConfig &c = exc_.config();
    const double sweep = c.kind == ExcitationKind::Sine ? 0.0 : (c.f_stop_hz - c.f_start_hz) / c.duration_s;
    const double f_lin = c.kind == ExcitationKind::Sine ? c.freq_hz : c.f_start_hz;
    const double dph = kTwoPi * (f_lin * dt_ + sweep * (t * dt_ + 0.5 * dt_ * dt_));
    p_ = std::polar(1.0, ph);
    q_ = std::polar(1.0, dph);
}

Structure::Structure(const PlantConfig &p) {
    const double im = 1.0 / p.m_kg;
    const double ima = p.has_tmd ? 1.0 / p.ma_kg : 0.0;
    A.setZero();
    A(0, 1) = 1.0;
    A(1, 0) = (-p.k_Npm - p.ka_Npm) * im;
    A(1, 1) = (-p.c_Nspm - p.ca_Nspm) * im;
    A(1, 2) = p.ka_Npm * im;
    A(1, 3) = p.ca_Nspm * im;
    A(2, 3) = 1.0;
    A(3, 0) = p.ka_Npm * ima;
    A(3, 1) = p.ca_Nspm * ima;
    A(3, 2) = -p.ka_Npm * ima;
    A(3, 3) = -p.ca_Nspm * ima;
    b_ex << 0.0, im, 0.0, 0.0;
    b_d << 0.0, -im, 0.0, ima;
}

} // namespace satmd::emu
