// satmd emulator: the rig on SocketCAN. See satmd_emu/transport_can.hpp.
#include "satmd_emu/transport_can.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include "can_bus.hpp"
#include "rt_loop.hpp"
#include "satmd_emu/link.hpp"
#include "satmd_emu/params.hpp"
#ifdef SATMD_HAVE_LCM
#include "truth_recorder.hpp"
#endif

namespace satmd::emu {

namespace {

// ---- lockstep over CAN -----------------------------------------------------------------
class CanLockstepLink final : public ControllerLink {
public:
    CanLockstepLink(const RigConfig &rc, const CanOptions &o, CanBus &bus, SampleLog &log)
        : bus_(bus), log_(log),
          lock_(rc, o.timeout_s, o.max_timeouts, o.progress, "rig-emu: " + rc.model + " can lockstep") {}

    Command exchange(const SensorFrame &f) override {
        uint8_t flags = CANC_SYNC_LOCKSTEP;
        if (lock_.last(f.seq)) flags |= CANC_SYNC_LAST;
        bus_.have_cmd = false;
        const auto t_send = Clock::now();
        bus_.send_sample(f, flags, f.t_s);
        Command c{f.seq, 0.0f, 0u, false};
        if (!lock_.await(bus_, t_send, static_cast<uint32_t>(f.seq) & 0xFFFFFFu)) {
            lock_.missed([&](int in_row) {
                return "can lockstep: " + std::to_string(in_row) + " samples in a row without a CTRL_CMD answer within " +
                       fmt_num(lock_.timeout_s()) + " s on " + bus_.iface() + " (last seq " + std::to_string(f.seq) +
                       "): is satmd-ctrl --can running in lockstep mode?";
            });
        } else if (!std::isfinite(bus_.cmd.cmd_V)) {
            ++invalid_; // INVALID command: hold the previous one
        } else if (bus_.cmd.cmd_V > 10.0f || bus_.cmd.cmd_V < 0.0f) {
            ++out_of_range_; // raw above 10000 (10 V): refused, the previous command held
        } else {
            c.cmd_V = bus_.cmd.cmd_V;
            c.flags = bus_.cmd.flags;
            c.valid = true;
        }
        if (log_.on()) { // the values as they went on the wire (bus_ counts encode warnings)
            uint64_t w = 0;
            log_.row(quantise(f, w), c.valid ? c.cmd_V : NAN, c.valid ? f.seq : -1);
        }
        lock_.shown(f.t_s);
        return c;
    }

