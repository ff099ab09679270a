// Shared helpers of the emulator tests.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "satmd_emu/config.hpp"
#include "satmd_emu/link.hpp"
#include "satmd_emu/sim.hpp"

namespace satmd::emu::test {

inline RigConfig config(const std::string &model, const std::vector<std::string> &sets) {
    return resolve(model, build_params(model, "", sets));
}

inline RunResult run(const RigConfig &rc) {
    auto link = make_link("inproc", rc);
    return simulate(rc, *link, true);
}

inline double col(const RunResult &r, size_t row, int c) { return r.trace[row * kTraceCols + c]; }

// Amplitude of the f_hz component of column c over t in [t0, t1], by a least
// squares fit of a cos + b sin + offset.
inline double fit_amplitude(const RunResult &r, int c, double f_hz, double t0, double t1) {
    double s_cc = 0, s_ss = 0, s_cs = 0, s_yc = 0, s_ys = 0, s_c = 0, s_s = 0, s_y = 0, n = 0;
    const double w = 2 * M_PI * f_hz;
    for (size_t i = 0; i < r.rows; ++i) {
        const double t = col(r, i, 0);
        if (t < t0 || t > t1) continue;
        const double cs = std::cos(w * t), sn = std::sin(w * t), y = col(r, i, c);
        s_cc += cs * cs; s_ss += sn * sn; s_cs += cs * sn; s_yc += y * cs; s_ys += y * sn;
        s_c += cs; s_s += sn; s_y += y; n += 1;
    }
    // remove the mean first (3x3 normal equations reduced by centring)
    const double mc = s_c / n, ms = s_s / n, my = s_y / n;
    const double cc = s_cc - n * mc * mc, ss = s_ss - n * ms * ms, cs = s_cs - n * mc * ms;
    const double yc = s_yc - n * my * mc, ys = s_ys - n * my * ms;
    const double det = cc * ss - cs * cs;
    const double a = (yc * ss - ys * cs) / det, b = (ys * cc - yc * cs) / det;
    return std::hypot(a, b);
}

inline double rms(const RunResult &r, int c, double t0, double t1) {
    double s = 0, n = 0;
    for (size_t i = 0; i < r.rows; ++i) {
        const double t = col(r, i, 0);
        if (t < t0 || t > t1) continue;
        s += col(r, i, c) * col(r, i, c);
        n += 1;
    }
    return std::sqrt(s / n);
}

} // namespace satmd::emu::test
