// satmd emulator: the excitation.* keys into an ExcitationConfig: the sweep,
// the frequency steps, the random force's table and a force file.
#include <algorithm>
#include <cmath>
#include <complex>
#include <list>
#include <mutex>
#include <random>
#include <sstream>

#include "force_file.hpp"
#include "satmd_emu/config.hpp"

namespace satmd::emu {

namespace {

constexpr double kTwoPi = 6.28318530717958647692;

[[noreturn]] void excitation_fail(const std::string &msg) { throw ConfigError(msg); }

bool parse_num(const std::string &s, double &out) {
    const char *b = s.c_str();
    char *e = nullptr;
    out = std::strtod(b, &e);
    while (*e == ' ') ++e;
    return e != b && *e == '\0' && std::isfinite(out);
}

// One step "t:f", or with dwell_s > 0 a bare frequency "f" starting at i dwell_s.
FreqStep parse_step(const std::string &what, const std::string &item, size_t i, double dwell_s) {
    const auto colon = item.find(':');
    FreqStep s{};
    const bool ok = dwell_s > 0 ? colon == std::string::npos && parse_num(item, s.f_hz)
                                : colon != std::string::npos && parse_num(item.substr(0, colon), s.t_s) &&
                                      parse_num(item.substr(colon + 1), s.f_hz);
    if (!ok)
        excitation_fail(what + ": step '" + item + "' is not " +
             (dwell_s > 0 ? "FREQ_HZ (excitation.dwell_s=" + fmt_num(dwell_s) + " gives the times; 0 = TIME_S:FREQ_HZ)"
                          : std::string("TIME_S:FREQ_HZ (e.g. 0:22,60:23.1)")));
    if (dwell_s > 0) s.t_s = static_cast<double>(i) * dwell_s;
    return s;
}

// "t:f,t:f,..." (or "f,f,..." every dwell_s): the first at t = 0, times
// increasing and inside the run.
std::vector<FreqStep> parse_steps(const std::string &text, double dwell_s, double duration_s) {
    const std::string what = "excitation.steps=" + text;
    std::vector<FreqStep> steps;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        const FreqStep s = parse_step(what, item, steps.size(), dwell_s);
        if (s.f_hz <= 0 || s.f_hz > 1e4) excitation_fail(what + ": frequency " + fmt_num(s.f_hz) + " out of range (0, 10000]");
        if (steps.empty() && s.t_s != 0) excitation_fail(what + ": the first step starts at 0 s, not " + fmt_num(s.t_s));
        if (!steps.empty() && s.t_s <= steps.back().t_s)
            excitation_fail(what + ": times must increase strictly (" + fmt_num(steps.back().t_s) + " then " + fmt_num(s.t_s) + ")");
        if (s.t_s >= duration_s)
            excitation_fail(what + ": step at " + fmt_num(s.t_s) + " s is not inside the run (excitation.duration_s=" +
                 fmt_num(duration_s) + ")");
        steps.push_back(s);
    }
    if (steps.empty()) excitation_fail("excitation.steps: empty; kind steps needs TIME_S:FREQ_HZ,... (e.g. 0:22,60:23.1)");
    return steps;
}

// In-place radix-2 FFT, sign +1 (inverse, unscaled). Each stage's twiddles w_k come from
// the recurrence w_0 = 1, w_k = w_{k-1} wl, computed once per stage (the same values every
// block recomputed before), and the products are written out as (ac - bd, ad + bc):
// std::complex's operator* gives exactly that for finite operands (its NaN recovery,
// __muldc3, only acts when the result is NaN, which a draw of finite normals cannot give),
// so the table is bit-identical to the one the naive loop made, at a fraction of the cost.
void inverse_fft(std::vector<std::complex<double>> &a) {
    const size_t n = a.size();
    for (size_t i = 1, j = 0; i < n; ++i) {
        size_t bit = n >> 1;
        for (; j & bit; bit >>= 1) j ^= bit;
        j ^= bit;
        if (i < j) std::swap(a[i], a[j]);
    }
    std::vector<double> wr(n / 2 + 1), wi(n / 2 + 1);
    double *const d = reinterpret_cast<double *>(a.data()); // [re, im] pairs (std::complex layout)
    for (size_t len = 2; len <= n; len <<= 1) {
        const std::complex<double> wl = std::polar(1.0, kTwoPi / static_cast<double>(len));
        const double lr = wl.real(), li = wl.imag();
        const size_t half = len / 2;
        double cr = 1.0, ci = 0.0;
        for (size_t k = 0; k < half; ++k) {
            wr[k] = cr;
            wi[k] = ci;
            const double nr = cr * lr - ci * li, ni = cr * li + ci * lr;
            cr = nr;
            ci = ni;
        }
        for (size_t i = 0; i < n; i += len) {
            double *lo = d + 2 * i, *hi = d + 2 * (i + half);
            for (size_t k = 0; k < half; ++k) {
                const double ur = lo[2 * k], ui = lo[2 * k + 1];
                const double xr = hi[2 * k], xi = hi[2 * k + 1];
                const double vr = xr * wr[k] - xi * wi[k], vi = xr * wi[k] + xi * wr[k];
                lo[2 * k] = ur + vr;
                lo[2 * k + 1] = ui + vi;
                hi[2 * k] = ur - vr;
                hi[2 * k + 1] = ui - vi;
            }
        }
    }
}

// Gaussian noise with a flat spectrum in [lo, hi] and zero outside (drawn in
// the frequency domain), scaled to exactly rms_N over the run, as a table.
std::shared_ptr<const ForceTable> random_table(const ExcitationConfig &e, uint64_t seed) {
    auto tb = std::make_shared<ForceTable>();
    tb->rate_hz = std::max(1000.0, 20.0 * e.band_hi_hz); // as check_random
    tb->cubic = true;
    const auto used = static_cast<size_t>(std::ceil(e.duration_s * tb->rate_hz)) + 3;
    size_t n = 1;
    while (n < used) n <<= 1;
    std::vector<std::complex<double>> spec(n);
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> gauss(0.0, 1.0);
    const double df = tb->rate_hz / static_cast<double>(n);
    for (size_t k = 1; k < n / 2; ++k) {
        const double f = static_cast<double>(k) * df;
        if (f < e.band_lo_hz || f > e.band_hi_hz) continue;
        const double re = gauss(rng), im = gauss(rng);
        spec[k] = {re, im};
    }
    inverse_fft(spec);
    tb->f_N.resize(used);
    double ss = 0;
    size_t in_run = 0;
    for (size_t i = 0; i < used; ++i) {
        tb->f_N[i] = spec[i].real();
        if (static_cast<double>(i) > e.duration_s * tb->rate_hz) continue;
        ss += tb->f_N[i] * tb->f_N[i];
        ++in_run;
    }
    const double scale = ss > 0 ? e.rms_N / std::sqrt(ss / static_cast<double>(in_run)) : 0.0;
    for (double &v : tb->f_N) v *= scale;
    return tb;
}

// The tables drawn lately, by what decides them (the band, the length, the RMS, the seed):
// rig-emu serve runs the same random force for every model of a suite scenario, and the
// draw (an FFT of up to 2^22 points) cost as much as a tenth of such a run. A table is
// immutable once made (shared_ptr<const>), so a kept one is the same numbers.
// At most kRandomKeepBytes of tables are kept, the least recently used dropped first.
struct RandomKey {
    double lo, hi, duration, rms;
    uint64_t seed;
    bool operator==(const RandomKey &o) const {
        return lo == o.lo && hi == o.hi && duration == o.duration && rms == o.rms && seed == o.seed;
    }
};
constexpr size_t kRandomKeepBytes = size_t{96} << 20;

std::mutex random_mu;
std::list<std::pair<RandomKey, std::shared_ptr<const ForceTable>>> random_kept; // most recent first

std::shared_ptr<const ForceTable> random_table_kept(const ExcitationConfig &e, uint64_t seed) {
    const RandomKey key{e.band_lo_hz, e.band_hi_hz, e.duration_s, e.rms_N, seed};
    {
        std::lock_guard<std::mutex> g(random_mu);
        for (auto it = random_kept.begin(); it != random_kept.end(); ++it)
            if (it->first == key) {
                random_kept.splice(random_kept.begin(), random_kept, it);
                return random_kept.front().second;
            }
    }
    auto tb = random_table(e, seed);
    std::lock_guard<std::mutex> g(random_mu);
    random_kept.emplace_front(key, tb);
    size_t bytes = 0;
    for (auto it = random_kept.begin(); it != random_kept.end();) {
        bytes += it->second->f_N.size() * sizeof(double);
        it = bytes > kRandomKeepBytes && it != random_kept.begin() ? random_kept.erase(it) : std::next(it);
    }
    return tb;
}

void check_random(const ExcitationConfig &e, double sim_rate_hz) {
    if (e.band_hi_hz <= e.band_lo_hz)
        excitation_fail("excitation.band_hi_hz=" + fmt_num(e.band_hi_hz) + ": must exceed excitation.band_lo_hz=" +
             fmt_num(e.band_lo_hz));
    if (e.band_hi_hz > 0.05 * sim_rate_hz)
        excitation_fail("excitation.band_hi_hz=" + fmt_num(e.band_hi_hz) + ": out of range (band_lo_hz, " +
             fmt_num(0.05 * sim_rate_hz) + "] for sim.rate_hz=" + fmt_num(sim_rate_hz));
    const double rate = std::max(1000.0, 20.0 * e.band_hi_hz), max_points = 4194304.0; // 2^22
    if (e.duration_s * rate > max_points)
        excitation_fail("excitation.duration_s=" + fmt_num(e.duration_s) + ": a random force is drawn in one piece of at most " +
             fmt_num(max_points) + " points, " + fmt_num(max_points / rate) + " s at band_hi_hz=" +
             fmt_num(e.band_hi_hz));
    if (e.band_hi_hz - e.band_lo_hz < 2.0 / e.duration_s)
        excitation_fail("excitation.band_hi_hz=" + fmt_num(e.band_hi_hz) + ": the band is narrower than 2 / duration_s (" +
             fmt_num(2.0 / e.duration_s) + " Hz); use kind sine");
}

} // namespace

