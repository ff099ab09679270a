// satmd emulator: the rig on LCM. See satmd_emu/transport_lcm.hpp.
#include "satmd_emu/transport_lcm.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <vector>

#include <CLI/CLI.hpp>
#include <lcm/lcm-cpp.hpp>

#include "satmd/ctl.h"
#include "satmd/ctrl_status.hpp"
#include "satmd/damper_cmd.hpp"
#include "satmd/rig_truth.hpp"
#include "satmd/run_info.hpp"
#include "satmd/sensor_frame.hpp"
#include "satmd_emu/physics.hpp"
#include "satmd_emu/rig_loop.hpp"
#include "satmd_emu/sensors.hpp"
#include "satmd_io/udpm_direct.h"

namespace satmd::emu {

namespace {

const char *const kChSensor = "SATMD_SENSOR";
const char *const kChCmd = "SATMD_CMD";
const char *const kChStatus = "SATMD_STATUS";
const char *const kChTruth = "SATMD_TRUTH";
const char *const kChRun = "SATMD_RUN";

using Clock = std::chrono::steady_clock;

int64_t wall_utime() {
    timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

double secs(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// Latency samples [us] -> median / p99 (kept whole: at most a few 1e5 values).
struct Latency {
    std::vector<float> us;
    void add(double v) { us.push_back(static_cast<float>(v)); }
    double q(double p) const { // nearest rank
        if (us.empty()) return 0.0;
        std::vector<float> s(us);
        const double r = std::ceil(p * static_cast<double>(s.size()));
        const size_t i = static_cast<size_t>(std::clamp(r - 1.0, 0.0, static_cast<double>(s.size() - 1)));
        std::nth_element(s.begin(), s.begin() + static_cast<long>(i), s.end());
        return s[i];
    }
    double max() const { return us.empty() ? 0.0 : *std::max_element(us.begin(), us.end()); }
};

// Where messages go: the LCM bus, or a log file written directly (in-process runs).
class Sink {
public:
    Sink(lcm::LCM *bus, const std::string &log_path) : bus_(bus) {
        if (!log_path.empty()) {
            log_ = std::make_unique<lcm::LogFile>(log_path, "w");
            if (!log_->good()) throw std::runtime_error("cannot write LCM log '" + log_path + "'");
        }
    }
    template <class M> void put(const char *channel, const M &m) {
        if (bus_) bus_->publish(channel, &m);
        if (log_) {
            const int n = m.getEncodedSize();
            buf_.resize(static_cast<size_t>(n));
            m.encode(buf_.data(), 0, n);
            lcm::LogEvent ev;
            ev.eventnum = events_++;
            ev.timestamp = wall_utime();
            ev.channel = channel;
            ev.datalen = n;
            ev.data = buf_.data();
            log_->writeEvent(&ev);
        }
    }

private:
    lcm::LCM *bus_;
    std::unique_ptr<lcm::LogFile> log_;
    std::vector<unsigned char> buf_;
    int64_t events_ = 0;
};

// Rows of the analysis series -> rig_truth batches; run_info at start, every
// second of rig time and at the end.
class Recorder {
public:
    Recorder(const RigConfig &rc, const RunDescription &d, const std::string &transport, Sink &sink, int truth_frames)
        : rc_(rc), exc_(rc.exc), sink_(sink), t_begin_(Clock::now()) {
        const bool sampled = rc.ctl.mode == ControlMode::Sampled;
        ctrl_rate_hz_ = sampled ? rc.ctl.rate_hz : rc.sim_rate_hz;
        const int per_frame = sampled ? std::max(1, rc.steps_per_sample / std::max(1, rc.steps_per_analysis)) : 4;
        batch_n_ = per_frame * std::max(1, truth_frames);
        info_.model = d.model;
        info_.transport = transport;
        info_.k_Npm = rc.plant.k_Npm;
        info_.analysis_rate_hz = rc.analysis_rate_hz;
        info_.sim_rate_hz = rc.sim_rate_hz;
        info_.ctrl_rate_hz = ctrl_rate_hz_;
        info_.params_json = d.params_json;
        info_.counters_json = "{}";
        publish_info(0.0, false);
        reset_batch();
    }
    double ctrl_rate_hz() const { return ctrl_rate_hz_; }
    void set_seq(int64_t seq) { seq_ = seq; }

    void row(const double *r) {
        m_.t_s.push_back(r[0]);
        m_.force_N.push_back(r[1]);
        m_.x_m.push_back(r[2]);
        m_.xd_mps.push_back(r[3]);
        m_.xa_m.push_back(r[4]);
        m_.xad_mps.push_back(r[5]);
        m_.damper_force_N.push_back(r[6]);
        m_.cmd_V.push_back(r[7]);
        m_.f_exc_hz.push_back(exc_.inst_freq_hz(r[0]));
        if (static_cast<int>(m_.t_s.size()) >= batch_n_) flush();
        if (r[0] >= next_info_s_) {
            publish_info(r[0], false);
            next_info_s_ += 1.0;
        }
        sim_s_ = r[0];
    }
    void flush() {
        if (m_.t_s.empty()) return;
        m_.utime = wall_utime();
        m_.seq = seq_;
        m_.n = static_cast<int32_t>(m_.t_s.size());
        sink_.put(kChTruth, m_);
        index_ += m_.n;
        reset_batch();
    }
    void finish(double sim_s, const std::string &counters_json) {
        flush();
        info_.counters_json = counters_json;
        publish_info(sim_s, true);
    }

private:
    void reset_batch() {
        m_ = satmd::rig_truth();
        m_.first_index = index_;
        m_.analysis_rate_hz = rc_.analysis_rate_hz;
        for (auto *v : {&m_.t_s, &m_.force_N, &m_.x_m, &m_.xd_mps, &m_.xa_m, &m_.xad_mps,
                        &m_.damper_force_N, &m_.cmd_V, &m_.f_exc_hz})
            v->reserve(static_cast<size_t>(batch_n_));
    }
    void publish_info(double sim_s, bool final_) {
        info_.utime = wall_utime();
        info_.sim_s = sim_s;
        info_.wall_s = secs(t_begin_, Clock::now());
        info_.is_final = final_;
        sink_.put(kChRun, info_);
    }
    const RigConfig &rc_;
    Excitation exc_;
    Sink &sink_;
    Clock::time_point t_begin_;
    double ctrl_rate_hz_;
    int batch_n_;
    satmd::rig_truth m_;
    satmd::run_info info_;
    int64_t index_ = 0, seq_ = -1;
    double next_info_s_ = 1.0, sim_s_ = 0.0;
};

// One-line progress on stderr: "\r" updates at most 4 times a second.
class Progress {
public:
    Progress(int mode, std::string what, double total_s) : what_(std::move(what)), total_(total_s) {
        on_ = mode > 0 || (mode < 0 && isatty(STDERR_FILENO));
        t0_ = last_ = Clock::now();
    }
    void update(double sim_s) {
        if (!on_) return;
        const auto now = Clock::now();
        if (secs(last_, now) < 0.25) return;
        last_ = now;
        const double wall = secs(t0_, now);
        std::fprintf(stderr, "\r%s: %7.1f / %.1f s  %3.0f %%  %6.1fx real time ", what_.c_str(), sim_s, total_,
                     100.0 * sim_s / total_, wall > 0 ? sim_s / wall : 0.0);
        shown_ = true;
    }
    void done() {
        if (shown_) std::fprintf(stderr, "\n");
    }

private:
    std::string what_;
    double total_;
    bool on_, shown_ = false;
    Clock::time_point t0_, last_;
};

std::string fmt(double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.10g", v);
    return b;
}

// With a udpm URL the rig reads the group's socket itself (udpm_direct.h, shared
// with satmd-ctrl and satmd-logger) and skips other channels in place: liblcm's
// receive thread and pipe cost a context switch on the lockstep loop's CPU per
// datagram. Only short (unfragmented) messages are taken: damper_cmd and
// ctrl_status always are. SATMD_LCM_DIRECT=0 keeps liblcm's receive path.

// The LCM side shared by lockstep and real time.
class Bus {
public:
    explicit Bus(const LcmOptions &o) : url_(o.url.empty() ? (std::getenv("LCM_DEFAULT_URL") ? std::getenv("LCM_DEFAULT_URL") : "") : o.url),
                                        lcm_(url_) {
        if (!lcm_.good())
            throw std::runtime_error("cannot open LCM on '" + (url_.empty() ? std::string("(default)") : url_) +
                                     "' (a udpm:// URL needs multicast on lo: see tools/satmd_tools/lcm_netns.py)");
        rx_fd_ = udpm_direct_open(url_.c_str(), false);
        if (rx_fd_ < 0) {
            lcm_.subscribe(kChCmd, &Bus::on_cmd, this);
            lcm_.subscribe(kChStatus, &Bus::on_status, this);
        } else {
            rx_buf_.resize(65536);
        }
    }
    ~Bus() {
        if (rx_fd_ >= 0) ::close(rx_fd_);
    }
    Bus(const Bus &) = delete;
    Bus &operator=(const Bus &) = delete;
    lcm::LCM &lcm() { return lcm_; }
    const std::string &url() const { return url_; }

    // Wait for a first ctrl_status (the controller is up and subscribed).
    bool wait_controller(double wait_s) {
        const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait_s));
        while (!have_status_)
            if (!serve_until(deadline) && Clock::now() >= deadline) return false;
        return true;
    }
    // Serve LCM until `deadline` or until a message arrived (returns true).
    bool serve_until(Clock::time_point deadline) {
        if (rx_fd_ >= 0) {
            for (;;) {
                if (take_one()) return true;
                if (errno_ != EAGAIN && errno_ != EWOULDBLOCK && errno_ != 0) return false;
                if (!wait_fd(rx_fd_, deadline)) return false;
            }
        }
        if (!wait_fd(lcm_.getFileno(), deadline)) return false;
        lcm_.handle();
        return true;
    }

    // newest command received
    bool have_cmd = false;
    satmd::damper_cmd cmd;
    Clock::time_point cmd_rx;
    uint64_t cmds_rx = 0;
    satmd::ctrl_status status;
    bool have_status_ = false;
    // direct receive: datagrams skipped (other channels / not LCM short messages / undecodable)
    uint64_t rx_foreign = 0, rx_bad = 0;

private:
    static bool wait_fd(int fd, Clock::time_point deadline) {
        const auto now = Clock::now();
        timespec ts{0, 0};
        if (deadline > now) {
            const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - now).count();
            ts.tv_sec = static_cast<time_t>(ns / 1000000000);
            ts.tv_nsec = static_cast<long>(ns % 1000000000);
        }
        pollfd pf{fd, POLLIN, 0};
        const int r = ppoll(&pf, 1, &ts, nullptr);
        return r > 0 && (pf.revents & POLLIN);
    }
    // Read queued datagrams until one for us was handled (true) or none is left
    // (false, errno_ = EAGAIN).
    bool take_one() {
        for (;;) {
            const ssize_t n = recv(rx_fd_, rx_buf_.data(), rx_buf_.size() - 1, 0);
            if (n < 0) {
                errno_ = errno;
                return false;
            }
            errno_ = 0;
            const char *ch = nullptr;
            const uint8_t *data = nullptr;
            uint32_t size = 0;
            bool fragment = false;
            if (!udpm_parse_short(rx_buf_.data(), static_cast<size_t>(n), &ch, &data, &size, &fragment)) {
                ++(fragment ? rx_foreign : rx_bad); // LC03: a fragment, never ours
                continue;
            }
            const int len = static_cast<int>(size);
            if (std::strcmp(ch, kChCmd) == 0) {
                satmd::damper_cmd m;
                if (m.decode(data, 0, len) < 0) {
                    ++rx_bad;
                    continue;
                }
                on_cmd(nullptr, ch, &m);
                return true;
            }
            if (std::strcmp(ch, kChStatus) == 0) {
                satmd::ctrl_status m;
                if (m.decode(data, 0, len) < 0) {
                    ++rx_bad;
                    continue;
                }
                on_status(nullptr, ch, &m);
                return true;
            }
            ++rx_foreign;
        }
    }
    void on_cmd(const lcm::ReceiveBuffer *, const std::string &, const satmd::damper_cmd *m) {
        cmd = *m;
        cmd_rx = Clock::now();
        have_cmd = true;
        ++cmds_rx;
    }
    void on_status(const lcm::ReceiveBuffer *, const std::string &, const satmd::ctrl_status *m) {
        status = *m;
        have_status_ = true;
    }
    std::string url_;
    lcm::LCM lcm_;
    int rx_fd_ = -1, errno_ = 0;
    std::vector<unsigned char> rx_buf_;
};

satmd::sensor_frame to_msg(const SensorFrame &f, int32_t flags) {
    satmd::sensor_frame m;
    m.utime = wall_utime();
    m.seq = f.seq;
    m.t_s = f.t_s;
    m.accel_shaker_mps2 = f.accel_shaker_mps2;
    m.accel_primary_mps2 = f.accel_primary_mps2;
    m.accel_aux_mps2 = f.accel_aux_mps2;
    m.lvdt_primary_m = f.lvdt_primary_m;
    m.lvdt_rel_m = f.lvdt_rel_m;
    m.force_N = f.force_N;
    m.disp_m = f.disp_m;
    m.vel_mps = f.vel_mps;
    m.relvel_mps = f.relvel_mps;
    m.flags = flags;
    return m;
}

void add_status_counters(std::vector<std::pair<std::string, double>> &c, const Bus &bus) {
    if (!bus.have_status_) return;
    const satmd::ctrl_status &s = bus.status;
    c.insert(c.end(), {{"ctrl_steps", static_cast<double>(s.step)},
                       {"ctrl_frames_received", static_cast<double>(s.frames_received)},
                       {"ctrl_frames_rejected_decode", static_cast<double>(s.frames_rejected_decode)},
                       {"ctrl_frames_rejected_nan", static_cast<double>(s.frames_rejected_nan)},
                       {"ctrl_frames_rejected_range", static_cast<double>(s.frames_rejected_range)},
                       {"ctrl_frames_out_of_order", static_cast<double>(s.frames_out_of_order)},
                       {"ctrl_frames_skipped", static_cast<double>(s.frames_skipped)},
                       {"ctrl_frames_lost", static_cast<double>(s.frames_lost)},
                       {"ctrl_steps_missing", static_cast<double>(s.steps_missing)},
                       {"ctrl_switches", static_cast<double>(s.switches)},
                       {"ctrl_params_accepted", static_cast<double>(s.params_accepted)},
                       {"ctrl_params_rejected", static_cast<double>(s.params_rejected)},
                       {"ctrl_overruns", static_cast<double>(s.overruns)},
                       {"ctrl_exec_max_us", s.exec_max_us},
                       {"ctrl_jitter_p99_us", s.jitter_p99_us},
                       {"ctrl_jitter_max_us", s.jitter_max_us}});
}

// ---- lockstep ---------------------------------------------------------------------
class LockstepLink final : public ControllerLink {
public:
    LockstepLink(const RigConfig &rc, const LcmOptions &o, Bus &bus, Recorder &rec)
        : o_(o), bus_(bus), rec_(rec), spin_(o.spin_us > 0),
          spin_dur_(std::chrono::duration_cast<Clock::duration>(std::chrono::microseconds(o.spin_us))) {
        const bool sampled = rc.ctl.mode == ControlMode::Sampled;
        const double n_steps = std::llround(rc.exc.duration_s * rc.sim_rate_hz);
        n_frames_ = sampled ? static_cast<int64_t>(std::ceil(n_steps / rc.steps_per_sample))
                            : static_cast<int64_t>(n_steps);
        progress_ = std::make_unique<Progress>(o.progress, "rig-emu: " + rc.model + " lcm lockstep", rc.exc.duration_s);
    }

