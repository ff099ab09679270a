// satmd emulator: every parameter, declared once.
#include "satmd_emu/params.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include <toml++/toml.h>

namespace satmd::emu {

namespace {

ParamDef declare(std::string key, ParamKind kind, std::string unit, double def, double lo, double hi,
                 std::string def_text, std::vector<std::string> choices, std::string help) {
    ParamDef d;
    d.key = std::move(key);
    d.kind = kind;
    d.unit = std::move(unit);
    d.def = def;
    d.min = lo;
    d.max = hi;
    d.def_text = std::move(def_text);
    d.choices = std::move(choices);
    d.help = std::move(help);
    return d;
}
ParamDef real(const char *key, const char *unit, double def, double lo, double hi, const char *help) {
    return declare(key, ParamKind::Real, unit, def, lo, hi, "", {}, help);
}
ParamDef integer(const char *key, const char *unit, double def, double lo, double hi, const char *help) {
    return declare(key, ParamKind::Integer, unit, def, lo, hi, "", {}, help);
}
ParamDef text(const char *key, const char *unit, const char *def, const char *help) {
    return declare(key, ParamKind::Text, unit, 0, 0, 0, def, {}, help);
}
ParamDef word(const char *key, const char *def, std::vector<std::string> choices, const char *help) {
    return declare(key, ParamKind::Enum, "", 0, 0, 0, def, std::move(choices), help);
}

// The float the table holds as the decimal it was written as (0.005f -> 0.005):
// the shortest text that reads back to the same float.
double decimal(float f) {
    if (!std::isfinite(f)) return static_cast<double>(f);
    char b[32];
    for (int digits = 1; digits <= 9; ++digits) {
        std::snprintf(b, sizeof b, "%.*g", digits, static_cast<double>(f));
        const double v = std::strtod(b, nullptr);
        if (static_cast<float>(v) == f) return v;
    }
    return static_cast<double>(f);
}

// What the emulator adds to the table's help line.
const char *emulator_note(const std::string &key) {
    if (key == "rate_hz") return "; sampled mode, must divide sim.rate_hz (continuous mode: sim.rate_hz)";
    if (key == "accel_max_mps2") return "; default sensors.accel_range_mps2";
    if (key == "disp_max_m") return "; default sensors.lvdt_table_range_m";
    return "";
}

// controller.<key> for one entry of the firmware's parameter table.
ParamDef core_def(const ctl_param_desc_t &t) {
    ParamDef d = declare(std::string("controller.") + t.key, ParamKind::Real, t.unit, decimal(t.def), decimal(t.min),
                         decimal(t.max), "", {}, std::string(t.help) + emulator_note(t.key));
    if (t.alias) d.alias = std::string("controller.") + t.alias;
    d.min_exclusive = t.min_exclusive;
    d.max_rate_frac = decimal(t.max_rate_frac);
    d.core = &t;
    if (t.type == CTL_PTYPE_U8 || t.type == CTL_PTYPE_U32) d.kind = ParamKind::Integer;
    if (t.type == CTL_PTYPE_ENUM) {
        d.kind = ParamKind::Enum;
        d.choices.assign(t.values, t.values + t.n_values);
        d.def_text = t.values[static_cast<size_t>(t.def)];
        d.def = d.min = d.max = 0;
    }
    return d;
}

std::vector<ParamDef> build_defs() {
    // SI units throughout. Defaults: the reference configuration of
    // docs/physics.md, parameters (CDFD, continuous control); the controller's
    // are the firmware's.
    std::vector<ParamDef> defs = {
        real("primary.mass", "kg", 950, 1, 1e6, "primary (table) mass m"),
        real("primary.freq_hz", "Hz", 23, 0.1, 1000, "primary natural frequency; k = m (2 pi f)^2"),
        real("primary.zeta", "", 0.01, 0, 1, "primary damping ratio; c = 2 zeta m omega"),
        real("primary.detune", "", 0, -0.5, 0.5,
             "structure off-tuning delta: k scaled so its frequency is freq_hz (1 + delta); the TMD, c and the "
             "controller stay; a chirp's f_start, f_stop scale by (1 + delta)"),
        real("tmd.mass_ratio", "", 0.03, 0, 0.5, "auxiliary mass / primary mass; 0 = no TMD (bare primary)"),
        real("tmd.beta", "", 0.965, 0.5, 1.5, "tuning ratio f_a / f_primary; ka = ma (2 pi beta f)^2"),
        real("tmd.zeta", "", 0.01, 0, 2, "passive viscous damping ratio of the TMD; ca = 2 zeta ma omega_a"),
        word("damper.type", "lugre", {"none", "lugre", "ideal", "mr"},
             "controllable damper: none, LuGre dry friction (CDFD), ideal switchable viscous (ISA), "
             "magnetorheological (Spencer et al. 1997 Bouc-Wen model)"),
        real("damper.f_max", "N", 130, 0, 1e5, "friction level when fully ON (F_S at 10 V)"),
        real("damper.f_min_rel", "", 0.05, 0, 1, "residual friction as a fraction of f_max; floor after the actuator low-pass"),
        real("damper.fc_ratio", "", 0.9, 0.05, 1, "Coulomb / static friction ratio F_C / F_S"),
        real("damper.sigma0", "N/m", 6e5, 1, 1e9, "LuGre bristle stiffness"),
        real("damper.sigma1", "N*s/m", 155, 0, 1e6, "LuGre bristle damping"),
        real("damper.v_s", "m/s", 0.01, 1e-6, 10, "Stribeck transition velocity"),
        real("damper.bandwidth_hz", "Hz", 115, 0.1, 1e5, "actuator 2nd-order low-pass natural frequency"),
        real("damper.act_zeta", "", 0.7, 0.05, 5, "actuator 2nd-order low-pass damping ratio"),
        real("damper.zeta_on", "", 2, 0, 100, "ideal damper: damping ratio at 10 V; c = (V/10) 2 zeta_on ma omega_a"),
        declare("damper.curve", ParamKind::Table, "V:N", 0, 0, 0, "", {},
                "voltage -> requested friction level, \"V:N,V:N,...\" (linear between points, "
                "clamped outside); empty = linear 0 V -> f_min, 10 V -> f_max"),
        // MR damper (damper.type = mr): Spencer, Dyke, Sain, Carlson (1997) Table 1 in SI,
        // per volt of the coil input u; docs/physics.md, MR damper
        real("damper.mr_c0a", "N*s/m", 2100, 0, 1e9, "MR: c0 = c0a + c0b u, viscous (paper 21.0 N s/cm)"),
        real("damper.mr_c0b", "N*s/(m*V)", 350, 0, 1e9, "MR: c0 per volt of u (paper 3.50 N s/(cm V))"),
        real("damper.mr_k0", "N/m", 4690, 0, 1e9, "MR: stiffness k0 in parallel with c0 (paper 46.9 N/cm)"),
        real("damper.mr_c1a", "N*s/m", 28300, 1e-6, 1e9, "MR: c1 = c1a + c1b u, series dashpot (paper 283 N s/cm)"),
        real("damper.mr_c1b", "N*s/(m*V)", 295, 0, 1e9, "MR: c1 per volt of u (paper 2.95 N s/(cm V))"),
        real("damper.mr_k1", "N/m", 500, 0, 1e9, "MR: accumulator stiffness k1 (paper 5.00 N/cm)"),
        real("damper.mr_x0", "m", 0, -10, 10,
             "MR: accumulator spring's free length x0 (paper 0.143 m; 0 in the rig: no preload)"),
        real("damper.mr_alpha_a", "N/m", 14000, 0, 1e10, "MR: alpha = alpha_a + alpha_b u, Bouc-Wen gain (paper 140 N/cm)"),
        real("damper.mr_alpha_b", "N/(m*V)", 69500, 0, 1e10, "MR: alpha per volt of u (paper 695 N/(cm V))"),
        real("damper.mr_gamma", "1/m^n", 3.63e6, 0, 1e12, "MR: Bouc-Wen gamma (paper 363 1/cm^2)"),
        real("damper.mr_beta", "1/m^n", 3.63e6, 0, 1e12, "MR: Bouc-Wen beta (paper 363 1/cm^2)"),
        real("damper.mr_bw_a", "", 301, 1e-6, 1e6, "MR: Bouc-Wen A (paper 301)"),
        real("damper.mr_n", "", 2, 1, 10, "MR: Bouc-Wen exponent n (paper 2)"),
        real("damper.mr_eta", "1/s", 190, 1e-3, 1e6, "MR: coil input lag u' = -eta (u - u_c) (paper 190 1/s)"),
        real("damper.mr_u_max", "V", 2.25, 0, 100,
             "MR: the driver: coil input u_c = (cmd / 10 V) u_max (paper's range 0..2.25 V)"),
        real("damper.mr_scale", "", 0.1129, 1e-9, 1e6,
             "MR: force scale S on every force coefficient (alpha, c0, c1, k0, k1); default: full input "
             "at the reference sweep's velocities reaches f_max (docs/physics.md, MR damper)"),
        word("controller.mode", "continuous", {"continuous", "sampled"},
             "continuous: law evaluated every integration step on true states; sampled: at rate_hz with the sensor model and ZOH"),
        integer("controller.delay_samples", "samples", 1, 0, 100,
                "sampled mode: the command computed from sample k is applied from t_{k+delay}"),
        // here: controller.<key> of every firmware parameter (core_defs)
        real("sensors.accel_lp_hz", "Hz", 100, 1, 1e5, "charge amplifier low-pass (2nd-order Butterworth) -3 dB corner"),
        real("sensors.accel_hp_hz", "Hz", 0, 0, 1e4,
             "charge amplifier high-pass (1st order) -3 dB corner, before the low-pass; 0 = none (DC-coupled)"),
        real("sensors.accel_noise_mps2", "m/s^2", 0, 0, 100, "accelerometer white noise RMS per sample (seeded)"),
        real("sensors.accel_bias_mps2", "m/s^2", 0, -100, 100,
             "accelerometer offset after the amplifier: table +b, auxiliary -b, armature +b"),
        real("sensors.accel_drift_mps2", "m/s^2", 0, 0, 100,
             "accelerometer offset drift, 1st-order Gauss-Markov from 0, stationary RMS (seeded; each channel its own)"),
        real("sensors.accel_drift_tau_s", "s", 100, 1e-3, 1e6, "correlation time of the offset drift"),
        real("sensors.lvdt_noise_m", "m", 0, 0, 1e-2, "LVDT white noise RMS (seeded)"),
        integer("sensors.adc_bits", "bit", 16, 0, 32, "ADC resolution over each sensor's range; 0 = no quantisation"),
        real("sensors.accel_range_mps2", "m/s^2", 50, 1e-3, 1e5, "table and auxiliary accelerometer range (+/-)"),
        real("sensors.armature_range_mps2", "m/s^2", 200, 1e-3, 1e6, "shaker armature accelerometer range (+/-)"),
        real("sensors.lvdt_table_range_m", "m", 5e-3, 1e-6, 1, "LVDT table-to-ground range (+/-)"),
        real("sensors.lvdt_aux_range_m", "m", 2.5e-3, 1e-6, 1, "LVDT auxiliary-to-table range (+/-)"),
        real("sensors.armature_mass_kg", "kg", 2.943, 1e-3, 1e3, "shaker armature mass: force = mass x armature accel"),
        word("sensors.accel_dead", "none", {"none", "table", "aux"},
             "an accelerometer channel that dies at accel_dead_at_s (table or auxiliary) and then reads accel_dead_reads"),
        real("sensors.accel_dead_at_s", "s", 10, 0, 1e5, "time the dead channel stops"),
        word("sensors.accel_dead_reads", "rail", {"rail", "zero", "nan"},
             "what a dead channel reads: the ADC's negative full scale (rail, an open IEPE input), 0, or NaN"),
        word("excitation.kind", "chirp", {"chirp", "sine", "steps", "random", "file", "unbalance"},
             "linear chirp f_start -> f_stop (down if f_stop < f_start), a fixed sine at freq_hz (and freq2_hz), a "
             "sine stepping in frequency (steps), band-limited random force (random), a force time series (file), "
             "a rotating unbalance m e Omega^2 with a speed profile (unbalance)"),
        real("excitation.f_start", "Hz", 11, 0.01, 1e4, "chirp start frequency (x (1 + primary.detune))"),
        real("excitation.f_stop", "Hz", 35, 0.01, 1e4, "chirp stop frequency (x (1 + primary.detune))"),
        real("excitation.duration_s", "s", 200, 1e-3, 1e5, "run length (chirp sweep time)"),
        real("excitation.amplitude_n", "N", 160, 0, 1e6, "force amplitude (half peak-to-peak)"),
        real("excitation.ramp_s", "s", 1, 0, 1e5, "soft start: force x min(1, t / ramp_s); 0 = none"),
        real("excitation.freq_hz", "Hz", 23, 0.01, 1e4, "sine frequency (kind = sine; kind unbalance: steady speed)"),
        real("excitation.freq2_hz", "Hz", 25, 0.01, 1e4, "kind sine: frequency of a second tone (two-tone excitation)"),
        real("excitation.amplitude2_n", "N", 0, 0, 1e6, "kind sine: amplitude of the second tone; 0 = one tone"),
        real("excitation.me_kgm", "kg*m", 0.0077, 0, 100,
             "kind unbalance: unbalance mass x eccentricity; force m e (2 pi f)^2 (0.0077: 161 N at 23 Hz)"),
        word("excitation.speed_profile", "up", {"up", "down", "steady", "steps"},
             "kind unbalance: run-up min(f_start, f_stop) -> max linearly over duration_s (up), spin-down max -> min "
             "(down), constant at freq_hz (steady), or held at each speed of excitation.steps (steps, dwell_s as "
             "kind steps); the ramp's speeds x (1 + primary.detune) as the chirp's"),
        text("excitation.steps", "s:Hz", "",
             "kind steps: \"TIME_S:FREQ_HZ,...\", the frequency from each time on (first at 0), phase continuous, "
             "amplitude_n"),
        real("excitation.dwell_s", "s", 0, 0, 1e5,
             "kind steps: > 0 = excitation.steps is \"FREQ_HZ,...\", each held this long; 0 = times given"),
        real("excitation.band_lo_hz", "Hz", 11, 0, 1e4, "kind random: lower band edge (flat spectrum inside)"),
        real("excitation.band_hi_hz", "Hz", 35, 0.01, 1e4, "kind random: upper band edge"),
        real("excitation.rms_n", "N", 113.1, 0, 1e6,
             "kind random: force RMS over the run (before the ramp); default the sweep's, 160 N / sqrt 2"),
        integer("excitation.seed", "", 1, 0, 4294967295.0, "kind random: generator seed of the force"),
        text("excitation.file", "", "",
             "kind file: force time series, .npy or CSV (force [N]; or time [s], force [N]); played as is"),
        real("excitation.file_rate_hz", "Hz", 0, 0, 1e7,
             "kind file: sample rate of a force-only file; 0 = the file's first column is a uniform time"),
        real("sim.rate_hz", "Hz", 10000, 100, 1e7, "integration rate (RK4; 10 kHz is within 0.1 % of 40 kHz, docs/physics.md)"),
        real("sim.analysis_rate_hz", "Hz", 2000, 1, 1e7, "rate of the written time series; must divide sim.rate_hz"),
        integer("sim.seed", "", 1, 0, 4294967295.0, "noise generator seed"),
    };
    auto at = std::find_if(defs.begin(), defs.end(), [](const ParamDef &d) { return d.key == "sensors.accel_lp_hz"; });
    std::vector<ParamDef> core;
    for (size_t i = 0; i < ctl_params_count(); ++i) core.push_back(core_def(ctl_params_table()[i]));
    defs.insert(at, core.begin(), core.end());
    return defs;
}

[[noreturn]] void param_fail(const std::string &msg) { throw ConfigError(msg); }

bool parse_double(const std::string &s, double &out) {
    if (s.empty()) return false;
    const char *b = s.c_str();
    char *e = nullptr;
    out = std::strtod(b, &e);
    while (*e == ' ' || *e == '\t') ++e;
    return e != b && *e == '\0';
}

} // namespace

std::string fmt_num(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

std::string range_text(const ParamDef &d) {
    std::string hi;
    if (d.max_rate_frac > 0)
        hi = fmt_num(d.max_rate_frac) + " x loop rate)";
    else if (std::isinf(d.max))
        hi = "inf)";
    else
        hi = fmt_num(d.max) + "]";
    return (d.min_exclusive ? "(" : "[") + fmt_num(d.min) + ", " + hi;
}

std::string choices_text(const ParamDef &d) {
    std::string s;
    for (size_t i = 0; i < d.choices.size(); ++i) s += (i ? "|" : "") + d.choices[i];
    return s;
}

const std::vector<ParamDef> &param_defs() {
    static const std::vector<ParamDef> defs = build_defs();
    return defs;
}

const ParamDef *find_param(const std::string &key) {
    for (const auto &d : param_defs())
        if (d.key == key || (!d.alias.empty() && d.alias == key)) return &d;
    return nullptr;
}

std::vector<CurvePoint> parse_curve(const std::string &what, const std::string &text) {
    std::vector<CurvePoint> pts;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        auto colon = item.find(':');
        double v = 0, f = 0;
        if (colon == std::string::npos || !parse_double(item.substr(0, colon), v) ||
            !parse_double(item.substr(colon + 1), f))
            param_fail(what + ": point '" + item + "' is not V:N (e.g. 0:6.5,10:130)");
        if (!std::isfinite(v) || v < 0 || v > 10)
            param_fail(what + ": voltage " + fmt_num(v) + " out of range [0, 10]");
        if (!std::isfinite(f) || f < 0 || f > 1e5)
            param_fail(what + ": force " + fmt_num(f) + " out of range [0, 100000]");
        if (!pts.empty() && v <= pts.back().volt_V)
            param_fail(what + ": voltages must increase strictly (" + fmt_num(pts.back().volt_V) +
                 " then " + fmt_num(v) + ")");
        pts.push_back({v, f});
    }
    if (pts.size() < 2) param_fail(what + ": a curve needs at least two points V:N");
    return pts;
}

ParamSet::ParamSet() {
    for (const auto &d : param_defs()) {
        if (d.kind == ParamKind::Real || d.kind == ParamKind::Integer)
            num_[d.key] = d.def;
        else
            text_[d.key] = d.def_text;
    }
}

const ParamDef &ParamSet::def_of(const std::string &key, const std::string &origin) const {
    const ParamDef *d = find_param(key);
    if (!d) param_fail(origin + ": unknown key '" + key + "' (rig-emu params lists them)");
    return *d;
}

void ParamSet::set_number(const std::string &key, double v, const std::string &origin) {
    const ParamDef &d = def_of(key, origin);
    if (d.kind == ParamKind::Enum)
        param_fail(origin + ": " + key + " takes one of " + choices_text(d) + ", not a number");
    if (d.kind == ParamKind::Table)
        param_fail(origin + ": " + key + " takes a table \"V:N,V:N,...\", not a number");
    if (d.kind == ParamKind::Text) param_fail(origin + ": " + key + " takes text (" + d.help + "), not a number");
    if (!std::isfinite(v)) param_fail(origin + ": " + key + " must be a finite number, range " + range_text(d));
    if ((d.min_exclusive ? v <= d.min : v < d.min) || v > d.max) param_fail(origin + ": out of range " + range_text(d));
    if (d.kind == ParamKind::Integer && v != std::floor(v))
        param_fail(origin + ": " + key + " must be an integer in " + range_text(d));
    num_[d.key] = v;
    written_.insert(d.key);
}

void ParamSet::set_text(const std::string &key, const std::string &value, const std::string &origin) {
    const ParamDef &d = def_of(key, origin);
    switch (d.kind) {
    case ParamKind::Real:
    case ParamKind::Integer: {
        double v = 0;
        if (!parse_double(value, v))
            param_fail(origin + ": '" + value + "' is not a number (" + key + " in " + range_text(d) +
                 (d.unit.empty() ? "" : " " + d.unit) + ")");
        set_number(key, v, origin);
        return;
    }
    case ParamKind::Enum:
        if (std::find(d.choices.begin(), d.choices.end(), value) == d.choices.end())
            param_fail(origin + ": '" + value + "' is not one of " + choices_text(d));
        break;
    case ParamKind::Table:
        if (!value.empty()) parse_curve(origin, value);
        break;
    case ParamKind::Text: break;
    }
    text_[d.key] = value;
    written_.insert(d.key);
}

const std::string &ParamSet::canonical(const std::string &key) const {
    const ParamDef *d = find_param(key);
    return d ? d->key : key;
}

// The canonical key is looked up first: most callers pass it, and an alias costs a scan.
double ParamSet::num(const std::string &key) const {
    auto it = num_.find(key);
    if (it == num_.end()) it = num_.find(canonical(key));
    if (it == num_.end()) throw std::logic_error("not a numeric parameter: " + key);
    return it->second;
}

const std::string &ParamSet::text(const std::string &key) const {
    auto it = text_.find(key);
    if (it == text_.end()) it = text_.find(canonical(key));
    if (it == text_.end()) throw std::logic_error("not a text parameter: " + key);
    return it->second;
}

bool ParamSet::is_number(const std::string &key) const {
    return num_.count(key) != 0 || num_.count(canonical(key)) != 0;
}

void ParamSet::mark_explicit(const std::string &key) { explicit_.insert(canonical(key)); }

std::string ParamSet::value_text(const std::string &key) const {
    return is_number(key) ? fmt_num(num(key)) : text(key);
}

void apply_assignment(ParamSet &ps, const std::string &a) {
    const std::string origin = "--set " + a;
    auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0) param_fail(origin + ": expected KEY=VALUE");
    std::string key = a.substr(0, eq);
    ps.set_text(key, a.substr(eq + 1), origin);
    ps.mark_explicit(key);
}

