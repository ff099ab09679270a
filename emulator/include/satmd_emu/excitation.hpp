// satmd emulator: the excitation force (docs/physics.md, excitation).
//
//   chirp   linear sweep, phase 2 pi (f0 t + (f1 - f0) t^2 / (2 T)); f1 < f0 sweeps down
//   sine    a fixed frequency (and a second tone when amplitude2_N > 0)
//   steps   a sine whose frequency jumps at given times, phase continuous
//   random  band-limited Gaussian force of a set RMS (a seeded table)
//   file    a force time series read from a file (a table)
//   unbalance  m e Omega(t)^2 sin(phi(t)), phi' = Omega: the speed runs up or
//           down linearly (the chirp's phase), stays at freq_hz or steps
// The generated kinds are multiplied by the saturated ramp min(1, t / ramp_s);
// a file is played as it is.
#ifndef SATMD_EMU_EXCITATION_HPP
#define SATMD_EMU_EXCITATION_HPP

#include <algorithm>
#include <complex>
#include <cstdint>
#include <vector>

#include "satmd_emu/config.hpp"

namespace satmd::emu {

// The table's force at t (0 outside it).
double table_force_N(const ForceTable &tb, double t_s);

class Excitation {
public:
    explicit Excitation(const ExcitationConfig &c);
    // phase and frequency of the sinusoidal kinds (0 for random and file)
    double phase_rad(double t_s) const;
    double inst_freq_hz(double t_s) const;
    double ramp(double t_s) const { return c_.ramp_s > 0 && t_s < c_.ramp_s ? t_s / c_.ramp_s : 1.0; }
    double force_N(double t_s) const;
    const ExcitationConfig &config() const { return c_; }

private:
    size_t segment(double t_s) const; // steps: the step in force at t
    ExcitationConfig c_;
    std::vector<double> seg_phase_; // steps: the phase at each step's start
};

// The excitation on a uniform grid t_j = j dt. Chirp and sine: a phasor
// recurrence (the chirp's phase increment grows linearly, so two complex
// multiplications per point; one tone only) re-anchored to the exact sin every kResync
// points, so no sin() sits in the hot loop; the other kinds are evaluated
// directly.
class ExcitationGrid {
public:
    ExcitationGrid(const ExcitationConfig &c, double dt_s);
    // force at t_j, then j++
    double next() {
        if (!phasor_) return exc_.force_N(static_cast<double>(j_++) * dt_);
        if (j_ % kResync == 0) anchor();
        const double t = static_cast<double>(j_) * dt_;
        const double f = amp_N_ * exc_.ramp(t) * p_.imag();
        // complex products written out: std::complex operator* checks for NaN/Inf
        const double pr = p_.real() * q_.real() - p_.imag() * q_.imag();
        const double pi = p_.real() * q_.imag() + p_.imag() * q_.real();
        const double qr = q_.real() * r_.real() - q_.imag() * r_.imag();
        const double qi = q_.real() * r_.imag() + q_.imag() * r_.real();
        p_ = {pr, pi};
        q_ = {qr, qi};
        ++j_;
        return f;
    }
    // next() n times into out: the same operations in the same order (so the same bits), the
    // phasor in registers between points (next() stores and reloads it every point). Past
    // the ramp the point is amp * 1.0 * p = amp * p (x * 1.0 is x), so there t is not
    // computed at all; t = j dt from a signed j (j < 2^63: the same double, one conversion
    // instead of the unsigned one's several instructions).
    void fill(double *out, size_t n) {
        if (!phasor_) {
            if (exc_.config().table) return fill_table(out, n);
            for (size_t i = 0; i < n; ++i) out[i] = next();
            return;
        }
        size_t i = 0;
        while (i < n) {
            if (j_ % kResync == 0) anchor();
            // up to the next re-anchoring
            const size_t m = std::min(n - i, static_cast<size_t>(kResync - j_ % kResync));
            double pr = p_.real(), pi = p_.imag(), qr = q_.real(), qi = q_.imag();
            const double rr = r_.real(), ri = r_.imag();
            const double dt = dt_, amp = amp_N_, ramp_s = exc_.config().ramp_s; // not reloaded per point
            uint64_t j = j_;
            const size_t e = i + m;
            if (!ramped_) {
                // inside the ramp (t grows with j: once past it, past it for good)
                for (; i < e; ++i, ++j) {
                    const double t = static_cast<double>(static_cast<int64_t>(j)) * dt;
                    if (!(ramp_s > 0 && t < ramp_s)) {
                        ramped_ = true;
                        break;
                    }
                    const double ramp = t / ramp_s; // Excitation::ramp
                    out[i] = amp * ramp * pi;
                    const double npr = pr * qr - pi * qi;
                    const double npi = pr * qi + pi * qr;
                    const double nqr = qr * rr - qi * ri;
                    const double nqi = qr * ri + qi * rr;
                    pr = npr, pi = npi, qr = nqr, qi = nqi;
                }
            }
            for (; i < e; ++i, ++j) {
                out[i] = amp * pi; // amp * ramp * pi with ramp = 1.0
                const double npr = pr * qr - pi * qi;
                const double npi = pr * qi + pi * qr;
                const double nqr = qr * rr - qi * ri;
                const double nqi = qr * ri + qi * rr;
                pr = npr, pi = npi, qr = nqr, qi = nqi;
            }
            j_ = j;
            p_ = {pr, pi};
            q_ = {qr, qi};
        }
    }
    uint64_t index() const { return j_; }

private:
    void anchor();
    // fill of a table's kinds (random, file): next()'s force_N point by point, the table's
    // interpolation inline (table_force_N's operations, so the same bits) instead of a
    // call through the kind's switch per point
    void fill_table(double *out, size_t n);
    static constexpr uint64_t kResync = 4096;
    Excitation exc_;
    double dt_, amp_N_;
    bool phasor_;
    uint64_t j_ = 0;
    bool ramped_ = false; // fill: the ramp is over (t >= ramp_s, or none)
    std::complex<double> p_, q_, r_; // e^{i phi_j}, e^{i (phi_{j+1} - phi_j)}, growth of q
};

} // namespace satmd::emu

#endif
