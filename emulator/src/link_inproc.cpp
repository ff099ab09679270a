// satmd emulator: the firmware core linked in-process (transport "inproc").
// The unmodified satmd_core runs in lockstep with the plant: one ctl_step
// per sensor frame, its command returned at once.
#include <cstdio>
#include <cstdlib>
#include <iterator>
#include <string>

#include "satmd/ctl.h"
#include "satmd_emu/link.hpp"

namespace satmd::emu {

// The firmware core's configuration for a rig configuration: the one mapping,
// used by the in-process link and printed for an external controller
// (rig-emu ctl-config -> satmd-ctrl --set ...). Every field is its
// controller.<key> (config.cpp, core_config) except the loop rate of a
// continuous controller: it is called every integration step.
ctl_config_t controller_config(const RigConfig &rc) {
    ctl_config_t cfg = rc.ctl.core;
    if (rc.ctl.mode != ControlMode::Sampled) cfg.rate_hz = static_cast<float>(rc.sim_rate_hz);
    return cfg;
}

namespace {

class InprocLink final : public ControllerLink {
public:
    explicit InprocLink(const RigConfig &rc) {
        const ctl_config_t cfg = controller_config(rc);
        const char *field = nullptr;
        if (ctl_config_check(&cfg, &field) != CTL_OK)
            throw ConfigError(std::string("firmware core rejected its configuration: field ") +
                              (field ? field : "?"));
        if (ctl_init(&ctl_, &cfg) != CTL_OK) throw ConfigError("firmware core: ctl_init failed");
        if (const char *p = std::getenv("SATMD_CTL_TRACE")) trace_ = std::fopen(p, "wb");
    }
    ~InprocLink() override {
        if (trace_) std::fclose(trace_);
    }

    Command exchange(const SensorFrame &f) override {
        ctl_in_t in;
        in.period_s = f.period_s;
        in.seq = static_cast<uint32_t>(f.seq);
        in.valid = true;
        in.accel_primary_mps2 = f.accel_primary_mps2;
        in.accel_aux_mps2 = f.accel_aux_mps2;
        in.lvdt_rel_m = f.lvdt_rel_m;
        in.disp_m = f.disp_m;
        in.vel_mps = f.vel_mps;
        in.relvel_mps = f.relvel_mps;
        ctl_out_t out;
        ctl_step(&ctl_, &in, &out);
        if (trace_) {
            const float row[4] = {ctl_.laws.autos.f_hz, ctl_.laws.autos.valid ? ctl_.laws.autos.w : ctl_.cfg.w_per_s,
                                  ctl_.laws.autos.adapt.rho * ctl_.cfg.auto_f0_hz, ctl_.laws.autos.spread};
            std::fwrite(row, sizeof row, 1, trace_);
        }
        return Command{f.seq, out.cmd_V, out.flags, true};
    }

    std::vector<std::pair<std::string, double>> counters() const override {
        const ctl_counters_t &c = ctl_.counters;
        const ctl_auto_counters_t &a = ctl_.laws.autos.counters;
        std::vector<std::pair<std::string, double>> r = {{"steps", c.steps},
                {"rejected_nan", c.rejected_nan},
                {"rejected_range", c.rejected_range},
                {"rejected_stuck", c.rejected_stuck},
                {"missing", c.missing},
                {"failsafe_steps", c.failsafe_steps},
                // this link takes no parameter requests (counted by a controller's queue)
                {"params_rejected", 0.0},
                {"params_accepted", 0.0},
                {"period_faults", c.period_faults},
                {"switches", c.switches}};
        if (ctl_.cfg.law == CTL_LAW_AUTO || a.updates != 0u) {
            const std::pair<std::string, double> more[] = {
                {"auto_updates", a.updates}, {"auto_rejected", a.rejected},
                {"auto_invalid_steps", a.invalid_steps}, {"auto_clamped", a.clamped},
                {"adapt_updates", a.adapt_updates}, {"adapt_held", a.adapt_held},
                {"adapt_clamped", a.adapt_clamped}, {"auto_broadband", a.broadband},
                {"adapt_nonstat", a.adapt_nonstat}, {"adapt_off_band", a.adapt_off_band},
                {"adapt_slewed", a.adapt_slewed},
                {"auto_f_hz", ctl_.laws.autos.f_hz},
                {"auto_f_ref_hz", ctl_.laws.autos.adapt.rho * ctl_.cfg.auto_f0_hz}};
            r.insert(r.end(), std::begin(more), std::end(more));
        }
        return r;
    }

    std::string name() const override { return "inproc"; }

private:
    ctl_t ctl_{};
    std::FILE *trace_ = nullptr;
};

} // namespace

std::vector<std::string> transport_names() {
    std::vector<std::string> names = {"inproc"};
#ifdef SATMD_HAVE_LCM
    names.push_back("lcm"); // emulator/src/transport_lcm.cpp, selected in main.cpp
#endif
#ifdef SATMD_HAVE_CAN
    names.push_back("can-inproc"); // emulator/src/transport_can.cpp, selected in main.cpp
#endif
    return names;
}

std::unique_ptr<ControllerLink> make_link(const std::string &transport, const RigConfig &rc) {
    if (transport == "inproc") return std::make_unique<InprocLink>(rc);
    std::string names;
    for (const auto &n : transport_names()) names += (names.empty() ? "" : "|") + n;
    throw ConfigError("--transport " + transport + ": not available in this build (one of " + names + ")");
}

} // namespace satmd::emu
