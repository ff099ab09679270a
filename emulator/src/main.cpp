// rig-emu: the satmd rig emulator's command line.
//
//   rig-emu params [--json]
//   rig-emu models [--json]
//   rig-emu ctl-config --model NAME [--config F.toml] [--set KEY=VALUE]... [--json]
//   rig-emu run --model NAME [--config F.toml] [--set KEY=VALUE]... --out PREFIX
//               [--transport inproc] [--quiet]
//   rig-emu serve   (JSON requests on stdin, answers on stdout: src/serve.cpp)
//   rig-emu damper-loop --model NAME [--set KEY=VALUE]... --freq HZ --amp M --inputs V,V,...
//               (the MR damper alone on a sinusoid: src/mr_damper.cpp)
//
// Configuration errors: one line "rig-emu: error: ..." on stderr, exit 2.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "satmd/param_text.h"
#include "satmd_emu/ctrl_loss.hpp"
#include "satmd_emu/config.hpp"
#include "satmd_emu/link.hpp"
#include "satmd_emu/mr_damper.hpp"
#include "satmd_emu/npy.hpp"
#include "satmd_emu/params.hpp"
#include "satmd_emu/sim.hpp"
#include "run_meta.hpp"
#ifdef SATMD_HAVE_LCM
#include "satmd_emu/transport_lcm.hpp"
#endif
#ifdef SATMD_HAVE_CAN
#include "satmd_emu/transport_can.hpp"
#endif

using namespace satmd::emu;
using nlohmann::json;

// The transports' options are registered here, with the rest of the command line: this is
// the one file of rig-emu that includes CLI11 (its header code took half of the compile time
// of transport_lcm.cpp and transport_can.cpp, 7 of 14 s of CPU each at -O3, gcc 12).
namespace satmd::emu {
#ifdef SATMD_HAVE_LCM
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
#endif
#ifdef SATMD_HAVE_CAN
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
    cmd->add_option("--can-lcm", o.lcm_url, "can real time: also publish run_info and rig_truth on this LCM URL "
                                            "(./satmd live --can: analyze --follow, satmd-logger)");
}
#endif
} // namespace satmd::emu

