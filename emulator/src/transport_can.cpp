// satmd emulator: the rig on SocketCAN. See satmd_emu/transport_can.hpp.
#include "satmd_emu/transport_can.hpp"

#include <poll.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <deque>
#include <memory>
#include <stdexcept>
#include <vector>

#include <CLI/CLI.hpp>

#include "satmd/can_codec.h"
#include "satmd_emu/link.hpp"
#include "satmd_emu/params.hpp"
#include "satmd_emu/physics.hpp"
#include "satmd_emu/rig_loop.hpp"
#include "satmd_emu/sensors.hpp"

extern "C" {
#include "satmd_io/can_socket.h"
}

namespace satmd::emu {

namespace {

using Clock = std::chrono::steady_clock;

double secs(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

std::string num(double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.9g", v);
    return b;
}

// Round-trip samples [us] -> quantiles (nearest rank).
struct Samples {
    std::vector<float> v;
    void add(double x) { v.push_back(static_cast<float>(x)); }
    double q(double p) const {
        if (v.empty()) return 0.0;
        std::vector<float> s(v);
        const size_t i = static_cast<size_t>(
            std::clamp(std::ceil(p * static_cast<double>(s.size())) - 1.0, 0.0, static_cast<double>(s.size() - 1)));
        std::nth_element(s.begin(), s.begin() + static_cast<long>(i), s.end());
        return s[i];
    }
    double max() const { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }
};

// ---- the codec on SensorFrame / Command ----------------------------------------------
canc_sample_t to_sample(const SensorFrame &f, uint8_t flags) {
    canc_sample_t s{};
    s.seq = static_cast<uint32_t>(f.seq);
    s.sync_flags = flags;
    s.accel.accel_primary_mps2 = f.accel_primary_mps2;
    s.accel.accel_aux_mps2 = f.accel_aux_mps2;
    s.lvdt.lvdt_primary_m = f.lvdt_primary_m;
    s.lvdt.lvdt_rel_m = f.lvdt_rel_m;
    s.exc.accel_shaker_mps2 = f.accel_shaker_mps2;
    s.exc.force_N = f.force_N;
    return s;
}

// What a CAN controller receives for f: every channel through encode -> decode.
// Truth channels do not travel on CAN: zero, as in satmd-ctrl --can.
SensorFrame quantise(const SensorFrame &f, uint64_t &warnings) {
    canc_frame_t fr[4];
    const canc_sample_t s = to_sample(f, 0);
    if (canc_encode_sample(&s, fr) != CANC_OK) ++warnings;
    SensorFrame q = f;
    canc_msg_data_t m;
    for (const canc_frame_t &x : fr) {
        canc_decode(&x, &m);
        if (m.msg == CANC_MSG_RIG_ACCEL) {
            q.accel_primary_mps2 = m.u.accel.accel_primary_mps2;
            q.accel_aux_mps2 = m.u.accel.accel_aux_mps2;
        } else if (m.msg == CANC_MSG_RIG_LVDT) {
            q.lvdt_primary_m = m.u.lvdt.lvdt_primary_m;
            q.lvdt_rel_m = m.u.lvdt.lvdt_rel_m;
        } else if (m.msg == CANC_MSG_RIG_EXC) {
            q.accel_shaker_mps2 = m.u.exc.accel_shaker_mps2;
            q.force_N = m.u.exc.force_N;
        }
    }
    q.disp_m = 0.0f;
    q.vel_mps = 0.0f;
    q.relvel_mps = 0.0f;
    return q;
}

float quantise_cmd(float cmd_V, uint32_t flags) {
    canc_msg_data_t m{};
    m.msg = CANC_MSG_CTRL_CMD;
    m.u.cmd.cmd_V = cmd_V;
    m.u.cmd.flags = static_cast<uint8_t>(flags & 0xFFu);
    canc_frame_t fr;
    canc_encode(&m, &fr);
    canc_decode(&fr, &m);
    return m.u.cmd.cmd_V;
}

// ---- per-sample CSV log ------------------------------------------------------------------
class SampleLog {
public:
    explicit SampleLog(const std::string &path) {
        if (path.empty()) return;
        f_ = std::fopen(path.c_str(), "w");
        if (!f_) throw ConfigError("--can-log " + path + ": cannot open for writing");
        std::fputs("seq,t_s,accel_primary_mps2,accel_aux_mps2,lvdt_primary_m,lvdt_rel_m,accel_shaker_mps2,force_N,"
                   "cmd_V,cmd_seq\n",
                   f_);
    }
    ~SampleLog() {
        if (f_) std::fclose(f_);
    }
    SampleLog(const SampleLog &) = delete;
    SampleLog &operator=(const SampleLog &) = delete;
    // q: the values as they went on the wire (quantised); cmd: the answer (lockstep) or the
    // command applied when the sample was taken (real time)
    void row(const SensorFrame &q, double cmd_V, int64_t cmd_seq) {
        if (!f_) return;
        std::fprintf(f_, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%lld\n", static_cast<long long>(q.seq), q.t_s,
                     static_cast<double>(q.accel_primary_mps2), static_cast<double>(q.accel_aux_mps2),
                     static_cast<double>(q.lvdt_primary_m), static_cast<double>(q.lvdt_rel_m),
                     static_cast<double>(q.accel_shaker_mps2), static_cast<double>(q.force_N), cmd_V,
                     static_cast<long long>(cmd_seq));
    }

private:
    std::FILE *f_ = nullptr;
};

// ---- the bus ---------------------------------------------------------------------------------
class CanBus {
public:
    explicit CanBus(const std::string &iface) {
        char err[300];
        // the controller's blocks: commands 0x0xx, telemetry 0x2xx; our own 0x1xx stays out
        const cansock_filter_t filt[] = {{0x000u, 0x700u}, {0x200u, 0x700u}};
        if (cansock_open(&sock_, iface.c_str(), filt, 2, err, sizeof err) != 0) throw std::runtime_error(err);
        canc_rx_init(&rx_, 3);
        ctrl_.fill(0);
    }
    ~CanBus() { cansock_close(&sock_); }
    CanBus(const CanBus &) = delete;
    CanBus &operator=(const CanBus &) = delete;

    void send(const canc_frame_t &f) { cansock_send(&sock_, &f); }

    void send_sample(const SensorFrame &f, uint8_t flags, double t_s) {
        canc_frame_t fr[4];
        const canc_sample_t s = to_sample(f, flags);
        if (canc_encode_sample(&s, fr) != CANC_OK) ++encode_warnings;
        for (const canc_frame_t &x : fr) send(x);
        if (f.seq % 50 == 0) {
            canc_msg_data_t m{};
            m.msg = CANC_MSG_RIG_TIME;
            m.counter = time_counter_;
            time_counter_ = static_cast<uint8_t>((time_counter_ + 1u) & 0xFu);
            m.u.time.rig_time_us = static_cast<uint64_t>(std::llround(t_s * 1e6));
            canc_frame_t x;
            canc_encode(&m, &x);
            send(x);
        }
    }

    // Read everything available. Commands land in the newest slot (have_cmd).
    void drain() {
        canc_frame_t f;
        uint64_t t_ns = 0;
        for (;;) {
            const cansock_rx_kind_t k = cansock_recv(&sock_, &f, &t_ns);
            if (k == CANSOCK_NONE) return;
            if (k == CANSOCK_FAIL) throw std::runtime_error(std::string("CAN receive on ") + sock_.iface + " failed");
            if (k == CANSOCK_ERROR) {
                std::fprintf(stderr, "rig-emu: CAN error frame on %s: %s\n", sock_.iface,
                             cansock_err_class_name(sock_.last_err_class));
                continue;
            }
            if (k == CANSOCK_OTHER) {
                ++rx_.counters.rx_unknown_id;
                continue;
            }
            canc_msg_data_t m;
            if (canc_rx_accept(&rx_, &f, &m) != CANC_OK) continue;
            switch (m.msg) {
            case CANC_MSG_CTRL_CMD:
                if (have_cmd) {
                    if (keep_all_cmds)
                        cmd_queue.emplace_back(cmd, cmd_rx);
                    else
                        ++cmds_superseded;
                }
                cmd = m.u.cmd;
                cmd_rx = Clock::now();
                have_cmd = true;
                ++cmds_received;
                break;
            case CANC_MSG_CTRL_STATUS:
                status = m.u.status;
                have_status = true;
                break;
            case CANC_MSG_CTRL_COUNTERS:
                if (m.u.counter.index < ctrl_.size()) {
                    ctrl_[m.u.counter.index] = m.u.counter.value;
                    have_counters = true;
                }
                break;
            default:
                ++rx_ignored;
                break;
            }
        }
    }

    // Serve the socket until `due` (or the first command when stop_on_cmd). One
    // ppoll per wait when nothing arrives: syscalls are what a TCG guest pays for.
    void serve_until(Clock::time_point due, bool stop_on_cmd = false) {
        for (;;) {
            const auto now = Clock::now();
            if (now >= due) {
                drain(); // late: take what is there, do not wait
                return;
            }
            const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(due - now).count();
            timespec ts{static_cast<time_t>(left / 1000000000LL), static_cast<long>(left % 1000000000LL)};
            pollfd pf{sock_.fd, POLLIN, 0};
            if (ppoll(&pf, 1, &ts, nullptr) <= 0) return; // due (or a signal)
            drain();
            if (stop_on_cmd && have_cmd) return;
        }
    }

    bool wait_controller(double s) {
        serve_until(Clock::now(), false);
        const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
        while (!have_status && Clock::now() < end) serve_until(std::min(end, Clock::now() + std::chrono::milliseconds(20)));
        return have_status;
    }

    void add_counters(std::vector<std::pair<std::string, double>> &out) const {
        const canc_rx_counters_t &c = rx_.counters;
        out.push_back({"rig_rx_ok", c.rx_ok});
        out.push_back({"rig_rx_crc", c.rx_crc});
        out.push_back({"rig_rx_repeated", c.rx_repeated});
        out.push_back({"rig_rx_sequence", c.rx_sequence});
        out.push_back({"rig_rx_dlc", c.rx_dlc});
        out.push_back({"rig_rx_unknown_id", c.rx_unknown_id});
        out.push_back({"rig_rx_lost", c.rx_lost});
        out.push_back({"rig_rx_kernel_drops", sock_.rx_kernel_drops});
        out.push_back({"rig_rx_error_frames", static_cast<double>(sock_.rx_error_frames)});
        out.push_back({"rig_tx_frames", static_cast<double>(sock_.tx_frames)});
        out.push_back({"rig_tx_retries", static_cast<double>(sock_.tx_retries)});
        out.push_back({"rig_tx_dropped", static_cast<double>(sock_.tx_dropped)});
        out.push_back({"rig_encode_warnings", static_cast<double>(encode_warnings)});
        out.push_back({"rig_cmds_received", static_cast<double>(cmds_received)});
        out.push_back({"rig_cmds_superseded", static_cast<double>(cmds_superseded)});
        if (have_counters)
            for (unsigned i = 0; i < CANC_CNT_COUNT; ++i)
                out.push_back({std::string("can_ctrl_") + canc_counter_name(static_cast<canc_counter_idx_t>(i)),
                               ctrl_[i]});
    }

    const char *iface() const { return sock_.iface; }

    canc_cmd_t cmd{};
    Clock::time_point cmd_rx{};
    bool have_cmd = false;
    bool keep_all_cmds = false; // real time: queue every command (oldest first), newest in cmd
    std::deque<std::pair<canc_cmd_t, Clock::time_point>> cmd_queue;
    canc_status_msg_t status{};
    bool have_status = false, have_counters = false;
    uint64_t cmds_received = 0, cmds_superseded = 0, rx_ignored = 0, encode_warnings = 0;

private:
    cansock_t sock_{};
    canc_rx_t rx_{};
    std::array<double, CANC_CNT_COUNT> ctrl_{};
    uint8_t time_counter_ = 0;
};

class Progress {
public:
    Progress(int mode, std::string what, double total_s)
        : on_(mode > 0 || (mode < 0 && isatty(2))), what_(std::move(what)), total_(total_s) {}
    void update(double t) {
        if (!on_ || t < next_) return;
        next_ = t + 1.0;
        std::fprintf(stderr, "\r%s: %.0f / %.0f s", what_.c_str(), t, total_);
        std::fflush(stderr);
    }
    void done() {
        if (on_) std::fprintf(stderr, "\n");
    }

private:
    bool on_;
    std::string what_;
    double total_, next_ = 0;
};

// ---- lockstep over CAN -----------------------------------------------------------------
class CanLockstepLink final : public ControllerLink {
public:
    CanLockstepLink(const RigConfig &rc, const CanOptions &o, CanBus &bus, SampleLog &log)
        : o_(o), bus_(bus), log_(log),
          n_frames_(static_cast<int64_t>(std::llround(rc.exc.duration_s * rc.sim_rate_hz)) / rc.steps_per_sample),
          progress_(o.progress, "rig-emu: " + rc.model + " can lockstep", rc.exc.duration_s) {}

    Command exchange(const SensorFrame &f) override {
        uint8_t flags = CANC_SYNC_LOCKSTEP;
        if (f.seq + 1 >= n_frames_) flags |= CANC_SYNC_LAST;
        uint64_t w = 0;
        const SensorFrame q = quantise(f, w);
        bus_.have_cmd = false;
        const auto t_send = Clock::now();
        bus_.send_sample(f, flags, f.t_s);
        const uint32_t want = static_cast<uint32_t>(f.seq) & 0xFFFFFFu;
        const auto deadline = t_send + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o_.timeout_s));
        Command c{f.seq, 0.0f, 0u, false};
        bool answered = false;
        for (;;) {
            bus_.serve_until(deadline, true);
            if (!bus_.have_cmd) break; // timeout
            bus_.have_cmd = false;
            if (bus_.cmd.seq != want) {
                ++stale_; // an answer to an older sample (after a timeout): skip it
                continue;
            }
            answered = true;
            rtt_.add(secs(t_send, bus_.cmd_rx) * 1e6);
            if (!std::isfinite(bus_.cmd.cmd_V)) {
                ++invalid_; // INVALID command: hold the previous one
                break;
            }
            if (bus_.cmd.cmd_V > 10.0f) ++out_of_range_; // raw above 10000 (10 V): clamped, counted
            c.cmd_V = std::clamp(bus_.cmd.cmd_V, 0.0f, 10.0f);
            c.flags = bus_.cmd.flags;
            c.valid = true;
            break;
        }
        if (!answered) {
            ++timeouts_;
            if (++timeouts_in_row_ >= o_.max_timeouts)
                throw std::runtime_error("can lockstep: " + std::to_string(timeouts_in_row_) +
                                         " samples in a row without a CTRL_CMD answer within " + num(o_.timeout_s) +
                                         " s on " + bus_.iface() + " (last seq " + std::to_string(f.seq) +
                                         "): is satmd-ctrl --can running in lockstep mode?");
        } else {
            timeouts_in_row_ = 0;
        }
        log_.row(q, c.valid ? c.cmd_V : NAN, c.valid ? f.seq : -1);
        progress_.update(f.t_s);
        return c;
    }

