// satmd emulator: one line of progress on stderr for runs on a bus.
#ifndef SATMD_EMU_PROGRESS_HPP
#define SATMD_EMU_PROGRESS_HPP

#include <string>

#include "rt_clock.hpp"

namespace satmd::emu {

// "\r" updates at most 4 times a second: rig time, share done, speed against real time.
class Progress {
public:
    // mode: -1 when stderr is a terminal, 0 off, 1 on.
    Progress(int mode, std::string what, double total_s);
    void update(double sim_s);
    void done();

private:
    std::string what_;
    double total_;
    bool on_, shown_ = false;
    Clock::time_point t0_, last_;
};

} // namespace satmd::emu

#endif
