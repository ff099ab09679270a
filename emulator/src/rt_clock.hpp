// satmd emulator: the wall clock of the transports (LCM, SocketCAN).
#ifndef SATMD_EMU_RT_CLOCK_HPP
#define SATMD_EMU_RT_CLOCK_HPP

#include <poll.h>

#include <chrono>
#include <ctime>

namespace satmd::emu {

using Clock = std::chrono::steady_clock;

// b - a in seconds.
inline double secs(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// The instant s seconds after t0.
inline Clock::time_point due_at(Clock::time_point t0, double s) {
    return t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// Waits until fd is readable or `deadline` (passed: a poll that does not wait).
// Returns the poll's revents, 0 on timeout or a signal.
inline short wait_fd(int fd, Clock::time_point deadline) {
    const auto now = Clock::now();
    timespec ts{0, 0};
    if (deadline > now) {
        const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - now).count();
        ts.tv_sec = static_cast<time_t>(ns / 1000000000);
        ts.tv_nsec = static_cast<long>(ns % 1000000000);
    }
    pollfd pf{fd, POLLIN, 0};
    return ppoll(&pf, 1, &ts, nullptr) > 0 ? pf.revents : 0;
}

} // namespace satmd::emu

#endif