    std::vector<std::pair<std::string, double>> counters() const override {
        std::vector<std::pair<std::string, double>> v = {
            {"timeouts", static_cast<double>(timeouts_)},     {"stale_answers", static_cast<double>(stale_)},
            {"invalid_answers", static_cast<double>(invalid_)}, {"answers_above_10V", static_cast<double>(out_of_range_)},
            {"rtt_median_us", rtt_.q(0.5)},
            {"rtt_p99_us", rtt_.q(0.99)},                       {"rtt_max_us", rtt_.max()},
            {"rtt_samples", static_cast<double>(rtt_.v.size())}};
        bus_.add_counters(v);
        return v;
    }
    std::string name() const override { return "can-lockstep"; }
    void done() { progress_.done(); }

private:
    const CanOptions &o_;
    CanBus &bus_;
    SampleLog &log_;
    int64_t n_frames_;
    uint64_t timeouts_ = 0, stale_ = 0, invalid_ = 0, out_of_range_ = 0;
    int timeouts_in_row_ = 0;
    Samples rtt_;
    Progress progress_;
};

// ---- the wire's quantisation in process ------------------------------------------------
class CanInprocLink final : public ControllerLink {
public:
    CanInprocLink(std::unique_ptr<ControllerLink> inner, SampleLog &log) : inner_(std::move(inner)), log_(log) {}
    Command exchange(const SensorFrame &f) override {
        const SensorFrame q = quantise(f, warnings_);
        Command c = inner_->exchange(q);
        c.cmd_V = quantise_cmd(c.cmd_V, c.flags);
        log_.row(q, c.cmd_V, c.seq);
        return c;
    }
    std::vector<std::pair<std::string, double>> counters() const override {
        auto v = inner_->counters();
        v.push_back({"encode_warnings", static_cast<double>(warnings_)});
        return v;
    }
    std::string name() const override { return "can-inproc"; }

private:
    std::unique_ptr<ControllerLink> inner_;
    SampleLog &log_;
    uint64_t warnings_ = 0;
};

// ---- real time over CAN ----------------------------------------------------------------
struct RtStats {
    uint64_t frames = 0, cmds_applied = 0, cmds_unmatched = 0, late_steps = 0, cmds_invalid = 0, syncs = 0;
    uint64_t cmds_late = 0, cmds_stale = 0, instants_missed = 0, cmds_above_10V = 0;
    double max_lag_s = 0;
    Samples rtt;
};

template <DamperType D>
RunResult realtime_loop(const RigConfig &rc, const CanOptions &o, CanBus &bus, SampleLog &log, RtStats &rt) {
    RunResult res;
    RigLoop<D> rig(rc, res);
    const double h = rig.h();
    const uint64_t n_steps = rig.n_steps();
    const uint64_t sps = rig.steps_per_sample();
    const uint64_t n_frames = n_steps / sps;

    int64_t cmd_seq = -1; // seq answered by the applied command
    // controller.delay_samples = D >= 1 (`delay`): the command answering sample j is
    // due at sample instant j + D, as in lockstep (sample-synchronous output, CANopen
    // SYNC style); it waits in `held` until then, or is applied on arrival when
    // it comes late (counted). D = 0: every command is applied when it arrives.
    const int64_t delay = rc.ctl.delay_samples;
    struct Held {
        int64_t seq;
        double v;
    };
    std::vector<Held> held;
    uint64_t warn = 0;
    auto apply = [&](double v, int64_t seq) {
        rig.set_cmd(v);
        cmd_seq = seq;
        ++rt.cmds_applied;
    };
    // send time of each sample still expected to be answered, by seq mod 2^24
    std::vector<Clock::time_point> sent(8192);
    Progress progress(o.progress, "rig-emu: " + rc.model + " can real time", rc.exc.duration_s);

    // the wall clock is met every sync_steps integration steps (a command that arrived
    // meanwhile is applied there): 1 = every step; coarser where wake-ups are expensive
    const uint64_t sync_steps = static_cast<uint64_t>(
        std::max(1.0, std::round(o.rt_sync_us * 1e-6 * rc.sim_rate_hz)));
    const double sync_s = static_cast<double>(sync_steps) * h;
    prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0); // 1 us: wake-ups on time
    const auto t0 = rig.start();
    for (uint64_t n = 0; n < n_steps; ++n) {
        const double t = rig.t(n);
        if (n % sync_steps == 0) {
            const auto due = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t));
            bus.serve_until(due);
            const double lag = secs(due, Clock::now());
            if (lag > sync_s) ++rt.late_steps;
            rt.max_lag_s = std::max(rt.max_lag_s, lag);
            ++rt.syncs;
        }
        const bool instant = n % sps == 0; // a sample instant
        const int64_t k_now = static_cast<int64_t>(n / sps);
        while (bus.have_cmd || !bus.cmd_queue.empty()) {
            canc_cmd_t c;
            Clock::time_point c_rx;
            if (!bus.cmd_queue.empty()) { // older ones first, the newest is bus.cmd
                c = bus.cmd_queue.front().first;
                c_rx = bus.cmd_queue.front().second;
                bus.cmd_queue.pop_front();
            } else {
                c = bus.cmd;
                c_rx = bus.cmd_rx;
                bus.have_cmd = false;
            }
            const int64_t k_sent = static_cast<int64_t>(rt.frames);
            // the newest sample sent is k_sent - 1; seq travels mod 2^24
            const int64_t back = static_cast<int64_t>((static_cast<uint64_t>(k_sent - 1) - c.seq) & 0xFFFFFFu);
            if (k_sent == 0 || back >= static_cast<int64_t>(sent.size()) || back >= k_sent) {
                ++rt.cmds_unmatched;
                continue;
            }
            const int64_t seq = k_sent - 1 - back;
            rt.rtt.add(secs(sent[static_cast<size_t>(seq) % sent.size()], c_rx) * 1e6);
            if (!std::isfinite(c.cmd_V)) {
                ++rt.cmds_invalid;
                continue;
            }
            if (c.cmd_V > 10.0f) ++rt.cmds_above_10V; // clamped, counted
            const double v = std::clamp(static_cast<double>(c.cmd_V), 0.0, 10.0);
            if (seq <= cmd_seq) {
                ++rt.cmds_stale; // older than the one applied (fixed-rate controller repeating)
                continue;
            }
            if (delay == 0) {
                apply(v, seq);
            } else if (seq + delay > k_now || (seq + delay == k_now && instant)) {
                held.push_back({seq, v}); // on time: wait for its instant
            } else {
                ++rt.cmds_late; // its instant has passed: apply now
                apply(v, seq);
            }
        }
        if (instant && delay > 0) {
            // the commands due at this instant (the newest of them wins)
            size_t keep = 0;
            for (const Held &hd : held) {
                if (hd.seq + delay <= k_now) {
                    if (hd.seq > cmd_seq) apply(hd.v, hd.seq);
                } else {
                    held[keep++] = hd;
                }
            }
            held.resize(keep);
            if (k_now >= delay && cmd_seq < k_now - delay) ++rt.instants_missed; // nothing new for this instant
        }
        rig.begin_step();
        rig.sense();
        if (instant) {
            const uint64_t k = n / sps;
            const SensorFrame f = rig.sample(t, static_cast<int64_t>(k));
            sent[k % sent.size()] = Clock::now();
            bus.send_sample(f, k + 1 >= n_frames ? CANC_SYNC_LAST : 0u, t);
            log.row(quantise(f, warn), rig.cmd_V(), cmd_seq);
            ++rt.frames;
            ++res.counters.frames;
            progress.update(t);
        }
        rig.end_step(t);
    }
    progress.done();
    rig.finish();
    return res;
}

