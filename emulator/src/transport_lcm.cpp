// satmd emulator: the rig on LCM. See satmd_emu/transport_lcm.hpp.
#include "satmd_emu/transport_lcm.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "lcm_bus.hpp"
#include "rt_loop.hpp"
#include "truth_recorder.hpp"
#include "satmd/rig_truth.hpp"
#include "satmd/run_info.hpp"
#include "satmd_emu/physics.hpp"
#include "satmd_emu/sensors.hpp"

namespace satmd::emu {

namespace {

// ---- lockstep ---------------------------------------------------------------------
class LockstepLink final : public ControllerLink {
public:
    LockstepLink(const RigConfig &rc, const LcmOptions &o, LcmBus &bus, Recorder &rec)
        : bus_(bus), rec_(rec), spin_(std::chrono::microseconds(o.spin_us)),
          lock_(rc, o.timeout_s, o.max_timeouts, o.progress, "rig-emu: " + rc.model + " lcm lockstep") {}

    Command exchange(const SensorFrame &f) override {
        rec_.set_seq(f.seq);
        int32_t flags = satmd::sensor_frame::FLAG_LOCKSTEP;
        if (lock_.last(f.seq)) flags |= satmd::sensor_frame::FLAG_LAST;
        const auto t_send = Clock::now();
        bus_.have_cmd = false;
        bus_.spin_until = t_send + std::chrono::duration_cast<Clock::duration>(spin_);
        bus_.publish(f, flags);
        ++frames_;
        if (!lock_.await(bus_, t_send, f.seq)) {
            lock_.missed([&](int in_row) {
                return "lcm lockstep: no command answered " + std::to_string(in_row) + " frames in a row (timeout " +
                       fmt_num(lock_.timeout_s()) + " s each, last seq " + std::to_string(f.seq) + ") on '" +
                       bus_.url() + "': is satmd-ctrl --mode lockstep running on the same LCM network?";
            });
            std::fprintf(stderr, "rig-emu: warning: lcm lockstep: no command for frame %lld within %g s; previous command held\n",
                         static_cast<long long>(f.seq), lock_.timeout_s());
            return Command{f.seq, 0.0f, 0u, false};
        }
        lock_.shown(f.t_s);
        return Command{bus_.cmd.seq, bus_.cmd.cmd_V, static_cast<uint32_t>(bus_.cmd.flags), true};
    }
    void on_row(const double *row) override { rec_.row(row); }