    std::vector<std::pair<std::string, double>> counters() const override {
        std::vector<std::pair<std::string, double>> v = {{"timeouts", static_cast<double>(lock_.timeouts())},
                                                         {"stale_answers", static_cast<double>(lock_.stale())},
                                                         {"invalid_answers", static_cast<double>(invalid_)},
                                                         {"answers_above_10V", static_cast<double>(out_of_range_)}};
        lock_.rtt().put(v, "rtt", true);
        bus_.add_counters(v);
        return v;
    }
    std::string name() const override { return "can-lockstep"; }
    void done() { lock_.done(); }

private:
    CanBus &bus_;
    SampleLog &log_;
    Lockstep lock_;
    uint64_t invalid_ = 0, out_of_range_ = 0;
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

// ---- the rows of a real-time run, also on LCM (--can-lcm) -------------------------------
class RowSink {
public:
    virtual ~RowSink() = default;
    virtual void row(const double *r) = 0;
    virtual void finish(const RunResult &) {}
};

#ifdef SATMD_HAVE_LCM
// run_info and rig_truth on LCM beside the CAN loop, as the LCM transport publishes
// them: `./satmd analyze --follow` and satmd-logger see the CAN run like an LCM one
class LcmTelemetry final : public RowSink {
public:
    LcmTelemetry(const std::string &url, const RigConfig &rc, const RunDescription &d)
        : lcm_(url), sink_(&lcm_, ""), rec_(rc, d, "can-realtime", sink_, 10) { // 50 Hz batches at 500 Hz
        if (!lcm_.good()) throw std::runtime_error("--can-lcm " + url + ": cannot open the LCM provider");
    }
    void row(const double *r) override { rec_.row(r); }
    void finish(const RunResult &r) override {
        rec_.finish(r.sim_s, "{}");
        sink_.close();
    }

private:
    lcm::LCM lcm_;
    Sink sink_;
    Recorder rec_;
};
#endif

std::unique_ptr<RowSink> make_telemetry(const CanOptions &o, const RigConfig &rc, const RunDescription &d) {
    if (o.lcm_url.empty()) return nullptr;
    if (!o.realtime) throw ConfigError("--can-lcm " + o.lcm_url + ": only with --can-realtime");
#ifdef SATMD_HAVE_LCM
    return std::make_unique<LcmTelemetry>(o.lcm_url, rc, d);
#else
    (void)rc;
    (void)d;
    throw ConfigError("--can-lcm: this rig-emu was built without LCM");
#endif
}

// ---- real time over CAN ----------------------------------------------------------------
// controller.delay_samples = D >= 1: the command answering sample j is due at
// sample instant j + D, as in lockstep (sample-synchronous output, CANopen SYNC
// style); it waits in `held` until then, or is applied on arrival when it comes
// late (counted). D = 0: every command is applied when it arrives.
class CanRtPort {
public:
    CanRtPort(const RigConfig &rc, CanBus &bus, SampleLog &log, RowSink *rows)
        : bus_(bus), log_(log), rows_(rows), delay_(rc.ctl.delay_samples) {}

    void serve_until(Clock::time_point due) { bus_.serve_until(due); }