    Command exchange(const SensorFrame &f) override {
        rec_.set_seq(f.seq);
        int32_t flags = satmd::sensor_frame::FLAG_LOCKSTEP;
        if (f.seq + 1 >= n_frames_) flags |= satmd::sensor_frame::FLAG_LAST;
        const satmd::sensor_frame m = to_msg(f, flags);
        const auto t_send = Clock::now();
        bus_.have_cmd = false;
        bus_.lcm().publish(kChSensor, &m);
        ++frames_;
        const auto deadline = t_send + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o_.timeout_s));
        for (;;) {
            if (bus_.have_cmd && bus_.cmd.seq == f.seq) break;
            if (bus_.have_cmd) {
                ++stale_;
                bus_.have_cmd = false;
            }
            if (Clock::now() >= deadline) {
                ++timeouts_;
                if (++timeouts_in_row_ >= o_.max_timeouts)
                    throw std::runtime_error(
                        "lcm lockstep: no command answered " + std::to_string(timeouts_in_row_) +
                        " frames in a row (timeout " + fmt(o_.timeout_s) + " s each, last seq " + std::to_string(f.seq) +
                        ") on '" + bus_.url() + "': is satmd-ctrl --mode lockstep running on the same LCM network?");
                std::fprintf(stderr, "rig-emu: warning: lcm lockstep: no command for frame %lld within %g s; previous command held\n",
                             static_cast<long long>(f.seq), o_.timeout_s);
                return Command{f.seq, 0.0f, 0u, false};
            }
            // spin briefly before blocking: on a VM a blocked thread's wake-up costs
            // tens of microseconds, a large part of a lockstep round trip
            if (spin_ && Clock::now() - t_send < spin_dur_)
                bus_.serve_until(Clock::now());
            else
                bus_.serve_until(deadline);
        }
        timeouts_in_row_ = 0;
        rtt_.add(secs(t_send, bus_.cmd_rx) * 1e6);
        progress_->update(f.t_s);
        return Command{bus_.cmd.seq, bus_.cmd.cmd_V, static_cast<uint32_t>(bus_.cmd.flags), true};
    }
    void on_row(const double *row) override { rec_.row(row); }

    std::vector<std::pair<std::string, double>> counters() const override {
        std::vector<std::pair<std::string, double>> c = {
            {"frames_published", static_cast<double>(frames_)},
            {"timeouts", static_cast<double>(timeouts_)},
            {"stale_answers", static_cast<double>(stale_)},
            {"rtt_median_us", rtt_.q(0.5)},
            {"rtt_p99_us", rtt_.q(0.99)},
            {"rtt_max_us", rtt_.max()}};
        add_status_counters(c, bus_);
        return c;
    }
    std::string name() const override { return "lcm-lockstep"; }
    void done() { progress_->done(); }

