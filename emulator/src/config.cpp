// satmd emulator: model presets (declared here, once) and resolution of a
// ParamSet into the plain RigConfig the simulation runs on.
#include "satmd_emu/config.hpp"

#include <algorithm>
#include <cmath>

#include "satmd/ctl_product.h"
#include "satmd/param_text.h"

namespace satmd::emu {

namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void fail(const std::string &msg) { throw ConfigError(msg); }

using Overrides = std::vector<std::pair<std::string, std::string>>;

// Continuous-control thesis references: ideal noiseless sensors, the law
// evaluated at the integration rate.
const Overrides kContinuous = {{"controller.mode", "continuous"}, {"controller.sense", "ideal"}};
// Firmware configurations: the core at its real loop rate with its own
// signal chain from the accelerometers.
const Overrides kFirmware = {{"controller.mode", "sampled"}, {"controller.rate_hz", "500"},
                             {"controller.sense", "accel"}, {"controller.delay_samples", "1"}};

// Realistic sensors (docs/physics.md, sensors): a piezoelectric charge
// accelerometer with its charge amplifier, a 16-bit ADC, an LVDT.
const Overrides kRealSensors = {{"sensors.accel_hp_hz", "0.5"},        {"sensors.accel_noise_mps2", "0.005"},
                                {"sensors.accel_bias_mps2", "0.05"},   {"sensors.accel_drift_mps2", "0.02"},
                                {"sensors.accel_drift_tau_s", "100"},  {"sensors.lvdt_noise_m", "1e-6"}};

// The controller of the product model: the firmware's own product configuration
// (ctl_config_product, firmware/core/src/ctl_product.c, what a board runs by default),
// as controller.<key> overrides of every entry that differs from the table's default.
Overrides product_controller() {
    ctl_config_t def, prod;
    ctl_config_default(&def);
    ctl_config_product(&prod);
    Overrides o;
    char a[64], b[64];
    for (size_t i = 0; i < ctl_params_count(); ++i) {
        const ctl_param_desc_t *d = &ctl_params_table()[i];
        satmd_param_format(d, &def, a, sizeof a);
        satmd_param_format(d, &prod, b, sizeof b);
        if (std::string(a) != b) o.emplace_back(std::string("controller.") + d->key, b);
    }
    return o;
}

Overrides join(const Overrides &a, const Overrides &b) {
    Overrides r = a;
    r.insert(r.end(), b.begin(), b.end());
    return r;
}

// REF-OP: Den Hartog's optimum for a harmonic force on an undamped primary.
void derive_optimal_passive(ParamSet &ps) {
    const double mu = ps.num("tmd.mass_ratio");
    if (!ps.explicit_keys().count("tmd.beta"))
        ps.set_number("tmd.beta", 1.0 / (1.0 + mu), "model ref-op: tmd.beta = 1/(1+mu)");
    if (!ps.explicit_keys().count("tmd.zeta"))
        ps.set_number("tmd.zeta", std::sqrt(3.0 * mu / (8.0 * std::pow(1.0 + mu, 3))),
                      "model ref-op: tmd.zeta = sqrt(3 mu / (8 (1+mu)^3))");
}

// The firmware rejects samples beyond the sensor ranges it is told: unless
// set, its limits are the rig's sensor ranges.
void derive_sensor_limits(ParamSet &ps) {
    const std::pair<const char *, const char *> limits[] = {
        {"controller.accel_max_mps2", "sensors.accel_range_mps2"},
        {"controller.disp_max_m", "sensors.lvdt_table_range_m"}};
    for (const auto &[limit, range] : limits)
        if (!ps.written(limit)) ps.set_number(limit, ps.num(range), std::string("derived: ") + limit + " = " + range);
}

std::vector<ModelPreset> build_models() {
    return {
        {"ref-op", "optimal passive TMD (beta = 1/(1+mu), zeta_a = sqrt(3mu/(8(1+mu)^3))), no damper",
         join(kContinuous, {{"damper.type", "none"}, {"controller.law", "passive"}}),
         derive_optimal_passive},
        {"ref-isa", "ideal semi-active: switchable viscous damper zeta_on 2, DBG, + 1 % passive",
         join(kContinuous, {{"tmd.beta", "0.943"}, {"tmd.zeta", "0.01"}, {"damper.type", "ideal"},
                            {"damper.zeta_on", "2"}, {"controller.law", "dbg"}}),
         nullptr},
        {"ref-dbg", "practical: CDFD (LuGre) + 1 % passive, DBG",
         join(kContinuous, {{"tmd.beta", "0.965"}, {"tmd.zeta", "0.01"}, {"damper.type", "lugre"},
                            {"controller.law", "dbg"}}),
         nullptr},
        {"ref-vbg", "practical: CDFD (LuGre) + 1 % passive, VBG",
         join(kContinuous, {{"tmd.beta", "0.92"}, {"tmd.zeta", "0.01"}, {"damper.type", "lugre"},
                            {"controller.law", "vbg"}}),
         nullptr},
        {"davbg", "practical: CDFD (LuGre) + 1 % passive, DaVBG w = 115 1/s",
         join(kContinuous, {{"tmd.beta", "0.852"}, {"tmd.zeta", "0.01"}, {"damper.type", "lugre"},
                            {"controller.law", "davbg"}, {"controller.w_per_s", "115"}}),
         nullptr},
        {"bare", "the bare primary, no TMD (I1 = 50, I2 = 4.64 expected)",
         join(kContinuous, {{"tmd.mass_ratio", "0"}, {"damper.type", "none"},
                            {"controller.law", "passive"}}),
         nullptr},
        // Product configuration. w and beta found by a search over the
        // sampled, accel-sensed loop (see emulator/README.md, "fw-davbg tuning").
        // Relative velocity from the accelerometers too (no LVDT needed): 5 %
        // better than the LVDT derivative on I1 in this loop.
        {"fw-davbg", "firmware at 500 Hz, accelerometers only, DaVBG with the best w for that loop (w 15, beta 0.87)",
         join(kFirmware, {{"tmd.beta", "0.87"}, {"tmd.zeta", "0.01"}, {"damper.type", "lugre"},
                          {"controller.relvel_src", "accel"}, {"controller.law", "davbg"},
                          {"controller.w_per_s", "15"}}),
         nullptr},
        // The product: fw-davbg on realistic sensors (noise, offset and drift,
        // the charge amplifier's high-pass).
        // The product: the automatic law (firmware/core ctl_auto.h; docs/physics.md,
        // Automatic law), its schedule, beta and chain tuned with the study tools on the
        // reference up-sweep with these sensors (emulator/README.md, "fw-auto tuning").
        {"fw-auto", "the product: firmware at 500 Hz, accelerometers only, realistic sensors; automatic law "
                    "(estimated frequency, scheduled phase, identified structure), beta 0.8457",
         join(join(join(kFirmware, kRealSensors),
                   {{"tmd.beta", "0.8457"}, {"tmd.zeta", "0.01"}, {"damper.type", "lugre"}}),
              product_controller()),
         nullptr},
        {"fw-dbg", "firmware at 500 Hz, accel sensing, DBG (REF-DBG tuning)",
         join(kFirmware, {{"tmd.beta", "0.965"}, {"tmd.zeta", "0.01"}, {"damper.type", "lugre"},
                          {"controller.law", "dbg"}}),
         nullptr},
        {"fw-vbg", "firmware at 500 Hz, accel sensing, VBG (REF-VBG tuning)",
         join(kFirmware, {{"tmd.beta", "0.92"}, {"tmd.zeta", "0.01"}, {"damper.type", "lugre"},
                          {"controller.law", "vbg"}}),
         nullptr},
        {"fw-passive", "firmware at 500 Hz, constant command cmd_passive_V (friction-damped passive TMD)",
         join(kFirmware, {{"tmd.beta", "0.943"}, {"tmd.zeta", "0.01"}, {"damper.type", "lugre"},
                          {"controller.law", "passive"}}),
         nullptr},
        // The same laws on the MR damper (damper.type = mr, docs/physics.md "MR damper"); beta,
        // w tuned with the study tools on the reference sweep (emulator/README.md, "MR models").
        {"ref-mr-dbg", "MR damper (Spencer et al. 1997, scaled) + 1 % passive, DBG",
         join(kContinuous, {{"tmd.beta", "0.9575"}, {"tmd.zeta", "0.01"}, {"damper.type", "mr"},
                            {"controller.law", "dbg"}}),
         nullptr},
        {"mr-davbg", "MR damper + 1 % passive, DaVBG w = 470 1/s",
         join(kContinuous, {{"tmd.beta", "0.962"}, {"tmd.zeta", "0.01"}, {"damper.type", "mr"},
                            {"controller.law", "davbg"}, {"controller.w_per_s", "470"}}),
         nullptr},
        {"fw-mr-auto", "the product's firmware configuration (fw-auto) on the MR damper: 500 Hz, accelerometers "
                       "only, realistic sensors, automatic law; beta 0.9362, velocity predicted 10.8 ms ahead",
         // the product's velocity prediction lengthened by the coil's lag (auto_lead_s 1.9 -> 10.8 ms)
         join(join(join(join(kFirmware, kRealSensors),
                        {{"tmd.beta", "0.9362"}, {"tmd.zeta", "0.01"}, {"damper.type", "mr"}}),
                   product_controller()),
              {{"controller.auto_lead_s", "0.01083"}}),
         nullptr},
    };
}

int integral_ratio(double num, double den, const std::string &what) {
    const double r = num / den;
    const double n = std::round(r);
    if (n < 1 || std::fabs(r - n) > 1e-9 * n)
        fail(what + ": must divide sim.rate_hz=" + fmt_num(num) + " into an integer (ratio " +
             fmt_num(r) + ")");
    return static_cast<int>(n);
}

// The firmware's configuration from the controller.<key> values, field by
// field through the core's table (enums by the index of their name), each
// within the table's bounds relative to the loop rate (the firmware's own test).
ctl_config_t core_config(const ParamSet &ps, double ctl_rate) {
    ctl_config_t cfg;
    ctl_config_default(&cfg);
    for (const ParamDef &d : param_defs()) {
        if (!d.core) continue;
        double v = 0;
        if (d.kind == ParamKind::Enum)
            v = static_cast<double>(std::find(d.choices.begin(), d.choices.end(), ps.text(d.key)) - d.choices.begin());
        else
            v = ps.num(d.key);
        if (d.max_rate_frac > 0 &&
            ctl_param_check(d.core, static_cast<float>(v), static_cast<float>(ctl_rate)) != CTL_OK) {
            char range[160];
            satmd_param_range_text(d.core, range, sizeof range);
            fail(d.key + "=" + fmt_num(v) + ": outside " + range + " (a loop at " + fmt_num(ctl_rate) + " Hz)");
        }
        ctl_param_put(&cfg, d.core, static_cast<float>(v));
    }
    return cfg;
}

} // namespace

