// satmd emulator: a sweep's indices from its trace (satmd_emu/sweep_indices.hpp).
#include "satmd_emu/sweep_indices.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <vector>

#include "vec4.hpp"


namespace satmd::emu {

namespace {

constexpr int kNperseg = 8192; // satmd_tools.analysis.frm.NPERSEG
constexpr double kOverlap = 0.75;
constexpr double kPi = 3.14159265358979323846;
constexpr int kHalf = kNperseg / 2; // the complex FFT's length: 4096 = 4^6

// each vectorised function with an AVX2 clone chosen at run time (vec4.hpp)
using vec4::ld;
using vec4::st;
using vec4::v4d;
using vec4::v4i;

// The complex FFT of kHalf points, in place on split real / imaginary arrays (Stockham
// radix 4, natural order in and out): stage by stage, y[q + s (4p + r)] = w^(r p) *
// sum_k x[q + s (p + k m)] (-i)^(r k), m = n / 4, w = exp(-2 pi i / n). Twiddles
// exp(-2 pi i j / kHalf) from std::cos / std::sin of each angle. The inner loop runs over
// q (contiguous), plain IEEE operations: the AVX2 clone (no FMA: -ffp-contract=off)
// gives the same bits as the baseline one.
struct Fft4096 {
    std::vector<double> wr, wi; // exp(-2 pi i j / kHalf), j < 3 kHalf / 4
    std::vector<double> br, bi; // the other buffer of each stage
    std::vector<double> t1[6];  // the first stage's w^p, w^2p, w^3p (re, im) by p, contiguous
    Fft4096() : wr(3 * kHalf / 4), wi(3 * kHalf / 4), br(kHalf), bi(kHalf) {
        for (int j = 0; j < 3 * kHalf / 4; ++j) {
            const double a = -2.0 * kPi * j / kHalf;
            wr[j] = std::cos(a), wi[j] = std::sin(a);
        }
        for (int r = 0; r < 3; ++r) {
            t1[2 * r].resize(kHalf / 4), t1[2 * r + 1].resize(kHalf / 4);
            for (int p = 0; p < kHalf / 4; ++p) t1[2 * r][p] = wr[(r + 1) * p], t1[2 * r + 1][p] = wi[(r + 1) * p];
        }
    }
    // per stage from the second, the q ranges [a, b) it computes (set by prune())
    std::vector<std::pair<int, int>> q_of[6];
    void prune(std::vector<int> need);
    void run(double *xr, double *xi);
};

SATMD_CLONES void stage(int n, int s, int qa, int qb, const double *wr,
                                                             const double *wi, const double *__restrict xr,
                                                             const double *__restrict xi, double *__restrict yr,
                                                             double *__restrict yi) {
    const int m = n / 4, tstep = kHalf / n;
    for (int p = 0; p < m; ++p) {
        const double w1r = wr[p * tstep], w1i = wi[p * tstep];
        const double w2r = wr[2 * p * tstep], w2i = wi[2 * p * tstep];
        const double w3r = wr[3 * p * tstep], w3i = wi[3 * p * tstep];
        const double *ar = xr + s * p, *ai = xi + s * p;
        const double *cr = ar + 2 * s * m, *ci = ai + 2 * s * m;
        const double *b_r = ar + s * m, *b_i = ai + s * m;
        const double *dr = ar + 3 * s * m, *di = ai + 3 * s * m;
        double *y0r = yr + s * 4 * p, *y0i = yi + s * 4 * p;
        // 4 q at a time in GCC's vector type, per lane the same operations (GCC's own
        // vectorisation of this loop spent ~3x the instructions on the stages of s 4 and 16);
        // s is a multiple of 4, a q computed beyond [qa, qb) is not read
        for (int q = qa & ~3; q < qb; q += 4) {
            const v4d a_r = ld(ar + q), a_i = ld(ai + q), c_r = ld(cr + q), c_i = ld(ci + q);
            const v4d b_r4 = ld(b_r + q), b_i4 = ld(b_i + q), d_r = ld(dr + q), d_i = ld(di + q);
            const v4d apcr = a_r + c_r, apci = a_i + c_i, amcr = a_r - c_r, amci = a_i - c_i;
            const v4d bpdr = b_r4 + d_r, bpdi = b_i4 + d_i;
            const v4d jr = b_i4 - d_i, ji = d_r - b_r4; // -i (b - d)
            st(y0r + q, apcr + bpdr), st(y0i + q, apci + bpdi);
            const v4d t1r = amcr + jr, t1i = amci + ji;
            st(y0r + s + q, w1r * t1r - w1i * t1i), st(y0i + s + q, w1r * t1i + w1i * t1r);
            const v4d t2r = apcr - bpdr, t2i = apci - bpdi;
            st(y0r + 2 * s + q, w2r * t2r - w2i * t2i), st(y0i + 2 * s + q, w2r * t2i + w2i * t2r);
            const v4d t3r = amcr - jr, t3i = amci - ji;
            st(y0r + 3 * s + q, w3r * t3r - w3i * t3i), st(y0i + 3 * s + q, w3r * t3i + w3i * t3r);
        }
    }
}

// The first stage (s = 1) with the loop over p, whose inputs and twiddles are contiguous:
// the same operations on the same operands as stage() for s = 1.
SATMD_CLONES void first_stage(const std::vector<double> *t,
                                                                   const double *__restrict xr,
                                                                   const double *__restrict xi,
                                                                   double *__restrict yr, double *__restrict yi) {
    constexpr int m = kHalf / 4;
    const double *w1r = t[0].data(), *w1i = t[1].data(), *w2r = t[2].data(), *w2i = t[3].data();
    const double *w3r = t[4].data(), *w3i = t[5].data();
    for (int p = 0; p < m; ++p) {
        const double apcr = xr[p] + xr[p + 2 * m], apci = xi[p] + xi[p + 2 * m];
        const double amcr = xr[p] - xr[p + 2 * m], amci = xi[p] - xi[p + 2 * m];
        const double bpdr = xr[p + m] + xr[p + 3 * m], bpdi = xi[p + m] + xi[p + 3 * m];
        const double jr = xi[p + m] - xi[p + 3 * m], ji = xr[p + 3 * m] - xr[p + m];
        yr[4 * p] = apcr + bpdr, yi[4 * p] = apci + bpdi;
        const double t1r = amcr + jr, t1i = amci + ji;
        yr[4 * p + 1] = w1r[p] * t1r - w1i[p] * t1i, yi[4 * p + 1] = w1r[p] * t1i + w1i[p] * t1r;
        const double t2r = apcr - bpdr, t2i = apci - bpdi;
        yr[4 * p + 2] = w2r[p] * t2r - w2i[p] * t2i, yi[4 * p + 2] = w2r[p] * t2i + w2i[p] * t2r;
        const double t3r = amcr - jr, t3i = amci - ji;
        yr[4 * p + 3] = w3r[p] * t3r - w3i[p] * t3i, yi[4 * p + 3] = w3r[p] * t3i + w3i[p] * t3r;
    }
}

// An output y[q + s j] of a stage reads only inputs x[q + s j'] (the same q < s), and the
// next stage's q' < 4 s reads this one's outputs at q' mod s: the q a stage must compute
// are the needed outputs' indices mod its s. A sweep reads ~200 of the 4096 outputs (the
// band's bins and their mirrors), so the last stage computes ~1/5 of its q, the one before
// ~2/3; each computed output is the same operations on the same operands as before.
void Fft4096::prune(std::vector<int> need) {
    for (int st = 5, s = kHalf / 4; st >= 1; --st, s /= 4) {
        std::vector<bool> q(static_cast<size_t>(s), false);
        for (int k : need) q[static_cast<size_t>(k % s)] = true;
        need.clear(); // the stage before needs the outputs whose index mod s is one of these
        q_of[st].clear();
        for (int i = 0; i < s; ++i) {
            if (!q[static_cast<size_t>(i)]) continue;
            if (need.empty() || need.back() != i - 1) q_of[st].emplace_back(i, i);
            q_of[st].back().second = i + 1;
            need.push_back(i);
        }
    }
}

void Fft4096::run(double *xr, double *xi) {
    double *ar = br.data(), *ai = bi.data(), *cr = xr, *ci = xi;
    first_stage(t1, xr, xi, ar, ai);
    for (int n = kHalf / 4, s = 4, st = 1; n > 1; n /= 4, s *= 4, ++st) {
        for (const auto &[qa, qb] : q_of[st]) stage(n, s, qa, qb, wr.data(), wi.data(), ar, ai, cr, ci);
        std::swap(ar, cr), std::swap(ai, ci);
    }
    // 6 stages (an even number): the result is back in x
}

// RMS about the mean and largest |v| of v; false if a value is not finite. 8 running sums
// (independent chains, vector lanes), combined pairwise. v * 0 is 0 for a finite v and NaN
// otherwise, so the sum of those tells a non-finite value in the same pass as the sums.
SATMD_CLONES bool moments(const double *d, size_t n, double &rms, double &peak) {
    const size_t n8 = n - n % 8;
    // lane j of the 8 is element j of (lo, hi) (GCC had left the loop over j scalar)
    const v4i no_sign = {~(1LL << 63), ~(1LL << 63), ~(1LL << 63), ~(1LL << 63)};
    v4d sv[2] = {}, zv[2] = {}, pv[2] = {};
    for (size_t i = 0; i < n8; i += 8)
        for (int h = 0; h < 2; ++h) {
            const v4d x = ld(d + i + 4 * h);
            sv[h] += x;
            zv[h] += x * 0.0;
            const v4d a = (v4d)((v4i)x & no_sign); // |x|
            pv[h] = pv[h] > a ? pv[h] : a;
        }
    double s8[8], q8[8] = {}, p8[8], z8[8];
    std::memcpy(s8, sv, sizeof s8), std::memcpy(z8, zv, sizeof z8), std::memcpy(p8, pv, sizeof p8);
    auto fold = [](const double *x) { return ((x[0] + x[1]) + (x[2] + x[3])) + ((x[4] + x[5]) + (x[6] + x[7])); };
    double sum = fold(s8), pk = 0, z = fold(z8);
    for (int j = 0; j < 8; ++j) pk = std::max(pk, p8[j]);
    for (size_t i = n8; i < n; ++i) sum += d[i], pk = std::max(pk, std::fabs(d[i])), z += d[i] * 0.0;
    if (z != 0.0) return false; // NaN: a value is not finite
    const double mean = sum / static_cast<double>(n);
    for (size_t i = 0; i < n8; i += 8)
        for (int j = 0; j < 8; ++j) q8[j] += (d[i + j] - mean) * (d[i + j] - mean);
    double ss = fold(q8);
    for (size_t i = n8; i < n; ++i) ss += (d[i] - mean) * (d[i] - mean);
    rms = std::sqrt(ss / static_cast<double>(n));
    peak = pk;
    return true;
}

// indices.batch_se_rel of v[0, n): the relative standard error of its RMS from the spread
// of 20 batch mean squares (about v's mean), NaN when a batch holds fewer than 10 values or
// the mean square is not positive. Sums in order (numpy's are pairwise: the last bits only).
double batch_se_rel(const double *v, size_t n) {
    constexpr size_t kBatches = 20;
    const size_t m = n / kBatches;
    if (m < 10) return NAN;
    double sum = 0;
    for (size_t i = 0; i < n; ++i) sum += v[i];
    const double mean = sum / static_cast<double>(n);
    double ms[kBatches], ms_sum = 0;
    for (size_t b = 0; b < kBatches; ++b) {
        double q = 0;
        for (size_t i = b * m; i < (b + 1) * m; ++i) q += (v[i] - mean) * (v[i] - mean);
        ms[b] = q / static_cast<double>(m);
        ms_sum += ms[b];
    }
    const double ms_mean = ms_sum / kBatches;
    double ss = 0;
    for (double x : ms) ss += (x - ms_mean) * (x - ms_mean);
    const double sd = std::sqrt(ss / (kBatches - 1)); // ddof 1
    return ms_mean > 0 ? 0.5 * sd / std::sqrt(static_cast<double>(kBatches)) / ms_mean : NAN;
}

// The mean of a segment: 8 running sums (independent chains, vector lanes), then pairwise
// (numpy sums pairwise too; the order differs from both at the last bits only)
SATMD_CLONES double seg_mean(const double *v) {
    double acc[8] = {};
    for (int i = 0; i < kNperseg; i += 8)
        for (int j = 0; j < 8; ++j) acc[j] += v[i + j];
    return (((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))) / kNperseg;
}

// A segment about its mean, windowed, as the FFT's input: even samples real, odd imaginary
SATMD_CLONES void windowed(const double *__restrict v, double mean,
                                                                const double *__restrict win,
                                                                double *__restrict zr, double *__restrict zi) {
    for (int j = 0; j < kHalf; ++j)
        zr[j] = (v[2 * j] - mean) * win[2 * j], zi[j] = (v[2 * j + 1] - mean) * win[2 * j + 1];
}

// The force, the displacement and the acceleration (indices.primary_accel's expression)
// of each trace row; false if a force is not finite (f * 0 is NaN then, not 0).
SATMD_CLONES bool columns(const double *__restrict trace, size_t n,
                                                               const PlantConfig &p, double *__restrict f,
                                                               double *__restrict x, double *__restrict acc) {
    const int cF = 1, cX = 2, cXd = 3, cXa = 4, cXad = 5, cFd = 6; // kTraceColumnNames
    const double kk = p.k_Npm + p.ka_Npm, cc = p.c_Nspm + p.ca_Nspm, ka = p.ka_Npm, ca = p.ca_Nspm, m = p.m_kg;
    unsigned bad = 0;
    for (size_t i = 0; i < n; ++i) {
        const double *row = trace + i * kTraceCols;
        f[i] = row[cF], x[i] = row[cX];
        bad |= row[cF] * 0.0 != 0.0;
        acc[i] = ((((row[cF] - kk * row[cX]) - cc * row[cXd]) + ka * row[cXa]) + ca * row[cXad] - row[cFd]) / m;
    }
    return bad == 0;
}

} // namespace

SweepIndices sweep_indices(const RunResult &r, const RigConfig &rc, double lo, double hi, bool any_kind) {
    SweepIndices out;
    const ExcitationKind kind = rc.exc.kind;
    const bool run_up_down = kind == ExcitationKind::Unbalance &&
                             (rc.exc.profile == SpeedProfile::Up || rc.exc.profile == SpeedProfile::Down);
    if (kind == ExcitationKind::Chirp) {
        out.kind = "chirp";
    } else if (any_kind && kind == ExcitationKind::Random) {
        out.kind = "random";
    } else if (any_kind && run_up_down) {
        out.kind = "unbalance";
    } else {
        out.why = any_kind ? "not a chirp, a random force or an unbalance run-up or run-down" : "not a chirp";
        return out;
    }
    const size_t n = r.rows;
    const int N = kNperseg;
    if (n < static_cast<size_t>(N)) {
        out.why = "series shorter than a segment";
        return out;
    }
    // response (indices.response) and the finiteness frm._check_series asks: a sweep's over
    // the whole run, a random force's over its steady part (excited.steady_mask: from
    // ramp_s + max(10 s, 10 % of the run), at most the second half; the whole run if no row
    // is that late) with x_rms_se_rel
    const PlantConfig &p = rc.plant;
    // kept between runs (fresh pages cost a fault per 4 kB)
    static thread_local std::vector<double> f, x, acc;
    f.resize(n), x.resize(n), acc.resize(n);
    const bool f_finite = columns(r.trace.data(), n, p, f.data(), x.data(), acc.data());
    size_t s0 = 0;
    if (out.kind == "random") {
        const double rate_hz = rc.analysis_rate_hz, T = static_cast<double>(n) / rate_hz;
        out.steady_from_s = std::min(0.5 * T, rc.exc.ramp_s + std::max(10.0, 0.1 * T));
        while (s0 < n && !(static_cast<double>(s0) / rate_hz >= out.steady_from_s)) ++s0;
        if (s0 == n) s0 = 0; // no row in the steady part: the whole run, as steady_mask's caller
    }
    // the figures are over [s0, n); the whole run must be finite (the FRM reads it): the
    // rows before s0 are tested by a pass of their own (its figures unused)
    double unused_rms, unused_peak;
    const bool head_finite = s0 == 0 || (moments(x.data(), s0, unused_rms, unused_peak) &&
                                         moments(acc.data(), s0, unused_rms, unused_peak));
    if (!f_finite || !head_finite || !moments(x.data() + s0, n - s0, out.x_rms_m, out.x_peak_m) ||
        !moments(acc.data() + s0, n - s0, out.a_rms_mps2, out.a_peak_mps2)) {
        out.why = "a sample is not finite";
        return out;
    }
    if (out.kind == "random") out.x_rms_se_rel = batch_se_rel(x.data() + s0, n - s0);

    // the bins the indices read: the band and one either side (edge interpolation)
    const double rate = rc.analysis_rate_hz, f0 = p.f_hz;
    const int nb = N / 2 + 1;
    auto r_of = [&](int k) { return (static_cast<double>(k) * (rate / N)) / f0; };
    if (!(lo >= r_of(0)) || !(hi <= r_of(nb - 1))) {
        out.why = "band outside the data";
        return out;
    }
    int k_lo = 0;
    while (k_lo < nb && r_of(k_lo) < lo) ++k_lo;
    int k_hi = k_lo;
    while (k_hi + 1 < nb && r_of(k_hi + 1) <= hi) ++k_hi;
    if (k_lo >= nb || k_hi - k_lo + 1 < 2 || r_of(k_hi) > hi) {
        out.why = "band holds fewer than 2 bins";
        return out;
    }
    const int b0 = std::max(0, k_lo - 1), b1 = std::min(nb - 1, k_hi + 1);

    // Welch: raw products averaged (their scale cancels in H1)
    const int step = N - static_cast<int>(std::lround(kOverlap * N));
    const size_t n_seg = 1 + (n - static_cast<size_t>(N)) / static_cast<size_t>(step);
    static const std::vector<double> win = [] { // periodic Hann
        std::vector<double> w(kNperseg);
        for (int i = 0; i < kNperseg; ++i) w[i] = 0.5 - 0.5 * std::cos(2.0 * kPi * i / kNperseg);
        return w;
    }();
    // the real FFT of N points from the complex one of N / 2: z = x[2n] + i x[2n+1],
    // X[k] = (Z[k] + conj Z[M-k]) / 2 - i exp(-2 pi i k / N) (Z[k] - conj Z[M-k]) / 2
    std::vector<double> er(nb), ei(nb);
    for (int k = b0; k <= b1; ++k) er[k] = std::cos(-2.0 * kPi * k / N), ei[k] = std::sin(-2.0 * kPi * k / N);
    static thread_local Fft4096 fft;
    static thread_local int pruned_b0 = -1, pruned_b1 = -1;
    if (pruned_b0 != b0 || pruned_b1 != b1) { // the outputs half_spectrum reads
        std::vector<int> need;
        for (int k = b0; k <= b1; ++k) need.push_back(k % kHalf), need.push_back((kHalf - k) % kHalf);
        fft.prune(need);
        pruned_b0 = b0, pruned_b1 = b1;
    }
    std::vector<double> s_ff(nb, 0.0);
    std::vector<std::complex<double>> s_fx(nb, 0.0);
    std::vector<double> zr(kHalf), zi(kHalf), fr(nb), fi(nb);
    auto half_spectrum = [&](const std::vector<double> &v, size_t a, double mean, bool force) {
        windowed(v.data() + a, mean, win.data(), zr.data(), zi.data());
        fft.run(zr.data(), zi.data());
        for (int k = b0; k <= b1; ++k) {
            const int k0 = k % kHalf, mk = (kHalf - k) % kHalf;
            const double pr = zr[k0] + zr[mk], pi = zi[k0] - zi[mk];  // Z[k] + conj Z[M-k]
            const double mr = zr[k0] - zr[mk], mi = zi[k0] + zi[mk];  // Z[k] - conj Z[M-k]
            const double tr = er[k] * mr - ei[k] * mi, ti = er[k] * mi + ei[k] * mr; // e (Z - conj Z)
            const double xr = 0.5 * (pr + ti), xi = 0.5 * (pi - tr);     // - i t / 2
            if (force) {
                fr[k] = xr, fi[k] = xi;
            } else { // conj(F) X
                s_ff[k] += fr[k] * fr[k] + fi[k] * fi[k];
                s_fx[k] += std::complex<double>(fr[k] * xr + fi[k] * xi, fr[k] * xi - fi[k] * xr);
            }
        }
    };
    // The force's spectra per segment (the band's bins) and S_ff are kept for the next run
    // of this thread whose force series and bins are the same: the sweeps of a batch share
    // one excitation, so their force is analysed once (the same numbers as computing it
    // again: the same operations on the same bytes; S_ff adds them up as before). Half
    // the FFTs of a batch.
    struct ForceSpectra {
        std::vector<double> f, fr, fi;
        int b0 = -1, b1 = -1, step = 0;
    };
    static thread_local ForceSpectra fc;
    const int nk = b1 - b0 + 1;
    const bool same_force = fc.b0 == b0 && fc.b1 == b1 && fc.step == step && fc.f.size() == n &&
                            fc.fr.size() == n_seg * static_cast<size_t>(nk) &&
                            std::memcmp(fc.f.data(), f.data(), n * sizeof(double)) == 0;
    if (!same_force) {
        fc.b0 = -1; // filled below
        fc.fr.resize(n_seg * static_cast<size_t>(nk)), fc.fi.resize(n_seg * static_cast<size_t>(nk));
    }
    for (size_t s = 0; s < n_seg; ++s) {
        const size_t a = s * static_cast<size_t>(step);
        double *cr = &fc.fr[s * static_cast<size_t>(nk)], *ci = &fc.fi[s * static_cast<size_t>(nk)];
        if (same_force) {
            for (int k = b0; k <= b1; ++k) fr[k] = cr[k - b0], fi[k] = ci[k - b0];
        } else {
            half_spectrum(f, a, seg_mean(f.data() + a), true);
            for (int k = b0; k <= b1; ++k) cr[k - b0] = fr[k], ci[k - b0] = fi[k];
        }
        half_spectrum(x, a, seg_mean(x.data() + a), false);
    }
    if (!same_force) {
        fc.f.assign(f.begin(), f.end());
        fc.b0 = b0, fc.b1 = b1, fc.step = step;
    }
    out.n_segments = static_cast<int>(n_seg);
    auto H = [&](int k) { return s_ff[k] > 0 ? std::abs(s_fx[k] / s_ff[k]) * p.k_Npm : NAN; };

    // frm.indices
    int ip = k_lo;
    for (int k = k_lo; k <= k_hi; ++k) {
        const double h = H(k);
        if (!std::isfinite(h)) {
            out.why = "H not finite in the band";
            return out;
        }
        if (h > H(ip)) ip = k;
    }
    out.I1 = H(ip);
    out.r_peak = r_of(ip);
    std::vector<double> rb, hb;
    auto interp = [&](double at, int j) { // between bins j and j + 1, as np.interp
        const double slope = (H(j + 1) - H(j)) / (r_of(j + 1) - r_of(j));
        return slope * (at - r_of(j)) + H(j);
    };
    if (r_of(k_lo) > lo) rb.push_back(lo), hb.push_back(interp(lo, k_lo - 1));
    for (int k = k_lo; k <= k_hi; ++k) rb.push_back(r_of(k)), hb.push_back(H(k));
    if (r_of(k_hi) < hi) rb.push_back(hi), hb.push_back(interp(hi, k_hi));
    double i2 = 0;
    for (size_t i = 1; i < rb.size(); ++i) i2 += 0.5 * (hb[i] + hb[i - 1]) * (rb[i] - rb[i - 1]);
    out.I2 = i2;
    out.ok = true;
    return out;
}

} // namespace satmd::emu