private:
    const LcmOptions &o_;
    Bus &bus_;
    Recorder &rec_;
    int64_t n_frames_ = 0, frames_ = 0, timeouts_ = 0, stale_ = 0;
    int timeouts_in_row_ = 0;
    bool spin_;
    Clock::duration spin_dur_;
    Latency rtt_;
    std::unique_ptr<Progress> progress_;
};

// ---- a link whose rows also go to a log file (in-process runs) -----------------------
class RecordingLink final : public ControllerLink {
public:
    RecordingLink(std::unique_ptr<ControllerLink> inner, Recorder &rec) : inner_(std::move(inner)), rec_(rec) {}
    Command exchange(const SensorFrame &f) override {
        rec_.set_seq(f.seq);
        return inner_->exchange(f);
    }
    void on_row(const double *row) override {
        inner_->on_row(row);
        rec_.row(row);
    }
    std::vector<std::pair<std::string, double>> counters() const override { return inner_->counters(); }
    std::string name() const override { return inner_->name(); }

private:
    std::unique_ptr<ControllerLink> inner_;
    Recorder &rec_;
};

// ---- real time ---------------------------------------------------------------------
struct RtStats {
    uint64_t frames = 0, cmds_applied = 0, cmds_unmatched = 0, late_steps = 0;
    double max_lag_s = 0;
    Latency rtt;
};

