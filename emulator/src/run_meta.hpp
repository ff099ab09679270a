// satmd emulator: the JSON description of one finished run (rig-emu run's
// stdout line and PREFIX.json; rig-emu serve's answer header).
#ifndef SATMD_EMU_RUN_META_HPP
#define SATMD_EMU_RUN_META_HPP

#include <string>

#include <nlohmann/json.hpp>

#include "satmd_emu/config.hpp"
#include "satmd_emu/params.hpp"
#include "satmd_emu/sim.hpp"

namespace satmd::emu {

// Every key's resolved value (numbers as numbers, text as text).
nlohmann::json params_json(const ParamSet &ps);

// model, transport, params, plant constants, rates, columns, rows, times and counters.
nlohmann::json run_meta_json(const std::string &model, const std::string &link_name, const ParamSet &ps,
                             const RigConfig &rc, const RunResult &r);

// rig-emu serve: one JSON request per line on `in`, each answered on `out` by one
// JSON header line and the requested series as raw little-endian float64 (serve.cpp).
int cmd_serve(std::FILE *in, std::FILE *out);

} // namespace satmd::emu

#endif
