// satmd emulator: the rig on LCM (transport "lcm"), and LCM logs of any run.
//
// Channels (types in msgs/*.lcm, package satmd):
//   SATMD_SENSOR  sensor_frame  rig -> controller, one per controller period
//   SATMD_CMD     damper_cmd    controller -> rig, answering a frame's seq
//   SATMD_STATUS  ctrl_status   controller telemetry (read for the counters)
//   SATMD_TRUTH   rig_truth     true states at the analysis rate, one batch per frame
//   SATMD_RUN     run_info      what the run is: at start, each second of rig time, at the end
//
// Lockstep: the emulator's own run loop (simulate()) drives an LCM link; each
// exchange publishes the frame and waits for the command answering its seq.
// A missing answer is reported (timeout counted, previous command held) and
// max_timeouts in a row abort the run with a message, never a hang.
//
// Real time: the loop shared with CAN (emulator/src/rt_loop.hpp) free-runs
// on the wall clock: every integration step is due at t0 + n h, frames are
// published at the controller rate without waiting, and a command is applied
// at the first integration step after it arrives.
#ifndef SATMD_EMU_TRANSPORT_LCM_HPP
#define SATMD_EMU_TRANSPORT_LCM_HPP

#include <memory>
#include <string>

#include "satmd_emu/config.hpp"
#include "satmd_emu/ctrl_loss.hpp"
#include "satmd_emu/link.hpp"
#include "satmd_emu/sim.hpp"

namespace CLI {
class App;
}

namespace satmd::emu {

struct LcmOptions {
    std::string url;          // LCM provider; "" = $LCM_DEFAULT_URL, else LCM's default
    bool realtime = false;    // free-run on the wall clock instead of lockstep
    double timeout_s = 1.0;   // lockstep: wait for each answer [s]
    int max_timeouts = 5;     // lockstep: consecutive timeouts before the run is aborted
    double wait_ctrl_s = 5.0; // wait this long for the controller's first ctrl_status [s]
    std::string log_path;     // write the run's LCM log (run_info + rig_truth) to this file
    int spin_us = 0;          // lockstep: busy-poll for the answer this long before blocking [us]
    int truth_frames = 1;     // sensor frames per rig_truth batch (1: one batch with every frame)
    int progress = -1;        // one-line progress on stderr: -1 auto (tty), 0 off, 1 on
    LossPolicy loss{};        // real time: a controller that stops answering (ctrl_loss.hpp)
};

// What run_info says about the run (filled by the CLI).
struct RunDescription {
    std::string model;
    std::string params_json; // {"key": value, ...}
};

// Adds --lcm-url, --realtime, --lcm-timeout, --lcm-max-timeouts, --lcm-wait,
// --lcm-log, --progress/--no-progress to a rig-emu subcommand (defined in src/main.cpp, the
// one file that includes CLI11).
void add_lcm_options(CLI::App *cmd, LcmOptions &o);

// Is this build's LCM transport available (liblcm linked)?
bool lcm_available();

// One run for the CLI: transport "lcm" (lockstep or real time, per o) or any
// other link (e.g. "inproc") whose rows are also written to o.log_path.
// Throws ConfigError (bad options) or std::runtime_error (LCM down, controller silent).
RunResult run_lcm(const RigConfig &rc, const RunDescription &d, const LcmOptions &o,
                  const std::string &transport, std::string &link_name);

} // namespace satmd::emu

#endif