template <DamperType D>
RunResult realtime_loop(const RigConfig &rc, const LcmOptions &o, Bus &bus, Recorder &rec, RtStats &rt) {
    RunResult res;
    RigLoop<D> rig(rc, res);
    const double h = rig.h();
    const uint64_t n_steps = rig.n_steps();
    const uint64_t sps = rig.steps_per_sample();
    // send time of each frame still expected to be answered, by seq
    std::vector<Clock::time_point> sent(4096);
    Progress progress(o.progress, "rig-emu: " + rc.model + " lcm real time", rc.exc.duration_s);
    auto on_row = [&](const double *row) { rec.row(row); };

    prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0); // 1 us: wake-ups on time
    const auto t0 = rig.start();
    for (uint64_t n = 0; n < n_steps; ++n) {
        const double t = rig.t(n);
        const auto due = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t));
        // wait for this step's wall time, taking commands as they come
        while (bus.serve_until(due)) {
        }
        const double lag = secs(due, Clock::now());
        if (lag > h) ++rt.late_steps;
        rt.max_lag_s = std::max(rt.max_lag_s, lag);
        if (bus.have_cmd) { // applied on arrival
            bus.have_cmd = false;
            const satmd::damper_cmd &c = bus.cmd;
            if (c.seq >= 0 && static_cast<uint64_t>(c.seq) < rt.frames && rt.frames - static_cast<uint64_t>(c.seq) <= sent.size())
                rt.rtt.add(secs(sent[static_cast<size_t>(c.seq) % sent.size()], bus.cmd_rx) * 1e6);
            else
                ++rt.cmds_unmatched;
            rig.set_cmd(std::isfinite(c.cmd_V) ? std::clamp(static_cast<double>(c.cmd_V), 0.0, 10.0) : rig.cmd_V());
            ++rt.cmds_applied;
        }
        rig.begin_step();
        rig.sense();
        if (n % sps == 0) {
            const uint64_t k = n / sps;
            const SensorFrame f = rig.sample(t, static_cast<int64_t>(k));
            rec.set_seq(f.seq);
            const satmd::sensor_frame m = to_msg(f, 0);
            sent[k % sent.size()] = Clock::now();
            bus.lcm().publish(kChSensor, &m);
            ++rt.frames;
            ++res.counters.frames;
            progress.update(t);
        }
        rig.end_step(t, on_row);
    }
    progress.done();
    rig.finish();
    return res;
}