    template <class Rig>
    void take_commands(Rig &rig, int64_t k_now, bool instant, const SendTimes &sent, RtStats &rt) {
        auto apply = [&](double v, int64_t seq) {
            rig.set_cmd(v);
            cmd_seq_ = seq;
            ++rt.cmds_applied;
        };
        canc_cmd_t c;
        Clock::time_point c_rx;
        while (bus_.pop_cmd(c, c_rx)) {
            const int64_t seq = unwrap_seq(c.seq, rt.frames);
            const Clock::time_point *t_send = sent.match(seq, rt.frames);
            if (!t_send) {
                ++rt.cmds_unmatched;
                continue;
            }
            rt.rtt.add(secs(*t_send, c_rx) * 1e6);
            if (!std::isfinite(c.cmd_V)) {
                ++rt.cmds_invalid;
                continue;
            }
            if (c.cmd_V > 10.0f || c.cmd_V < 0.0f) {
                ++rt.cmds_above_10V; // not a voltage the amplifier takes: refused, counted
                continue;
            }
            const double v = static_cast<double>(c.cmd_V);
            if (seq <= cmd_seq_) {
                ++rt.cmds_stale; // older than the one applied (fixed-rate controller repeating)
                continue;
            }
            if (delay_ == 0) {
                apply(v, seq);
            } else if (seq + delay_ > k_now || (seq + delay_ == k_now && instant)) {
                held_.push_back({seq, v}); // on time: wait for its instant
            } else {
                ++rt.cmds_late; // its instant has passed: apply now
                apply(v, seq);
            }
        }
        if (instant && delay_ > 0) {
            // the commands due at this instant (the newest of them wins)
            size_t keep = 0;
            for (const Held &hd : held_) {
                if (hd.seq + delay_ <= k_now) {
                    if (hd.seq > cmd_seq_) apply(hd.v, hd.seq);
                } else {
                    held_[keep++] = hd;
                }
            }
            held_.resize(keep);
            if (k_now >= delay_ && cmd_seq_ < k_now - delay_) ++rt.instants_missed; // nothing new for this instant
        }
    }
    void send(const SensorFrame &f, bool last, double cmd_V) {
        bus_.send_sample(f, last ? CANC_SYNC_LAST : 0u, f.t_s);
        if (log_.on()) { // as above: encoded again only for the log
            uint64_t w = 0;
            log_.row(quantise(f, w), cmd_V, cmd_seq_);
        }
    }
    void on_row(const double *row) {
        if (rows_) rows_->row(row);
    }

private:
    // seq travels mod 2^24: the frame it names, counting back from the newest of `frames` sent
    static int64_t unwrap_seq(uint32_t seq24, uint64_t frames) {
        const auto back = static_cast<int64_t>((frames - 1u - seq24) & 0xFFFFFFu);
        return static_cast<int64_t>(frames) - 1 - back;
    }
    struct Held {
        int64_t seq;
        double v;
    };
    CanBus &bus_;
    SampleLog &log_;
    RowSink *rows_;
    const int64_t delay_;
    int64_t cmd_seq_ = -1; // seq answered by the applied command
    std::vector<Held> held_;
};

std::vector<std::pair<std::string, double>> realtime_counters(const RtStats &rt, const RigConfig &rc,
                                                              const CanOptions &o) {
    std::vector<std::pair<std::string, double>> c = {
        {"frames_sent", static_cast<double>(rt.frames)},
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
        {"max_lag_us", rt.max_lag_s * 1e6}};
    rt.rtt.put(c, "rtt", true);
    c.insert(c.end(), rt.loss_counters.begin(), rt.loss_counters.end());
    return c;
}

void require_measured_sensing(const RigConfig &rc) {
    if (rc.ctl.sensing != Sensing::Accel || rc.ctl.mode != ControlMode::Sampled)
        throw ConfigError("CAN carries the measured channels only: it needs controller.mode=sampled and "
                          "controller.sense=accel (alias controller.sensing=accel; e.g. --model fw-davbg); model " + rc.model +
                          " has " + (rc.ctl.mode == ControlMode::Sampled ? "sampled" : "continuous") + " control with " +
                          (rc.ctl.sensing == Sensing::Accel ? "accel" : "ideal") + " sensing");
}

} // namespace

bool can_selected(const CanOptions &o, const std::string &transport) {
    return !o.iface.empty() || transport == "can-inproc";
}

RunResult run_can(const RigConfig &rc, const RunDescription &d, const CanOptions &o, const std::string &transport,
                  std::string &link_name) {
    require_measured_sensing(rc);
    SampleLog log(o.log_path);
    if (o.iface.empty()) {
        if (transport != "can-inproc")
            throw ConfigError("--transport " + transport + " with CAN: use --can IFACE or --transport can-inproc");
        CanInprocLink link(make_link("inproc", rc), log);
        link_name = link.name();
        RunResult r = simulate(rc, link, true);
        log.close();
        return r;
    }
    if (transport != "inproc" && transport != "can")
        throw ConfigError("--can " + o.iface + " with --transport " + transport + ": the CAN transport replaces it");
    std::unique_ptr<RowSink> telemetry = make_telemetry(o, rc, d);
    CanBus bus(o.iface);
    if (!bus.wait_controller(o.wait_ctrl_s))
        throw std::runtime_error("can: no CTRL_STATUS from a controller on " + o.iface + " within " + fmt_num(o.wait_ctrl_s) +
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
        // the wall clock is met every sync_steps integration steps (a command that arrived
        // meanwhile is applied there): 1 = every step; coarser where wake-ups are expensive
        const auto sync_steps =
            static_cast<uint64_t>(std::max(1.0, std::round(o.rt_sync_us * 1e-6 * rc.sim_rate_hz)));
        CanRtPort port(rc, bus, log, telemetry.get());
        RtStats rt;
        r = run_realtime(rc, port,
                         RtLoopSpec{"rig-emu: " + rc.model + " can real time", o.progress, sync_steps, 8192, o.loss}, rt);
        bus.serve_until(Clock::now() + std::chrono::milliseconds(300));
        r.link_counters = realtime_counters(rt, rc, o);
        bus.add_counters(r.link_counters);
        if (telemetry) telemetry->finish(r);
    }
    log.close();
    return r;
}

} // namespace satmd::emu