void forget_random_tables() {
    std::lock_guard<std::mutex> g(random_mu);
    random_kept.clear();
}

ExcitationConfig resolve_excitation(const ParamSet &ps, double detune_factor, double sim_rate_hz) {
    ExcitationConfig e{};
    const std::string &kind = ps.text("excitation.kind");
    e.kind = kind == "sine"     ? ExcitationKind::Sine
             : kind == "steps"  ? ExcitationKind::Steps
             : kind == "random" ? ExcitationKind::Random
             : kind == "file"   ? ExcitationKind::File
             : kind == "unbalance" ? ExcitationKind::Unbalance
                                : ExcitationKind::Chirp;
    e.f_start_hz = ps.num("excitation.f_start") * detune_factor; // the sweep follows the structure
    e.f_stop_hz = ps.num("excitation.f_stop") * detune_factor;
    e.duration_s = ps.num("excitation.duration_s");
    e.amplitude_N = ps.num("excitation.amplitude_n");
    e.ramp_s = ps.num("excitation.ramp_s");
    e.freq_hz = ps.num("excitation.freq_hz");
    e.band_lo_hz = ps.num("excitation.band_lo_hz");
    e.band_hi_hz = ps.num("excitation.band_hi_hz");
    e.rms_N = ps.num("excitation.rms_n");
    e.freq2_hz = ps.num("excitation.freq2_hz");
    e.amplitude2_N = ps.num("excitation.amplitude2_n");
    e.me_kgm = ps.num("excitation.me_kgm");
    switch (e.kind) {
    case ExcitationKind::Chirp:
        if (e.f_stop_hz == e.f_start_hz)
            excitation_fail("excitation.f_stop=" + fmt_num(e.f_stop_hz) + ": equals excitation.f_start (a sweep up needs "
                 "f_stop > f_start, down f_stop < f_start; a fixed frequency is kind sine)");
        break;
    case ExcitationKind::Steps:
        e.steps = parse_steps(ps.text("excitation.steps"), ps.num("excitation.dwell_s"), e.duration_s);
        break;
    case ExcitationKind::Random:
        check_random(e, sim_rate_hz);
        e.table = random_table_kept(e, static_cast<uint64_t>(ps.num("excitation.seed")));
        break;
    case ExcitationKind::File:
        e.table = read_force_file(ps.text("excitation.file"), ps.num("excitation.file_rate_hz"));
        break;
    case ExcitationKind::Sine: break;
    case ExcitationKind::Unbalance: {
        const std::string &prof = ps.text("excitation.speed_profile");
        e.profile = prof == "down" ? SpeedProfile::Down : prof == "steady" ? SpeedProfile::Steady
                    : prof == "steps" ? SpeedProfile::Steps : SpeedProfile::Up;
        if (e.profile == SpeedProfile::Up || e.profile == SpeedProfile::Down) {
            if (e.f_stop_hz == e.f_start_hz)
                excitation_fail("excitation.f_stop=" + fmt_num(e.f_stop_hz) + ": equals excitation.f_start (a speed ramp "
                     "needs two speeds; a constant speed is excitation.speed_profile=steady)");
            const double lo = std::min(e.f_start_hz, e.f_stop_hz), hi = std::max(e.f_start_hz, e.f_stop_hz);
            e.f_start_hz = e.profile == SpeedProfile::Up ? lo : hi;
            e.f_stop_hz = e.profile == SpeedProfile::Up ? hi : lo;
        } else if (e.profile == SpeedProfile::Steps) {
            e.steps = parse_steps(ps.text("excitation.steps"), ps.num("excitation.dwell_s"), e.duration_s);
        }
        if (e.me_kgm <= 0) excitation_fail("excitation.me_kgm=" + fmt_num(e.me_kgm) + ": out of range (0, 100] for kind unbalance");
        break;
    }
    }
    return e;
}

} // namespace satmd::emu
