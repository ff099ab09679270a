// satmd emulator: latency samples of a run (round trips, in microseconds).
#ifndef SATMD_EMU_STATS_HPP
#define SATMD_EMU_STATS_HPP

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace satmd::emu {

// The first kExact samples are kept, quantiles by nearest rank; beyond them (a long run:
// 131 s at 500 Hz) every sample goes into a fixed histogram of 0.5 % wide log bins from
// 0.01 us to 10 s, quantiles by nearest rank to within 0.25 %: memory bounded by kExact,
// whatever the run's length. max() is always exact.
class Latency {
public:
    static constexpr size_t kExact = size_t{1} << 16;

    void add(double us) {
        max_ = n_ == 0 ? us : std::max(max_, us);
        ++n_;
        if (hist_.empty() && us_.size() < kExact) {
            us_.push_back(static_cast<float>(us));
            return;
        }
        if (hist_.empty()) {
            hist_.assign(kBins, 0u);
            for (float v : us_) ++hist_[bin(v)];
            us_.clear();
            us_.shrink_to_fit();
        }
        ++hist_[bin(us)];
    }
    size_t count() const { return n_; }
    double q(double p) const {
        if (n_ == 0) return 0.0;
        const double r = std::ceil(p * static_cast<double>(n_));
        const size_t i = static_cast<size_t>(std::clamp(r - 1.0, 0.0, static_cast<double>(n_ - 1)));
        if (hist_.empty()) {
            std::vector<float> s(us_);
            std::nth_element(s.begin(), s.begin() + static_cast<long>(i), s.end());
            return s[i];
        }
        uint64_t seen = 0;
        for (size_t b = 0; b < kBins; ++b) {
            seen += hist_[b];
            if (seen > i) return std::min(max_, kLo * std::pow(kRatio, static_cast<double>(b) + 0.5));
        }
        return max_;
    }
    double max() const { return n_ == 0 ? 0.0 : max_; }

    // PREFIX_median_us, PREFIX_p99_us, PREFIX_max_us (and PREFIX_samples) for a run's counters.
    void put(std::vector<std::pair<std::string, double>> &out, const std::string &prefix, bool with_count) const {
        out.push_back({prefix + "_median_us", q(0.5)});
        out.push_back({prefix + "_p99_us", q(0.99)});
        out.push_back({prefix + "_max_us", max()});
        if (with_count) out.push_back({prefix + "_samples", static_cast<double>(count())});
    }

private:
    static constexpr double kLo = 0.01, kRatio = 1.005;
    static constexpr size_t kBins = 4160; // kLo x kRatio^kBins > 1e7 us
    static size_t bin(double us) {
        if (!(us > kLo)) return 0;
        const double b = std::floor(std::log(us / kLo) / std::log(kRatio));
        return static_cast<size_t>(std::min(b, static_cast<double>(kBins - 1)));
    }
    std::vector<float> us_;
    std::vector<uint32_t> hist_;
    size_t n_ = 0;
    double max_ = 0.0;
};

} // namespace satmd::emu

#endif