void require_measured_sensing(const RigConfig &rc) {
    if (rc.ctl.sensing != Sensing::Accel || rc.ctl.mode != ControlMode::Sampled)
        throw ConfigError("CAN carries the measured channels only: it needs controller.mode=sampled and "
                          "controller.sensing=accel (e.g. --model fw-davbg); model " + rc.model +
                          " has " + (rc.ctl.mode == ControlMode::Sampled ? "sampled" : "continuous") + " control with " +
                          (rc.ctl.sensing == Sensing::Accel ? "accel" : "ideal") + " sensing");
}

} // namespace

void add_can_options(CLI::App *cmd, CanOptions &o) {
    cmd->add_option("--can", o.iface, "run against satmd-ctrl --can on this SocketCAN interface (e.g. vcan0)");
    cmd->add_flag("--can-realtime", o.realtime, "can: free-run on the wall clock (default: lockstep)");
    cmd->add_option("--can-timeout", o.timeout_s, "can lockstep: wait for each answer [s]")->check(CLI::Range(1e-3, 60.0));
    cmd->add_option("--can-max-timeouts", o.max_timeouts, "can lockstep: consecutive timeouts before aborting")
        ->check(CLI::Range(1, 1000000));
    cmd->add_option("--can-wait", o.wait_ctrl_s, "can: wait for the controller's first CTRL_STATUS [s]")
        ->check(CLI::Range(0.0, 600.0));
    cmd->add_option("--can-sync-us", o.rt_sync_us, "can real time: meet the wall clock every this many us of rig time")
        ->check(CLI::Range(1.0, 100000.0));
    cmd->add_option("--can-log", o.log_path, "can: write every sample as sent (quantised) and its command to this CSV");
}