namespace {

const char *kind_name(ParamKind k) {
    switch (k) {
    case ParamKind::Real: return "real";
    case ParamKind::Integer: return "integer";
    case ParamKind::Enum: return "enum";
    case ParamKind::Table: return "table";
    case ParamKind::Text: return "text";
    }
    return "?";
}

int cmd_params(bool as_json) {
    if (as_json) {
        json arr = json::array();
        for (const auto &d : param_defs()) {
            json j = {{"key", d.key}, {"alias", d.alias.empty() ? json(nullptr) : json(d.alias)},
                      {"kind", kind_name(d.kind)}, {"unit", d.unit}, {"help", d.help}};
            if (d.kind == ParamKind::Real || d.kind == ParamKind::Integer) {
                j["default"] = d.def;
                j["min"] = d.min;
                j["max"] = std::isinf(d.max) ? json(nullptr) : json(d.max); // null: no upper bound
                j["min_exclusive"] = d.min_exclusive;
                j["max_rate_frac"] = d.max_rate_frac > 0 ? json(d.max_rate_frac) : json(nullptr);
            } else {
                j["default"] = d.def_text;
                if (d.kind == ParamKind::Enum) j["choices"] = d.choices;
            }
            j["firmware_key"] = d.core ? json(d.core->key) : json(nullptr);
            arr.push_back(j);
        }
        std::cout << arr.dump() << "\n";
        return 0;
    }
    for (const auto &d : param_defs()) {
        std::string dflt, range;
        if (d.kind == ParamKind::Real || d.kind == ParamKind::Integer) {
            dflt = fmt_num(d.def);
            range = range_text(d);
        } else if (d.kind == ParamKind::Enum) {
            dflt = d.def_text;
            range = choices_text(d);
        } else if (d.kind == ParamKind::Table) {
            dflt = d.def_text.empty() ? "(linear)" : d.def_text;
            range = "V:N,...";
        } else {
            dflt = d.def_text.empty() ? "\"\"" : d.def_text;
            range = "text";
        }
        const std::string help = d.alias.empty() ? d.help : d.help + " (also " + d.alias + ")";
        std::printf("%-28s %-8s %-12s %-24s %s\n", d.key.c_str(), d.unit.c_str(), dflt.c_str(), range.c_str(),
                    help.c_str());
    }
    return 0;
}

int cmd_models(bool as_json) {
    json arr = json::array();
    for (const auto &m : model_presets()) {
        json ov = json::object();
        for (const auto &[k, v] : m.overrides) ov[k] = v;
        if (m.name == "ref-op") {
            ov["tmd.beta"] = "1/(1+tmd.mass_ratio)";
            ov["tmd.zeta"] = "sqrt(3 mu / (8 (1+mu)^3))";
        }
        arr.push_back({{"name", m.name}, {"summary", m.summary}, {"overrides", ov}});
    }
    if (as_json) {
        std::cout << arr.dump() << "\n";
        return 0;
    }
    for (const auto &m : arr) {
        std::printf("%-11s %s\n", m["name"].get<std::string>().c_str(), m["summary"].get<std::string>().c_str());
        for (const auto &[k, v] : m["overrides"].items())
            std::printf("            %s = %s\n", k.c_str(), v.get<std::string>().c_str());
    }
    return 0;
}

#ifdef SATMD_HAVE_LCM
LcmOptions g_lcm; // --transport lcm / --lcm-log options (transport_lcm.hpp)
#endif
#ifdef SATMD_HAVE_CAN
CanOptions g_can; // --can IFACE / --transport can-inproc options (transport_can.hpp)
#endif

// The firmware configuration of a model as satmd-ctrl keys (KEY=VALUE lines,
// or the JSON of satmd-ctrl --print-config --json), so an external controller
// runs exactly what the in-process link runs.
int cmd_ctl_config(const std::string &model, const std::string &config, const std::vector<std::string> &sets,
                   bool as_json) {
    const ParamSet ps = build_params(model, config, sets);
    const RigConfig rc = resolve(model, ps);
    const ctl_config_t c = controller_config(rc);
    if (as_json) {
        satmd_param_print_json(stdout, &c);
        return 0;
    }
    // comment lines (#) are for the launcher: a continuous controller cannot be external
    std::printf("# controller.mode=%s\n", rc.ctl.mode == ControlMode::Sampled ? "sampled" : "continuous");
    satmd_param_print(stdout, &c);
    return 0;
}

int cmd_run(const std::string &model, const std::string &config, const std::vector<std::string> &sets,
            const std::string &out, const std::string &transport, bool quiet) {
    // everything is validated before anything is simulated
    const ParamSet ps = build_params(model, config, sets);
    const RigConfig rc = resolve(model, ps);
    {
        // the outputs must be writable before the run, not after it
        const std::string probe = out + ".json";
        std::FILE *pf = std::fopen(probe.c_str(), "w");
        if (!pf) throw ConfigError("--out " + out + ": cannot write " + probe + ": " + std::strerror(errno));
        std::fclose(pf);
    }
    RunResult r;
    std::string link_name;
#ifdef SATMD_HAVE_LCM
    if (g_lcm.realtime && transport != "lcm")
        throw ConfigError("--realtime: only with --transport lcm (got --transport " + transport + ")");
#endif
    // one if / else-if chain: each transport's branch is the statement after the previous `else`
#ifdef SATMD_HAVE_CAN
    if (can_selected(g_can, transport)) { // SocketCAN transport
        r = run_can(rc, RunDescription{model, params_json(ps).dump()}, g_can, transport, link_name);
    } else
#endif
#ifdef SATMD_HAVE_LCM
    if (transport == "lcm" || !g_lcm.log_path.empty()) { // LCM transport / LCM log
        r = run_lcm(rc, RunDescription{model, params_json(ps).dump()}, g_lcm, transport, link_name);
    } else
#endif
    {
        auto link = make_link(transport, rc);
        link_name = link->name();
        r = simulate(rc, *link, true);
    }
    write_npy(out + ".npy", r.trace.data(), r.rows, kTraceCols);

    json j = run_meta_json(model, link_name, ps, rc, r);
    j["npy"] = out + ".npy";
    if (!r.failure.empty()) j["failure"] = r.failure;
    const std::string line = j.dump();
    std::FILE *jf = std::fopen((out + ".json").c_str(), "w");
    if (!jf || std::fputs((line + "\n").c_str(), jf) < 0 || std::fclose(jf) != 0)
        throw std::runtime_error("cannot write " + out + ".json");
    if (!quiet)
        std::printf("rig-emu: %s: %.1f s simulated in %.3f s wall (%.2f M steps/s), %zu rows -> %s.npy\n",
                    model.c_str(), r.sim_s, r.wall_s, static_cast<double>(r.counters.steps) / r.wall_s / 1e6, r.rows,
                    out.c_str());
    std::cout << line << std::endl;
    if (!r.failure.empty()) { // the run stopped early: outputs written up to there, marked
        std::fprintf(stderr, "rig-emu: error: %s\n", r.failure.c_str());
        return 1;
    }
    return 0;
}

// --on-controller-loss, --controller-loss-periods (satmd_emu/ctrl_loss.hpp)
void add_loss_options(CLI::App *run, std::string &policy, int &periods) {
    run->add_option("--on-controller-loss", policy,
                    "real time: when no valid command came for --controller-loss-periods periods: "
                    "abort (stop the run, exit 1), hold (the last valid command), failsafe=V");
    run->add_option("--controller-loss-periods", periods, "real time: controller periods without a valid "
                                                          "command before the controller is lost (default 50)")
        ->check(CLI::Range(1, 1000000));
}

} // namespace

