// satmd emulator: what crosses between the rig and its controller.
//
// SensorFrame and Command are plain structs that map 1:1 onto the wire
// messages (LCM satmd types, CAN frames): one frame per controller sample,
// one command back per frame. A ControllerLink is the only thing the
// simulation knows about the controller; the in-process firmware core and
// the LCM / SocketCAN transports (emulator/src/transport_*.cpp) implement it.
#ifndef SATMD_EMU_LINK_HPP
#define SATMD_EMU_LINK_HPP

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "satmd/ctl.h"
#include "satmd_emu/config.hpp"

namespace satmd::emu {

// One controller sample, taken at t_s. Measured channels come from the
// sensor model (charge-amp low-pass, ADC quantisation over the ranges,
// optional noise); the truth channels are the exact plant states, used by
// CTL_SENSE_IDEAL (thesis reference models) and for logging.
struct SensorFrame {
    int64_t seq;               // sample number k (0, 1, 2, ...)
    double t_s;                // sample time [s] (emulator time)
    float period_s;            // time since the previous sample [s]
    // measured
    float accel_primary_mps2;    // primary (table) accelerometer [m/s^2]
    float accel_aux_mps2;      // auxiliary mass accelerometer [m/s^2]
    float accel_shaker_mps2; // shaker armature accelerometer [m/s^2]
    float force_N;             // excitation force = armature mass x armature accel [N]
    float lvdt_primary_m;        // LVDT table relative to ground, x [m]
    float lvdt_rel_m;           // LVDT auxiliary mass relative to the table, xa - x [m]
    // truth
    float disp_m;              // x [m]
    float vel_mps;             // x' [m/s]
    float relvel_mps;          // damper sliding velocity x' - xa' [m/s]
};

// The controller's answer to the frame with the same seq.
struct Command {
    int64_t seq;    // seq of the frame it answers (-1: none)
    float cmd_V;    // damper voltage command [V], 0..10
    uint32_t flags; // CTL_F_* of the firmware core
    bool valid;     // false: no answer (lost/late); the previous command is held
};

class ControllerLink {
public:
    virtual ~ControllerLink() = default;
    // Deliver one frame, return the command computed from it (lockstep).
    virtual Command exchange(const SensorFrame &frame) = 0;
    // Telemetry counters, name -> value, for the run's JSON.
    virtual std::vector<std::pair<std::string, double>> counters() const = 0;
    virtual std::string name() const = 0;
    // Every row of the analysis series as it is produced (columns of
    // kTraceColumnNames, sim.hpp), whether or not the trace is kept. The LCM
    // transport publishes them as rig_truth; the default ignores them.
    virtual void on_row(const double *row) { (void)row; }
};

// The firmware core's configuration for rc (what the in-process link runs;
// rig-emu ctl-config prints it for satmd-ctrl). Not yet validated.
ctl_config_t controller_config(const RigConfig &rc);

// The transports this build knows ("inproc", ...).
std::vector<std::string> transport_names();
// Throws ConfigError for an unknown transport or a configuration the
// controller rejects (naming the field).
std::unique_ptr<ControllerLink> make_link(const std::string &transport, const RigConfig &rc);

} // namespace satmd::emu

#endif