    std::vector<std::pair<std::string, double>> counters() const override {
        std::vector<std::pair<std::string, double>> c = {{"frames_published", static_cast<double>(frames_)},
                                                          {"timeouts", static_cast<double>(lock_.timeouts())},
                                                          {"stale_answers", static_cast<double>(lock_.stale())}};
        lock_.rtt().put(c, "rtt", false);
        bus_.add_status_counters(c);
        return c;
    }
    std::string name() const override { return "lcm-lockstep"; }
    void done() { lock_.done(); }

private:
    LcmBus &bus_;
    Recorder &rec_;
    std::chrono::microseconds spin_;
    Lockstep lock_;
    int64_t frames_ = 0;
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

// ---- real time: a command is applied at the first integration step after it arrives ----
class LcmRtPort {
public:
    struct Arrived {
        satmd::damper_cmd cmd;
        Clock::time_point rx;
    };
    LcmRtPort(LcmBus &bus, Recorder &rec) : bus_(bus), rec_(rec) { arrived_.reserve(64); }
    // every command that arrives is kept for take_commands (two in one integration step
    // are both judged: the older one is not overwritten unseen)
    void serve_until(Clock::time_point due) {
        while (bus_.serve_until(due)) {
            if (!bus_.have_cmd) continue;
            bus_.have_cmd = false;
            arrived_.push_back({bus_.cmd, bus_.cmd_rx});
        }
    }
    template <class Rig>
    void take_commands(Rig &rig, int64_t, bool, const SendTimes &sent, RtStats &rt) {
        for (const Arrived &a : arrived_) take(rig, a, sent, rt);
        arrived_.clear();
    }
    template <class Rig>
    void take(Rig &rig, const Arrived &a, const SendTimes &sent, RtStats &rt) {
        const satmd::damper_cmd &c = a.cmd;
        // applied only if it answers a frame still expected, is a voltage the amplifier
        // takes and is newer than the command applied; else counted and dropped
        const Clock::time_point *t_send = sent.match(c.seq, rt.frames);
        if (!t_send) {
            ++rt.cmds_unmatched;
            return;
        }
        rt.rtt.add(secs(*t_send, a.rx) * 1e6);
        if (!std::isfinite(c.cmd_V)) {
            ++rt.cmds_invalid;
            return;
        }
        if (c.cmd_V < 0.0f || c.cmd_V > 10.0f) {
            ++rt.cmds_out_of_range;
            return;
        }
        if (c.seq <= cmd_seq_) { // older than the command applied, or a repeat of it
            ++rt.cmds_stale;
            return;
        }
        cmd_seq_ = c.seq;
        rig.set_cmd(static_cast<double>(c.cmd_V));
        ++rt.cmds_applied;
    }
    void send(const SensorFrame &f, bool, double) {
        rec_.set_seq(f.seq);
        bus_.publish(f, 0);
    }
    void on_row(const double *row) { rec_.row(row); }

private:
    LcmBus &bus_;
    Recorder &rec_;
    std::vector<Arrived> arrived_; // since the previous take_commands, in arrival order
    int64_t cmd_seq_ = -1; // seq answered by the applied command
};

std::vector<std::pair<std::string, double>> realtime_counters(const RtStats &rt, const LcmBus &bus) {
    std::vector<std::pair<std::string, double>> c = {{"frames_published", static_cast<double>(rt.frames)},
                                                      {"commands_received", static_cast<double>(rt.cmds_received)},
                                                      {"commands_after_run", static_cast<double>(bus.cmds_rx - rt.cmds_received)},
                                                      {"commands_applied", static_cast<double>(rt.cmds_applied)},
                                                      {"commands_unmatched", static_cast<double>(rt.cmds_unmatched)},
                                                      {"commands_invalid", static_cast<double>(rt.cmds_invalid)},
                                                      {"commands_out_of_range", static_cast<double>(rt.cmds_out_of_range)},
                                                      {"commands_stale", static_cast<double>(rt.cmds_stale)},
                                                      {"late_steps", static_cast<double>(rt.late_steps)},
                                                      {"max_lag_us", rt.max_lag_s * 1e6}};
    rt.rtt.put(c, "rtt", true);
    c.insert(c.end(), rt.loss_counters.begin(), rt.loss_counters.end());
    bus.add_status_counters(c);
    return c;
}

std::string counters_json(const RunResult &r) {
    const RunCounters &c = r.counters;
    std::string s = "{\"steps\": " + fmt_num(static_cast<double>(c.steps)) + ", \"frames\": " + fmt_num(static_cast<double>(c.frames)) +
                    ", \"commands_invalid\": " + fmt_num(static_cast<double>(c.commands_invalid)) +
                    ", \"seq_mismatch\": " + fmt_num(static_cast<double>(c.seq_mismatch)) +
                    ", \"commands_not_finite\": " + fmt_num(static_cast<double>(c.commands_not_finite)) +
                    ", \"commands_out_of_range\": " + fmt_num(static_cast<double>(c.commands_out_of_range)) +
                    ", \"cmd_changes\": " + fmt_num(static_cast<double>(c.cmd_changes)) +
                    ", \"adc_clipped\": " + fmt_num(static_cast<double>(c.adc_clipped)) +
                    ", \"accel_dead\": " + fmt_num(static_cast<double>(c.accel_dead)) +
                    ", \"on_fraction\": " + fmt_num(c.on_fraction) + ", \"damper_power_W\": " + fmt_num(c.damper_power_W) +
                    ", \"wall_s\": " + fmt_num(r.wall_s) + ", \"controller\": {";
    bool first = true;
    for (const auto &[k, v] : r.link_counters) {
        s += (first ? "\"" : ", \"") + k + "\": " + (std::isfinite(v) ? fmt_num(v) : std::string("null"));
        first = false;
    }
    return s + "}}";
}

} // namespace

bool lcm_available() { return true; }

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
        sink.close();
        return r;
    }
    if (o.realtime && rc.ctl.mode != ControlMode::Sampled)
        throw ConfigError("--realtime needs controller.mode=sampled (a continuous controller runs at the "
                          "integration rate and cannot be a separate real-time process)");
    LcmBus bus(o);
    // a followed controller silent this long may be replaced by another session's commands:
    // real time, 5 controller periods (it answers every period); lockstep, 50 ms or the
    // answer timeout if shorter (it answers every frame within a round trip)
    bus.handover_s = o.realtime ? 5.0 * std::max(1, rc.steps_per_sample) / rc.sim_rate_hz
                                : std::min(0.05, o.timeout_s);
    Sink sink(&bus.lcm(), o.log_path);
    link_name = o.realtime ? "lcm-realtime" : "lcm-lockstep";
    if (!bus.wait_controller(o.wait_ctrl_s))
        throw std::runtime_error("lcm: no ctrl_status from a controller on '" + bus.url() + "' within " +
                                 fmt_num(o.wait_ctrl_s) + " s: start satmd-ctrl first, on the same LCM network");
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
        LcmRtPort port(bus, rec);
        RtStats rt;
        r = run_realtime(rc, port, RtLoopSpec{"rig-emu: " + rc.model + " lcm real time", o.progress, 1, 4096, o.loss},
                         rt);
        rt.cmds_received = bus.cmds_rx; // judged above; the ones of the next 50 ms are not
        bus.serve_until(Clock::now() + std::chrono::milliseconds(50));
        r.link_counters = realtime_counters(rt, bus);
    }
    rec.finish(r.sim_s, counters_json(r));
    sink.close();
    return r;
}

} // namespace satmd::emu