namespace {

void apply_toml_table(ParamSet &ps, const toml::table &tbl, const std::string &prefix,
                      const std::string &path) {
    for (const auto &[k, node] : tbl) {
        std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (const auto *sub = node.as_table()) {
            apply_toml_table(ps, *sub, key, path);
            continue;
        }
        const auto &src = node.source().begin;
        std::string origin = path + ":" + std::to_string(src.line) + ": " + key;
        const ParamDef *d = find_param(key);
        if (!d) param_fail(origin + ": unknown key '" + key + "' (rig-emu params lists them)");
        if (auto v = node.value<double>()) {
            origin += "=" + fmt_num(*v);
            ps.set_number(key, *v, origin);
        } else if (auto s = node.value<std::string>()) {
            origin += "=" + *s;
            ps.set_text(key, *s, origin);
        } else if (const auto *arr = node.as_array(); arr && d->kind == ParamKind::Table) {
            // [[0, 6.5], [10, 130]]
            std::string t;
            for (const auto &p : *arr) {
                const auto *pa = p.as_array();
                if (!pa || pa->size() != 2 || !(*pa)[0].value<double>() || !(*pa)[1].value<double>())
                    param_fail(origin + ": expected an array of [volt_V, force_N] pairs");
                t += (t.empty() ? "" : ",") + fmt_num(*(*pa)[0].value<double>()) + ":" +
                     fmt_num(*(*pa)[1].value<double>());
            }
            ps.set_text(key, t, origin);
        } else {
            param_fail(origin + ": unsupported value type (numbers and strings only)");
        }
        ps.mark_explicit(key);
    }
}

} // namespace

void apply_toml_file(ParamSet &ps, const std::string &path) {
    toml::table tbl;
    try {
        tbl = toml::parse_file(path);
    } catch (const toml::parse_error &e) {
        const auto &b = e.source().begin;
        param_fail("--config " + path + ": " + std::string(e.description()) +
             (b.line ? " (line " + std::to_string(b.line) + ")" : ""));
    }
    apply_toml_table(ps, tbl, "", path);
}

} // namespace satmd::emu