std::string counters_json(const RunResult &r) {
    const RunCounters &c = r.counters;
    std::string s = "{\"steps\": " + fmt(static_cast<double>(c.steps)) + ", \"frames\": " + fmt(static_cast<double>(c.frames)) +
                    ", \"commands_invalid\": " + fmt(static_cast<double>(c.commands_invalid)) +
                    ", \"seq_mismatch\": " + fmt(static_cast<double>(c.seq_mismatch)) +
                    ", \"cmd_changes\": " + fmt(static_cast<double>(c.cmd_changes)) +
                    ", \"adc_clipped\": " + fmt(static_cast<double>(c.adc_clipped)) +
                    ", \"on_fraction\": " + fmt(c.on_fraction) + ", \"damper_power_W\": " + fmt(c.damper_power_W) +
                    ", \"wall_s\": " + fmt(r.wall_s) + ", \"controller\": {";
    bool first = true;
    for (const auto &[k, v] : r.link_counters) {
        s += (first ? "\"" : ", \"") + k + "\": " + (std::isfinite(v) ? fmt(v) : std::string("null"));
        first = false;
    }
    return s + "}}";
}

} // namespace

bool lcm_available() { return true; }

void add_lcm_options(CLI::App *cmd, LcmOptions &o) {
    cmd->add_option("--lcm-url", o.url, "LCM provider for --transport lcm (default $LCM_DEFAULT_URL)");
    cmd->add_flag("--realtime", o.realtime, "lcm: free-run on the wall clock (default: lockstep)");
    cmd->add_option("--lcm-timeout", o.timeout_s, "lcm lockstep: wait for each answer [s]")->check(CLI::Range(1e-3, 60.0));
    cmd->add_option("--lcm-max-timeouts", o.max_timeouts, "lcm lockstep: consecutive timeouts before aborting")
        ->check(CLI::Range(1, 1000000));
    cmd->add_option("--lcm-wait", o.wait_ctrl_s, "lcm: wait for the controller's first status [s]")->check(CLI::Range(0.0, 600.0));
    cmd->add_option("--lcm-log", o.log_path, "also write the run as an LCM log (run_info + rig_truth) to this file");
    cmd->add_option("--lcm-spin-us", o.spin_us, "lcm lockstep: busy-poll this long for each answer before blocking [us]")
        ->check(CLI::Range(0, 100000));
    cmd->add_option("--truth-frames", o.truth_frames, "frames per rig_truth batch (default 1: one batch per frame)")
        ->check(CLI::Range(1, 10000));
    cmd->add_flag("--progress,!--no-progress", o.progress, "one-line progress on stderr (default: when a tty)");
}

