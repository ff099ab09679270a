// satmd emulator: the indices of a sweep from its trace, in the worker (rig-emu serve
// "analysis": true), so the series need not cross the pipe.
//
// The same chain as satmd_tools.analysis.frm.analyse + satmd_tools.analysis.indices.response at the data's
// own rate (docs/physics.md, indices): Welch H1 = S_fx / S_ff of the primary displacement
// x_m to the force force_N, 8192-point segments, periodic Hann window, 75 % overlap, mean
// removed per segment; H = |H1| k against r = f / f_primary; I1 = max H over the band,
// I2 = trapezoid integral of H dr from r_lo to r_hi exactly (edges interpolated linearly),
// r_peak the r of I1; x_rms_m / a_rms_mps2 about their means and x_peak_m / a_peak_mps2
// the largest |x| / |x''| over the whole run, x'' from the equation of motion as
// indices.primary_accel writes it. The FFT is this file's own (radix 4, AVX2 clone when the
// CPU has it, the same bits). The numbers equal numpy's to ~1e-13 relative (another
// FFT, other summation orders; tests/python/test_multirun.py holds them to 1e-12).
//
// Where numpy's chain would raise (a non-finite sample, fewer rows than a segment, a band
// outside the data or with fewer than 2 bins, H not finite in the band) `ok` is false and
// `why` says what: the caller then sends the series and the Python path gives its error.
#pragma once

#include <cmath>
#include <string>

#include "satmd_emu/config.hpp"
#include "satmd_emu/sim.hpp"

namespace satmd::emu {

struct SweepIndices {
    bool ok = false;
    std::string why;
    std::string kind; // what was analysed: "chirp", "random", "unbalance" (a run-up or run-down)
    double I1 = 0, I2 = 0, r_peak = 0;
    int n_segments = 0;
    double x_rms_m = 0, x_peak_m = 0, a_rms_mps2 = 0, a_peak_mps2 = 0;
    // a random force: its figures above are over the steady part, which starts here, and the
    // relative standard error of x_rms_m (indices.batch_se_rel); NaN otherwise
    double steady_from_s = NAN, x_rms_se_rel = NAN;
};

// A chirp (ExcitationKind::Chirp); with any_kind also a random force and an unbalance's
// run-up or run-down (its phase follows a chirp's: excited.phase_law), whose FRM is the same
// Welch H1 over the whole run. A random force's I1/I2 stand only where its band covers the
// index band: the caller judges that from the parameters (excited.judge). Any other kind
// is not ok.
SweepIndices sweep_indices(const RunResult &r, const RigConfig &rc, double band_lo = 0.5, double band_hi = 1.5,
                           bool any_kind = false);

} // namespace satmd::emu
