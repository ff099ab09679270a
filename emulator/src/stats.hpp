// satmd emulator: latency samples of a run (round trips, in microseconds).
#ifndef SATMD_EMU_STATS_HPP
#define SATMD_EMU_STATS_HPP

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace satmd::emu {

// Every sample is kept (at most a few 1e5 per run); quantiles by nearest rank.
class Latency {
public:
    void add(double us) { us_.push_back(static_cast<float>(us)); }
    size_t count() const { return us_.size(); }
    double q(double p) const {
        if (us_.empty()) return 0.0;
        std::vector<float> s(us_);
        const double r = std::ceil(p * static_cast<double>(s.size()));
        const size_t i = static_cast<size_t>(std::clamp(r - 1.0, 0.0, static_cast<double>(s.size() - 1)));
        std::nth_element(s.begin(), s.begin() + static_cast<long>(i), s.end());
        return s[i];
    }
    double max() const { return us_.empty() ? 0.0 : *std::max_element(us_.begin(), us_.end()); }

    // PREFIX_median_us, PREFIX_p99_us, PREFIX_max_us (and PREFIX_samples) for a run's counters.
    void put(std::vector<std::pair<std::string, double>> &out, const std::string &prefix, bool with_count) const {
        out.push_back({prefix + "_median_us", q(0.5)});
        out.push_back({prefix + "_p99_us", q(0.99)});
        out.push_back({prefix + "_max_us", max()});
        if (with_count) out.push_back({prefix + "_samples", static_cast<double>(count())});
    }

private:
    std::vector<float> us_;
};

} // namespace satmd::emu

#endif