RunResult run_lcm(const RigConfig &rc, const RunDescription &d, const LcmOptions &o, const std::string &transport,
                  std::string &link_name) {
    if (transport != "lcm") {
        // another link, its rows logged to a file
        Sink sink(nullptr, o.log_path);
        auto inner = make_link(transport, rc);
        link_name = inner->name();
        Recorder rec(rc, d, link_name, sink, o.truth_frames);
        RecordingLink link(std::move(inner), rec);
        RunResult r = simulate(rc, link, true);
        rec.finish(r.sim_s, counters_json(r));
        return r;
    }
    if (o.realtime && rc.ctl.mode != ControlMode::Sampled)
        throw ConfigError("--realtime needs controller.mode=sampled (a continuous controller runs at the "
                          "integration rate and cannot be a separate real-time process)");
    Bus bus(o);
    Sink sink(&bus.lcm(), o.log_path);
    link_name = o.realtime ? "lcm-realtime" : "lcm-lockstep";
    if (!bus.wait_controller(o.wait_ctrl_s))
        throw std::runtime_error("lcm: no ctrl_status from a controller on '" + bus.url() + "' within " + fmt(o.wait_ctrl_s) +
                                 " s: start satmd-ctrl first, on the same LCM network");
    Recorder rec(rc, d, link_name, sink, o.truth_frames);
    RunResult r;
    if (!o.realtime) {
        LockstepLink link(rc, o, bus, rec);
        r = simulate(rc, link, true);
        link.done();
        // let the controller's last status arrive
        bus.serve_until(Clock::now() + std::chrono::milliseconds(50));
        r.link_counters = link.counters();
    } else {
        RtStats rt;
        switch (rc.damper.type) {
        case DamperType::LuGre: r = realtime_loop<DamperType::LuGre>(rc, o, bus, rec, rt); break;
        case DamperType::Ideal: r = realtime_loop<DamperType::Ideal>(rc, o, bus, rec, rt); break;
        case DamperType::None: r = realtime_loop<DamperType::None>(rc, o, bus, rec, rt); break;
        }
        bus.serve_until(Clock::now() + std::chrono::milliseconds(50));
        r.link_counters = {{"frames_published", static_cast<double>(rt.frames)},
                           {"commands_applied", static_cast<double>(rt.cmds_applied)},
                           {"commands_unmatched", static_cast<double>(rt.cmds_unmatched)},
                           {"late_steps", static_cast<double>(rt.late_steps)},
                           {"max_lag_us", rt.max_lag_s * 1e6},
                           {"rtt_median_us", rt.rtt.q(0.5)},
                           {"rtt_p99_us", rt.rtt.q(0.99)},
                           {"rtt_max_us", rt.rtt.max()},
                           {"rtt_samples", static_cast<double>(rt.rtt.us.size())}};
        add_status_counters(r.link_counters, bus);
    }
    rec.finish(r.sim_s, counters_json(r));
    return r;
}

} // namespace satmd::emu