const std::vector<ModelPreset> &model_presets() {
    static const std::vector<ModelPreset> models = build_models();
    return models;
}

const ModelPreset *find_model(const std::string &name) {
    for (const auto &m : model_presets())
        if (m.name == name) return &m;
    return nullptr;
}

ParamSet build_params(const std::string &model, const std::string &config_path,
                      const std::vector<std::string> &assignments) {
    const ModelPreset *mp = find_model(model);
    if (!mp) {
        std::string names;
        for (const auto &m : model_presets()) names += (names.empty() ? "" : "|") + m.name;
        fail("--model " + model + ": unknown model (one of " + names + ")");
    }
    ParamSet ps;
    for (const auto &[k, v] : mp->overrides) ps.set_text(k, v, "model " + model + ": " + k + "=" + v);
    if (!config_path.empty()) apply_toml_file(ps, config_path);
    for (const auto &a : assignments) apply_assignment(ps, a);
    if (mp->derive) mp->derive(ps);
    derive_sensor_limits(ps);
    return ps;
}

double DamperConfig::request_N(double cmd_V) const {
    if (cmd_V <= curve.front().volt_V) return curve.front().force_N;
    for (size_t i = 1; i < curve.size(); ++i) {
        if (cmd_V <= curve[i].volt_V) {
            const auto &a = curve[i - 1], &b = curve[i];
            return a.force_N + (b.force_N - a.force_N) * (cmd_V - a.volt_V) / (b.volt_V - a.volt_V);
        }
    }
    return curve.back().force_N;
}