int main(int argc, char **argv) {
    CLI::App app{"satmd rig emulator: the 2-DOF table + SATMD physics with the firmware in the loop"};
    app.require_subcommand(1);
    bool json_out = false;
    auto *p_params = app.add_subcommand("params", "list every parameter: key, unit, default, range, help");
    p_params->add_flag("--json", json_out, "machine-readable list");
    auto *p_models = app.add_subcommand("models", "list the model presets and their key overrides");
    p_models->add_flag("--json", json_out, "machine-readable list");
    auto *p_run = app.add_subcommand("run", "simulate one run and write PREFIX.npy and PREFIX.json");
    std::string model, config, out, transport = "inproc";
    std::vector<std::string> sets;
    bool quiet = false;
    p_run->add_option("--model", model, "model preset (rig-emu models)")->required();
    p_run->add_option("--config", config, "TOML file; tables map to key prefixes");
    p_run->add_option("--set", sets, "KEY=VALUE (repeatable, later wins)")->take_all();
    p_run->add_option("--out", out, "output prefix")->required();
    p_run->add_option("--transport", transport, "controller link (inproc | lcm)");
    p_run->add_flag("--quiet", quiet, "only the JSON line on stdout");
    std::string on_loss = "abort";
    int loss_periods = LossPolicy{}.periods;
    add_loss_options(p_run, on_loss, loss_periods);
#ifdef SATMD_HAVE_LCM
    add_lcm_options(p_run, g_lcm);
#endif
#ifdef SATMD_HAVE_CAN
    add_can_options(p_run, g_can);
#endif
    auto *p_serve = app.add_subcommand(
        "serve", "persistent worker: JSON requests on stdin, JSON header + raw float64 series on stdout");
    auto *p_ctl = app.add_subcommand("ctl-config", "the model's firmware configuration as satmd-ctrl KEY=VALUE lines");
    p_ctl->add_option("--model", model, "model preset (rig-emu models)")->required();
    p_ctl->add_option("--config", config, "TOML file; tables map to key prefixes");
    p_ctl->add_option("--set", sets, "KEY=VALUE (repeatable, later wins)")->take_all();
    p_ctl->add_flag("--json", json_out, "as satmd-ctrl --print-config --json: the parameter table with these values");

    auto *p_loop = app.add_subcommand(
        "damper-loop", "the MR damper (damper.mr_*) alone on x = amp sin(2 pi f t) at constant coil inputs: CSV");
    double loop_f = 2.5, loop_amp = 0.015, loop_rate = 1e5;
    int loop_cycles = 3;
    std::vector<double> loop_inputs{0.0, 0.75, 1.5, 2.25};
    p_loop->add_option("--model", model, "model preset whose damper.mr_* to use (default ref-mr-dbg)");
    p_loop->add_option("--set", sets, "KEY=VALUE (repeatable, later wins)")->take_all();
    p_loop->add_option("--freq", loop_f, "sinusoid frequency, Hz (default 2.5, the paper's)")->check(CLI::Range(1e-3, 1e4));
    p_loop->add_option("--amp", loop_amp, "displacement amplitude, m (default 0.015, the paper's)")
        ->check(CLI::Range(1e-9, 10.0));
    p_loop->add_option("--inputs", loop_inputs, "coil inputs u, V (default 0,0.75,1.5,2.25, the paper's)")
        ->delimiter(',')
        ->check(CLI::Range(0.0, 100.0));
    p_loop->add_option("--cycles", loop_cycles, "cycles run; the last is written (default 3)")->check(CLI::Range(2, 1000));
    p_loop->add_option("--rate", loop_rate, "steps per second (default 1e5)")->check(CLI::Range(100.0, 1e8));

    try {
        app.parse(argc, argv);
    } catch (const CLI::Success &e) {
        return app.exit(e);
    } catch (const CLI::ParseError &e) {
        std::fprintf(stderr, "rig-emu: error: %s\n", e.what());
        return 2;
    }
    try {
        if (*p_params) return cmd_params(json_out);
        if (*p_models) return cmd_models(json_out);
        if (*p_serve) return cmd_serve(stdin, stdout);
        if (*p_ctl) return cmd_ctl_config(model, config, sets, json_out);
        if (*p_loop) {
            const std::string m = model.empty() ? "ref-mr-dbg" : model;
            const RigConfig rc = resolve(m, build_params(m, "", sets));
            return mr_damper_loop(rc.damper.mr, loop_f, loop_amp, loop_inputs, loop_cycles, loop_rate, stdout);
        }
        const LossPolicy loss = parse_loss_policy(on_loss, loss_periods);
#ifdef SATMD_HAVE_LCM
        g_lcm.loss = loss;
#endif
#ifdef SATMD_HAVE_CAN
        g_can.loss = loss;
#endif
        (void)loss;
        return cmd_run(model, config, sets, out, transport, quiet);
    } catch (const ConfigError &e) {
        std::fprintf(stderr, "rig-emu: error: %s\n", e.what());
        return 2;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "rig-emu: error: %s\n", e.what());
        return 1;
    }
}
