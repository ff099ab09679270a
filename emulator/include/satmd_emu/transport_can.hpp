// satmd emulator: the rig on SocketCAN (rig-emu run --can IFACE), and the
// wire's quantisation in process (--transport can-inproc).
//
// Frames are those of msgs/satmd.dbc through the one C codec
// (firmware/wire/src/can_codec.c): per controller sample RIG_ACCEL,
// RIG_LVDT, RIG_EXC then RIG_SYNC (seq, lockstep/last flags), RIG_TIME every
// 50th sample; back CTRL_CMD (voltage, the seq it answers, mode, flags),
// CTRL_STATUS and CTRL_COUNTERS (the controller's telemetry, copied into the
// run's counters as can_ctrl_*).
//
// Lockstep (default): simulate() drives a link whose exchange() sends the
// sample and waits for the CTRL_CMD answering its seq; a missing answer is a
// counted timeout (previous command held), max_timeouts in a row abort the
// run with a message. Real time (--can-realtime, the loop shared with LCM in
// emulator/src/rt_loop.hpp): the rig free-runs on the wall clock at the
// integration rate (meeting it every --can-sync-us of rig time) and sends
// samples at the controller rate without waiting. Commands
// are applied as the lockstep model does: with controller.delay_samples = D
// >= 1 the command answering sample j is due at sample instant j + D
// (sample-synchronous output, as CANopen actuators apply at the next SYNC); one
// that arrives after its instant is applied on arrival and counted late. With
// D = 0 every command is applied when it arrives. The controller may step on
// each RIG_SYNC (satmd-ctrl --mode lockstep: then a real-time run equals its
// lockstep run whenever no command is late) or on its own timer (--mode fixed).
//
// can-inproc: the in-process firmware, but every sample and command passes
// through the codec (encode -> decode), so it sees exactly the quantised
// values a CAN controller sees: the reference for "same command sequence
// over vcan as in process".
//
// CAN carries the measured channels only: models with ideal sensing
// (controller.sense=ideal, the thesis reference models) are rejected.
#ifndef SATMD_EMU_TRANSPORT_CAN_HPP
#define SATMD_EMU_TRANSPORT_CAN_HPP

#include <string>

#include "satmd_emu/config.hpp"
#include "satmd_emu/ctrl_loss.hpp"
#include "satmd_emu/sim.hpp"
#include "satmd_emu/transport_lcm.hpp" // RunDescription

namespace CLI {
class App;
}

namespace satmd::emu {

struct CanOptions {
    std::string iface;        // --can IFACE ("" = not on CAN)
    bool realtime = false;    // --can-realtime: free-run on the wall clock
    double timeout_s = 1.0;   // lockstep: wait for each answer [s]
    int max_timeouts = 5;     // lockstep: consecutive timeouts before aborting
    double wait_ctrl_s = 10.0; // wait for the controller's first CTRL_STATUS [s]
    double rt_sync_us = 100;  // real time: meet the wall clock every this much rig time [us]
    std::string log_path;     // --can-log FILE.csv: every sample as sent + the command applied
    int progress = -1;        // -1 auto (tty), 0 off, 1 on
    LossPolicy loss{};        // real time: a controller that stops answering (ctrl_loss.hpp)
    std::string lcm_url;      // --can-lcm URL: real time also publishes run_info + rig_truth on LCM
};

// --can, --can-realtime, --can-timeout, --can-max-timeouts, --can-wait, --can-log (defined in
// src/main.cpp, the one file that includes CLI11).
void add_can_options(CLI::App *cmd, CanOptions &o);

// Is this run for the CAN transport (--can given or --transport can-inproc)?
bool can_selected(const CanOptions &o, const std::string &transport);

// One run. Throws ConfigError (bad options, ideal sensing) or
// std::runtime_error (no CAN in the kernel, interface missing, controller silent).
RunResult run_can(const RigConfig &rc, const RunDescription &d, const CanOptions &o,
                  const std::string &transport, std::string &link_name);

} // namespace satmd::emu

#endif
