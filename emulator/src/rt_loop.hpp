// satmd emulator: the loops a rig runs on a bus (LCM or SocketCAN).
//
// Lockstep: simulate() drives the bus's ControllerLink; each exchange sends
// the frame and waits (Lockstep::await) for the command answering its seq.
// A missing answer is a counted timeout; max_timeouts in a row abort the run
// with the bus's own message, never a hang.
//
// Real time: realtime_loop() free-runs the plant on the wall clock. Step n is
// due at t0 + n h; every sync_steps steps the loop serves the bus until the
// step's wall time (late steps and the largest lag are counted), asks the
// bus's policy to apply what arrived, and at each sample instant sends the
// frame without waiting. A bus (Port) supplies
//
//   void serve_until(Clock::time_point due)          serve the bus until due
//   template <class Rig>
//   void take_commands(Rig &, int64_t k, bool instant,
//                      const SendTimes &, RtStats &) apply arrived commands
//                                                    (k: the current sample)
//   void send(const SensorFrame &, bool last, double cmd_V)  one frame out
//   void on_row(const double *row)                    each analysis row
#ifndef SATMD_EMU_RT_LOOP_HPP
#define SATMD_EMU_RT_LOOP_HPP

#include <sys/prctl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "satmd_emu/ctrl_loss.hpp"
#include "progress.hpp"
#include "rt_clock.hpp"
#include "satmd_emu/config.hpp"
#include "satmd_emu/rig_loop.hpp"
#include "stats.hpp"

namespace satmd::emu {

// Frames in a run: one per sample instant (every integration step in continuous mode).
inline int64_t frame_count(const RigConfig &rc) {
    const auto n_steps = static_cast<int64_t>(std::llround(rc.exc.duration_s * rc.sim_rate_hz));
    const int64_t sps = std::max(1, rc.steps_per_sample);
    return (n_steps + sps - 1) / sps;
}

// The counters of a real-time run; each bus reports the ones its policy uses.
struct RtStats {
    uint64_t frames = 0;          // frames sent
    uint64_t cmds_received = 0;   // LCM: commands from the controller during the run
    uint64_t cmds_applied = 0;    // commands applied to the plant
    uint64_t cmds_unmatched = 0;  // answers to no frame still expected
    uint64_t cmds_invalid = 0;    // answers marked invalid (not finite)
    uint64_t cmds_late = 0;       // applied after their due instant
    uint64_t cmds_stale = 0;      // older than the command applied (LCM: or a repeat of it)
    uint64_t cmds_above_10V = 0;  // CAN: above 10 V (refused)
    uint64_t cmds_out_of_range = 0; // LCM: outside 0 .. 10 V (refused)
    uint64_t instants_missed = 0; // sample instants without a new command due
    uint64_t syncs = 0;           // times the loop met the wall clock
    uint64_t late_steps = 0;      // ... and found itself later than sync_steps steps
    double max_lag_s = 0;
    Latency rtt;
    std::vector<std::pair<std::string, double>> loss_counters; // LossWatch::put
};

// Send time of each frame still expected to be answered, by seq.
class SendTimes {
public:
    explicit SendTimes(size_t slots) : t_(slots) {}
    void stamp(int64_t seq) { t_[static_cast<size_t>(seq) % t_.size()] = Clock::now(); }
    // The send time of frame seq when it is one of the last `slots` of the
    // `frames` sent so far, else nullptr.
    const Clock::time_point *match(int64_t seq, uint64_t frames) const {
        if (seq < 0 || static_cast<uint64_t>(seq) >= frames || frames - static_cast<uint64_t>(seq) > t_.size())
            return nullptr;
        return &t_[static_cast<size_t>(seq) % t_.size()];
    }

private:
    std::vector<Clock::time_point> t_;
};

// The lockstep half both buses share. A Bus supplies
//   bool next_cmd(Clock::time_point deadline)   true: a new command arrived (in bus.cmd, at bus.cmd_rx)
class Lockstep {
public:
    Lockstep(const RigConfig &rc, double timeout_s, int max_timeouts, int progress, std::string what)
        : n_frames_(frame_count(rc)), timeout_s_(timeout_s), max_timeouts_(max_timeouts),
          progress_(progress, std::move(what), rc.exc.duration_s) {}

    bool last(int64_t seq) const { return seq + 1 >= n_frames_; }

