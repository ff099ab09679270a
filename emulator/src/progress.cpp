// satmd emulator: progress line. See progress.hpp.
#include "progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace satmd::emu {

Progress::Progress(int mode, std::string what, double total_s) : what_(std::move(what)), total_(total_s) {
    on_ = mode > 0 || (mode < 0 && isatty(STDERR_FILENO));
    t0_ = last_ = Clock::now();
}

void Progress::update(double sim_s) {
    if (!on_) return;
    const auto now = Clock::now();
    if (secs(last_, now) < 0.25) return;
    last_ = now;
    const double wall = secs(t0_, now);
    std::fprintf(stderr, "\r%s: %7.1f / %.1f s  %3.0f %%  %6.1fx real time ", what_.c_str(), sim_s, total_,
                 100.0 * sim_s / total_, wall > 0 ? sim_s / wall : 0.0);
    shown_ = true;
}

void Progress::done() {
    if (shown_) std::fprintf(stderr, "\n");
}

} // namespace satmd::emu
