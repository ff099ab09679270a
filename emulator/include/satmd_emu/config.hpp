// satmd emulator: model presets and the resolved configuration of one run.
#ifndef SATMD_EMU_CONFIG_HPP
#define SATMD_EMU_CONFIG_HPP

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "satmd/ctl.h"
#include "satmd_emu/params.hpp"

namespace satmd::emu {

// ---- model presets ------------------------------------------------------
// A model is a named set of key overrides applied on top of the defaults,
// before the config file and --set. `derive` computes keys that follow from
// others (REF-OP's tuning from the mass ratio); it never overrides a key the
// user set explicitly.
struct ModelPreset {
    std::string name;
    std::string summary;
    std::vector<std::pair<std::string, std::string>> overrides;
    std::function<void(ParamSet &)> derive; // may be empty
};

const std::vector<ModelPreset> &model_presets();
const ModelPreset *find_model(const std::string &name);

// defaults -> preset overrides -> TOML file -> --set (in order) -> derived
// (the preset's own, then the firmware's sensor limits from the sensor ranges
// unless written).
// Throws ConfigError (bad model name, file, key, value).
ParamSet build_params(const std::string &model, const std::string &config_path,
                      const std::vector<std::string> &assignments);

// ---- resolved configuration ----------------------------------------------
enum class DamperType { None, LuGre, Ideal, Mr };
enum class ExcitationKind { Chirp, Sine, Steps, Random, File, Unbalance };
// kind unbalance: how the machine's speed runs
enum class SpeedProfile { Up, Down, Steady, Steps };
// sensors.accel_dead: which accelerometer stops, and what it then reads
enum class DeadChannel { None, Table, Aux };
enum class DeadReads { Rail, Zero, NaN };
enum class ControlMode { Continuous, Sampled };
enum class Sensing { Ideal, Accel };

struct PlantConfig {
    double m_kg, k_Npm, c_Nspm;    // primary
    double ma_kg, ka_Npm, ca_Nspm; // auxiliary (0 when there is no TMD)
    double omega_a_rps;            // TMD natural frequency, 2 pi beta f (nominal f)
    double f_hz;                   // the structure's frequency, f (1 + detune): k = m (2 pi f_hz)^2
    bool has_tmd;
};

// MR damper (damper.type = mr, satmd_emu/mr_damper.hpp): the Spencer et al. (1997) model's
// coefficients in SI per volt of coil input u, and the force scale S applied to all of them.
struct MrConfig {
    double c0a, c0b, k0, c1a, c1b, k1, x0;   // N*s/m, N*s/(m V), N/m, N*s/m, N*s/(m V), N/m, m
    double alpha_a, alpha_b;                 // N/m, N/(m V)
    double gamma, beta, A, n;                // 1/m^n, 1/m^n, -, -
    double eta;                              // coil input lag, 1/s
    double u_max;                            // coil input at a 10 V command, V
    double scale;                            // S: every force coefficient x S
};

struct DamperConfig {
    DamperType type;
    MrConfig mr;
    double f_max_N, f_min_N, fc_ratio;
    double sigma0_Npm, sigma1_Nspm, v_s_mps;
    double act_wn_rps, act_zeta;
    double c_on_Nspm; // ideal damper: damping coefficient at 10 V
    // Voltage -> requested friction level, piecewise linear, clamped.
    std::vector<CurvePoint> curve;
    double request_N(double cmd_V) const;
    // Friction level F_S from the actuator output: the residual friction is
    // a floor applied after the low-pass.
    double friction_level_N(double actuator_N) const { return actuator_N > f_min_N ? actuator_N : f_min_N; }
};

// What the rig itself needs of the controller's configuration (run loop,
// command levels), and the firmware's whole configuration (core).
struct ControllerConfig {
    ControlMode mode;
    double rate_hz;
    Sensing sensing;
    double cmd_on_V, cmd_off_V;
    int delay_samples;
    ctl_config_t core; // controller.<key> through the core's table; rate_hz as set (see controller_config)
};

struct SensorConfig {
    double accel_lp_hz;
    double accel_hp_hz; // charge amplifier's own 1st-order high-pass (0 = none)
    double accel_noise_mps2, lvdt_noise_m;
    double accel_bias_mps2;                    // constant offset after the amplifier (table +, aux -, armature +)
    double accel_drift_mps2, accel_drift_tau_s; // Gauss-Markov offset drift: RMS, correlation time
    int adc_bits;
    double accel_range_mps2, armature_range_mps2;
    double lvdt_table_range_m, lvdt_aux_range_m;
    double armature_mass_kg;
    DeadChannel accel_dead = DeadChannel::None; // from accel_dead_at_s on the channel reads accel_dead_reads
    DeadReads accel_dead_reads = DeadReads::Rail;
    double accel_dead_at_s = 0;
};

// A sine's frequency from t_s on (kind steps; the phase stays continuous).
struct FreqStep {
    double t_s, f_hz;
};

// A force on a uniform grid t_i = t0_s + i / rate_hz (kinds random and file):
// interpolated linearly, or (cubic) by a Catmull-Rom spline; 0 outside.
struct ForceTable {
    double rate_hz = 0, t0_s = 0;
    bool cubic = false;
    std::vector<double> f_N;
};

struct ExcitationConfig {
    ExcitationKind kind;
    double f_start_hz, f_stop_hz, duration_s, amplitude_N, ramp_s, freq_hz;
    std::vector<FreqStep> steps;                // kind steps, first at t = 0
    double band_lo_hz = 0, band_hi_hz = 0;      // kind random
    double rms_N = 0;                           // kind random
    std::shared_ptr<const ForceTable> table;    // kinds random, file
    double freq2_hz = 0, amplitude2_N = 0;      // kind sine: a second tone (0 = none)
    double me_kgm = 0;                          // kind unbalance: m e; force m e Omega^2
    SpeedProfile profile = SpeedProfile::Up;    // kind unbalance (Up/Down: f_start_hz -> f_stop_hz as resolved)
};

// The excitation.* keys into the config (the chirp scaled by detune_factor,
// a random force drawn, a file read). Throws ConfigError naming the key.
ExcitationConfig resolve_excitation(const ParamSet &ps, double detune_factor, double sim_rate_hz);
// A random force's table is drawn once per process and kept (the most recent, up to 96 MB):
// the same keys give the same table object. forget_random_tables() drops them (the next
// resolve draws again: a test of the draw itself).
void forget_random_tables();

struct RigConfig {
    std::string model;
    PlantConfig plant;
    DamperConfig damper;
    ControllerConfig ctl;
    SensorConfig sensors;
    ExcitationConfig exc;
    double sim_rate_hz, analysis_rate_hz;
    uint64_t seed;
    int steps_per_sample;   // sim steps per controller sample (sampled mode)
    int steps_per_analysis; // sim steps per written row
};

// Cross-checks the set (integral rate ratios, f_stop vs f_start, ...) and
// fills the plain struct the simulation runs on. Throws ConfigError.
RigConfig resolve(const std::string &model, const ParamSet &ps);

} // namespace satmd::emu

#endif