    // Serves the bus until the answer to `want` arrives (true, its round trip
    // counted) or the timeout after t_send (false). Answers to other seqs
    // (older frames, after a timeout) are skipped and counted stale.
    template <class Bus, class Seq>
    bool await(Bus &bus, Clock::time_point t_send, Seq want) {
        const auto deadline = due_at(t_send, timeout_s_);
        while (bus.next_cmd(deadline)) {
            if (bus.cmd.seq == want) {
                timeouts_in_row_ = 0;
                rtt_.add(secs(t_send, bus.cmd_rx) * 1e6);
                return true;
            }
            ++stale_;
        }
        return false;
    }
    // A frame without an answer: counted; the max_timeouts-th in a row throws
    // std::runtime_error(why(timeouts in a row)).
    template <class Why>
    void missed(Why &&why) {
        ++timeouts_;
        if (++timeouts_in_row_ >= max_timeouts_) throw std::runtime_error(why(timeouts_in_row_));
    }
    void shown(double t) { progress_.update(t); }
    void done() { progress_.done(); }

    double timeout_s() const { return timeout_s_; }
    uint64_t timeouts() const { return timeouts_; }
    uint64_t stale() const { return stale_; }
    const Latency &rtt() const { return rtt_; }

private:
    int64_t n_frames_;
    double timeout_s_;
    int max_timeouts_;
    int timeouts_in_row_ = 0;
    uint64_t timeouts_ = 0, stale_ = 0;
    Latency rtt_;
    Progress progress_;
};

struct RtLoopSpec {
    std::string what;        // progress label
    int progress = -1;       // Progress mode
    uint64_t sync_steps = 1; // meet the wall clock every this many integration steps
    size_t send_slots = 4096; // frames whose send time is kept for the round trip
    LossPolicy loss{};        // a controller that stops answering (ctrl_loss.hpp)
};

template <DamperType D, class Port>
RunResult realtime_loop(const RigConfig &rc, Port &port, const RtLoopSpec &spec, RtStats &rt) {
    RunResult res;
    RigLoop<D> rig(rc, res);
    const uint64_t n_steps = rig.n_steps();
    const uint64_t sps = rig.steps_per_sample();
    const uint64_t sync_steps = spec.sync_steps;
    const double sync_s = static_cast<double>(sync_steps) * rig.h();
    const int64_t n_frames = frame_count(rc);
    SendTimes sent(spec.send_slots);
    Progress progress(spec.progress, spec.what, rc.exc.duration_s);
    auto on_row = [&](const double *row) { port.on_row(row); };

    LossWatch loss(spec.loss, sps, rig.h());
    uint64_t n_done = n_steps;
    prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0); // 1 us: wake-ups on time
    const auto t0 = rig.start();
    for (uint64_t n = 0; n < n_steps; ++n) {
        const double t = rig.t(n);
        if (n % sync_steps == 0) {
            const auto due = due_at(t0, t);
            port.serve_until(due); // commands that arrive meanwhile are applied below
            const double lag = secs(due, Clock::now());
            if (lag > sync_s) ++rt.late_steps;
            rt.max_lag_s = std::max(rt.max_lag_s, lag);
            ++rt.syncs;
        }
        const bool instant = n % sps == 0;
        const auto k = static_cast<int64_t>(n / sps);
        port.take_commands(rig, k, instant, sent, rt);
        if (loss.step(n, rt.cmds_applied, rig)) {
            n_done = n;
            break;
        }
        rig.begin_step();
        rig.sense();
        if (instant) {
            const SensorFrame f = rig.sample(t, k);
            sent.stamp(k);
            port.send(f, k + 1 >= n_frames, rig.cmd_V());
            ++rt.frames;
            ++res.counters.frames;
            progress.update(t);
        }
        rig.end_step(t, on_row);
    }
    progress.done();
    rig.finish(n_done);
    loss.put(rt.loss_counters);
    if (loss.aborted())
        res.failure = "real time: the controller was lost at t = " + std::to_string(loss.first_s()) +
                      " s (no valid command for " + std::to_string(spec.loss.periods) +
                      " controller periods); the run stopped there";
    return res;
}

// realtime_loop for the run's damper model.
template <class Port>
RunResult run_realtime(const RigConfig &rc, Port &port, const RtLoopSpec &spec, RtStats &rt) {
    return with_damper(rc.damper.type,
                       [&](auto d) { return realtime_loop<decltype(d)::value>(rc, port, spec, rt); });
}

} // namespace satmd::emu

#endif
