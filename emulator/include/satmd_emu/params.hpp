// satmd emulator: the parameter registry.
//
// Every tunable quantity of the rig is declared exactly once (params.cpp) with
// its key, unit, default, valid range and a help line. A ParamSet holds the
// resolved values of one run; it is filled in layers (defaults, model preset,
// TOML file, --set) and every write is checked against the declaration, so a
// bad configuration is rejected before anything is simulated.
#ifndef SATMD_EMU_PARAMS_HPP
#define SATMD_EMU_PARAMS_HPP

#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace satmd::emu {

// A configuration error: the message names the key, the value and the allowed
// range or set. The CLI prints it as "rig-emu: error: <message>" and exits 2.
class ConfigError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

enum class ParamKind {
    Real,    // any finite number in [min, max]
    Integer, // an integral number in [min, max]
    Enum,    // one of a listed set of words
    Table,   // voltage -> friction level table "V:N,V:N,..." (empty = default)
};

struct ParamDef {
    std::string key;
    ParamKind kind;
    std::string unit;
    double def;                       // Real/Integer default
    double min, max;                  // Real/Integer range (inclusive)
    std::string def_text;             // Enum/Table default
    std::vector<std::string> choices; // Enum choices
    std::string help;
};

// All declarations, in a stable documented order.
const std::vector<ParamDef> &param_defs();
// nullptr when unknown.
const ParamDef *find_param(const std::string &key);

// One point of a voltage -> friction level curve.
struct CurvePoint {
    double volt_V;
    double force_N;
};

// Parse and validate "V:N,V:N,...": at least two points, voltages strictly
// increasing within [0, 10] V, forces finite and >= 0. Throws ConfigError
// naming `what`.
std::vector<CurvePoint> parse_curve(const std::string &what, const std::string &text);

class ParamSet {
public:
    ParamSet(); // all defaults

    // Set from text (CLI, preset, TOML string): checks the key, parses the
    // number / word and checks the range. `origin` prefixes the error
    // ("--set tmd.beta=3", "cfg.toml: [tmd] beta").
    void set_text(const std::string &key, const std::string &value, const std::string &origin);
    // Set a number (TOML number, derived value).
    void set_number(const std::string &key, double value, const std::string &origin);

    double num(const std::string &key) const;        // Real/Integer
    const std::string &text(const std::string &key) const; // Enum/Table
    bool is_number(const std::string &key) const;

    // Keys written by the user (config file or --set), used so that derived
    // preset values never override an explicit choice.
    const std::set<std::string> &explicit_keys() const { return explicit_; }
    void mark_explicit(const std::string &key) { explicit_.insert(key); }

    // Value as it would be written back on the command line.
    std::string value_text(const std::string &key) const;

private:
    const ParamDef &def_of(const std::string &key, const std::string &origin) const;
    std::map<std::string, double> num_;
    std::map<std::string, std::string> text_;
    std::set<std::string> explicit_;
};

// "KEY=VALUE" -> ParamSet; origin "--set KEY=VALUE".
void apply_assignment(ParamSet &ps, const std::string &assignment);

// Read a TOML file: tables map to key prefixes ([tmd] beta = 0.9 is
// tmd.beta). Unknown keys, wrong types and out-of-range values are errors.
void apply_toml_file(ParamSet &ps, const std::string &path);

// Human formatting of a number for messages ("3", "0.0125", "2e+04").
std::string fmt_num(double v);

} // namespace satmd::emu

#endif