bool can_selected(const CanOptions &o, const std::string &transport) {
    return !o.iface.empty() || transport == "can-inproc";
}

RunResult run_can(const RigConfig &rc, const CanOptions &o, const std::string &transport, std::string &link_name) {
    require_measured_sensing(rc);
    SampleLog log(o.log_path);
    if (o.iface.empty()) {
        if (transport != "can-inproc")
            throw ConfigError("--transport " + transport + " with CAN: use --can IFACE or --transport can-inproc");
        CanInprocLink link(make_link("inproc", rc), log);
        link_name = link.name();
        return simulate(rc, link, true);
    }
    if (transport != "inproc" && transport != "can")
        throw ConfigError("--can " + o.iface + " with --transport " + transport + ": the CAN transport replaces it");
    CanBus bus(o.iface);
    if (!bus.wait_controller(o.wait_ctrl_s))
        throw std::runtime_error("can: no CTRL_STATUS from a controller on " + o.iface + " within " + num(o.wait_ctrl_s) +
                                 " s: start satmd-ctrl --can " + o.iface + " first");
    if (!o.realtime && bus.status.mode != CANC_MODE_LOCKSTEP)
        throw std::runtime_error(std::string("can: the controller on ") + o.iface +
                                 " runs in fixed-rate mode, a lockstep rig needs satmd-ctrl --mode lockstep "
                                 "(or run this rig with --can-realtime)");
    RunResult r;
    if (!o.realtime) {
        CanLockstepLink link(rc, o, bus, log);
        link_name = link.name();
        r = simulate(rc, link, true);
        link.done();
        bus.serve_until(Clock::now() + std::chrono::milliseconds(300)); // the controller's last counters
        r.link_counters = link.counters();
    } else {
        link_name = "can-realtime";
        bus.keep_all_cmds = true;
        RtStats rt;
        switch (rc.damper.type) {
        case DamperType::LuGre: r = realtime_loop<DamperType::LuGre>(rc, o, bus, log, rt); break;
        case DamperType::Ideal: r = realtime_loop<DamperType::Ideal>(rc, o, bus, log, rt); break;
        case DamperType::None: r = realtime_loop<DamperType::None>(rc, o, bus, log, rt); break;
        }
        bus.serve_until(Clock::now() + std::chrono::milliseconds(300));
        r.link_counters = {{"frames_sent", static_cast<double>(rt.frames)},
                           {"commands_applied", static_cast<double>(rt.cmds_applied)},
                           {"commands_unmatched", static_cast<double>(rt.cmds_unmatched)},
                           {"commands_invalid", static_cast<double>(rt.cmds_invalid)},
                           {"commands_late", static_cast<double>(rt.cmds_late)},
                           {"commands_above_10V", static_cast<double>(rt.cmds_above_10V)},
                           {"commands_stale", static_cast<double>(rt.cmds_stale)},
                           {"instants_without_new_command", static_cast<double>(rt.instants_missed)},
                           {"delay_samples", static_cast<double>(rc.ctl.delay_samples)},
                           {"wall_syncs", static_cast<double>(rt.syncs)},
                           {"late_syncs", static_cast<double>(rt.late_steps)},
                           {"sync_us", o.rt_sync_us},
                           {"max_lag_us", rt.max_lag_s * 1e6},
                           {"rtt_median_us", rt.rtt.q(0.5)},
                           {"rtt_p99_us", rt.rtt.q(0.99)},
                           {"rtt_max_us", rt.rtt.max()},
                           {"rtt_samples", static_cast<double>(rt.rtt.v.size())}};
        bus.add_counters(r.link_counters);
    }
    return r;
}

} // namespace satmd::emu