RigConfig resolve(const std::string &model, const ParamSet &ps) {
    RigConfig rc{};
    rc.model = model;
    const double two_pi = 2.0 * kPi;

    PlantConfig &p = rc.plant;
    p.m_kg = ps.num("primary.mass");
    // off-tuning (docs/physics.md, off-tuning): only k follows the detuned
    // frequency; c, the TMD and the controller keep the nominal values
    const double w1 = two_pi * ps.num("primary.freq_hz");
    const double detune = 1.0 + ps.num("primary.detune");
    p.f_hz = ps.num("primary.freq_hz") * detune;
    p.k_Npm = p.m_kg * (w1 * detune) * (w1 * detune);
    p.c_Nspm = 2.0 * ps.num("primary.zeta") * p.m_kg * w1;
    p.ma_kg = ps.num("tmd.mass_ratio") * p.m_kg;
    p.has_tmd = p.ma_kg > 0;
    p.omega_a_rps = w1 * ps.num("tmd.beta");
    p.ka_Npm = p.ma_kg * p.omega_a_rps * p.omega_a_rps;
    p.ca_Nspm = 2.0 * ps.num("tmd.zeta") * p.ma_kg * p.omega_a_rps;

    DamperConfig &d = rc.damper;
    const std::string &dt = ps.text("damper.type");
    d.type = dt == "lugre"   ? DamperType::LuGre
             : dt == "ideal" ? DamperType::Ideal
             : dt == "mr"    ? DamperType::Mr
                             : DamperType::None;
    if (!p.has_tmd) d.type = DamperType::None; // nothing to attach it to
    d.f_max_N = ps.num("damper.f_max");
    d.f_min_N = ps.num("damper.f_min_rel") * d.f_max_N;
    d.fc_ratio = ps.num("damper.fc_ratio");
    d.sigma0_Npm = ps.num("damper.sigma0");
    d.sigma1_Nspm = ps.num("damper.sigma1");
    d.v_s_mps = ps.num("damper.v_s");
    d.act_wn_rps = two_pi * ps.num("damper.bandwidth_hz");
    d.act_zeta = ps.num("damper.act_zeta");
    d.c_on_Nspm = 2.0 * ps.num("damper.zeta_on") * p.ma_kg * p.omega_a_rps;
    MrConfig &mr = d.mr;
    mr.c0a = ps.num("damper.mr_c0a");
    mr.c0b = ps.num("damper.mr_c0b");
    mr.k0 = ps.num("damper.mr_k0");
    mr.c1a = ps.num("damper.mr_c1a");
    mr.c1b = ps.num("damper.mr_c1b");
    mr.k1 = ps.num("damper.mr_k1");
    mr.x0 = ps.num("damper.mr_x0");
    mr.alpha_a = ps.num("damper.mr_alpha_a");
    mr.alpha_b = ps.num("damper.mr_alpha_b");
    mr.gamma = ps.num("damper.mr_gamma");
    mr.beta = ps.num("damper.mr_beta");
    mr.A = ps.num("damper.mr_bw_a");
    mr.n = ps.num("damper.mr_n");
    mr.eta = ps.num("damper.mr_eta");
    mr.u_max = ps.num("damper.mr_u_max");
    mr.scale = ps.num("damper.mr_scale");
    const std::string &curve = ps.text("damper.curve");
    if (curve.empty())
        d.curve = {{0.0, d.f_min_N}, {10.0, d.f_max_N}};
    else
        d.curve = parse_curve("damper.curve=" + curve, curve);

    ControllerConfig &c = rc.ctl;
    c.mode = ps.text("controller.mode") == "sampled" ? ControlMode::Sampled : ControlMode::Continuous;
    c.rate_hz = ps.num("controller.rate_hz");
    c.sensing = ps.text("controller.sense") == "accel" ? Sensing::Accel : Sensing::Ideal;
    c.cmd_on_V = ps.num("controller.cmd_on_V");
    c.cmd_off_V = ps.num("controller.cmd_off_V");
    c.delay_samples = static_cast<int>(ps.num("controller.delay_samples"));

    SensorConfig &s = rc.sensors;
    s.accel_lp_hz = ps.num("sensors.accel_lp_hz");
    s.accel_hp_hz = ps.num("sensors.accel_hp_hz");
    s.accel_noise_mps2 = ps.num("sensors.accel_noise_mps2");
    s.accel_bias_mps2 = ps.num("sensors.accel_bias_mps2");
    s.accel_drift_mps2 = ps.num("sensors.accel_drift_mps2");
    s.accel_drift_tau_s = ps.num("sensors.accel_drift_tau_s");
    s.lvdt_noise_m = ps.num("sensors.lvdt_noise_m");
    s.adc_bits = static_cast<int>(ps.num("sensors.adc_bits"));
    s.accel_range_mps2 = ps.num("sensors.accel_range_mps2");
    s.armature_range_mps2 = ps.num("sensors.armature_range_mps2");
    s.lvdt_table_range_m = ps.num("sensors.lvdt_table_range_m");
    s.lvdt_aux_range_m = ps.num("sensors.lvdt_aux_range_m");
    s.armature_mass_kg = ps.num("sensors.armature_mass_kg");
    const std::string &dead = ps.text("sensors.accel_dead"), &reads = ps.text("sensors.accel_dead_reads");
    s.accel_dead = dead == "table" ? DeadChannel::Table : dead == "aux" ? DeadChannel::Aux : DeadChannel::None;
    s.accel_dead_reads = reads == "zero" ? DeadReads::Zero : reads == "nan" ? DeadReads::NaN : DeadReads::Rail;
    s.accel_dead_at_s = ps.num("sensors.accel_dead_at_s");

    rc.sim_rate_hz = ps.num("sim.rate_hz");
    rc.analysis_rate_hz = ps.num("sim.analysis_rate_hz");
    rc.seed = static_cast<uint64_t>(ps.num("sim.seed"));
    rc.exc = resolve_excitation(ps, detune, rc.sim_rate_hz);

    // cross-parameter checks
    rc.steps_per_analysis = integral_ratio(rc.sim_rate_hz, rc.analysis_rate_hz,
                                           "sim.analysis_rate_hz=" + fmt_num(rc.analysis_rate_hz));
    rc.steps_per_sample = 1;
    if (c.mode == ControlMode::Sampled)
        rc.steps_per_sample =
            integral_ratio(rc.sim_rate_hz, c.rate_hz, "controller.rate_hz=" + fmt_num(c.rate_hz));
    c.core = core_config(ps, c.mode == ControlMode::Sampled ? c.rate_hz : rc.sim_rate_hz);
    if (s.accel_hp_hz >= 0.5 * s.accel_lp_hz)
        fail("sensors.accel_hp_hz=" + fmt_num(s.accel_hp_hz) + ": out of range [0, " + fmt_num(0.5 * s.accel_lp_hz) +
             ") for sensors.accel_lp_hz=" + fmt_num(s.accel_lp_hz) + " (0 = no high-pass)");
    if (s.accel_lp_hz >= 0.45 * rc.sim_rate_hz)
        fail("sensors.accel_lp_hz=" + fmt_num(s.accel_lp_hz) + ": out of range [1, " +
             fmt_num(0.45 * rc.sim_rate_hz) + ") for sim.rate_hz=" + fmt_num(rc.sim_rate_hz));
    if (d.type == DamperType::LuGre && d.act_wn_rps / two_pi > 0.1 * rc.sim_rate_hz)
        fail("damper.bandwidth_hz=" + fmt_num(d.act_wn_rps / two_pi) + ": out of range (0, " +
             fmt_num(0.1 * rc.sim_rate_hz) + "] for sim.rate_hz=" + fmt_num(rc.sim_rate_hz));
    return rc;
}

} // namespace satmd::emu
