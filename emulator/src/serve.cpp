// rig-emu serve: a persistent worker, run after run in one process, no files.
//
// Request: one JSON object per line on stdin,
//   {"id": ANY, "model": "fw-davbg", "set": {"tmd.beta": "0.9", ...},
//    "config": "F.toml" (optional), "series": ["force_N", "x_m", ...] (optional)}
// "set" values are strings parsed exactly as `rig-emu run --set KEY=VALUE` parses
// them (numbers are accepted too and written out first). Answer: one JSON line
//   {"id": .., "ok": true, "series": [...], "rows": N, "bytes": B, "meta": {...}}
// where meta is what `rig-emu run` prints, followed by B = 8 N len(series) bytes:
// each requested series in order, N little-endian float64 values. A request that
// cannot run is answered {"id": .., "ok": false, "error": "..."} (no bytes) and the
// worker serves the next line. End of input ends the worker (exit 0).
//
// "analysis": true (optional) computes a chirp's indices in the worker
// (satmd_emu/sweep_indices.hpp) into meta "analysis": {"I1", "I2", "r_peak", "n_segments",
// "x_rms_m", "x_peak_m", "a_rms_mps2", "a_peak_mps2"}, and then the series are not sent
// ("series": [], 0 bytes); where it cannot (another kind, data numpy's analysis refuses)
// meta "analysis" is {"why": "..."} and the requested series come as without it.
// "analysis": "with-series" analyses as true does and sends the requested series anyway.
// "analysis": "all-kinds" analyses as true does, and also a random force and an unbalance's
// run-up or run-down; meta "analysis" then names the "kind" analysed, and for a random
// force its figures are over the steady part, from "steady_from_s", with "x_rms_se_rel"
// (null where too short); whether its band gives I1/I2 the caller judges (excited.judge).
//
// "out": PREFIX (optional) also writes PREFIX.npy and PREFIX.json as `rig-emu run --out
// PREFIX` does (the same bytes; meta then has "npy" as in that file).
//
// Batch: {"batch": [REQUEST, ...]} (each item as above; an item without "series" or
// "analysis" takes the batch's own, if any) is answered with one answer per item, in order, each
// exactly as if it had been sent alone. The items that share a shape (sim_batch.hpp) are
// integrated side by side in vector lanes, each bit-identical to its run alone; "lanes" in
// an item's meta says how ("avx2", "sse2", or "scalar" when it ran alone).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_meta.hpp"
#include "satmd_emu/link.hpp"
#include "satmd_emu/npy.hpp"
#include "satmd_emu/sim_batch.hpp"
#include "satmd_emu/sweep_indices.hpp"

namespace satmd::emu {

using nlohmann::json;

json params_json(const ParamSet &ps) {
    json j = json::object();
    for (const auto &d : param_defs()) {
        if (ps.is_number(d.key))
            j[d.key] = ps.num(d.key);
        else
            j[d.key] = ps.text(d.key);
    }
    return j;
}

json run_meta_json(const std::string &model, const std::string &link_name, const ParamSet &ps,
                   const RigConfig &rc, const RunResult &r) {
    const RunCounters &c = r.counters;
    json ctl = json::object();
    for (const auto &[k, v] : r.link_counters) ctl[k] = v;
    return {
        {"model", model},
        {"transport", link_name},
        {"params", params_json(ps)},
        {"k_Npm", rc.plant.k_Npm},
        {"m_kg", rc.plant.m_kg},
        {"ma_kg", rc.plant.ma_kg},
        {"ka_Npm", rc.plant.ka_Npm},
        {"c_Nspm", rc.plant.c_Nspm},
        {"ca_Nspm", rc.plant.ca_Nspm},
        {"f_primary_hz", rc.plant.f_hz},
        {"sim_rate_hz", rc.sim_rate_hz},
        {"analysis_rate_hz", rc.analysis_rate_hz},
        {"controller_rate_hz", rc.ctl.mode == ControlMode::Sampled ? rc.ctl.rate_hz : rc.sim_rate_hz},
        {"columns", std::vector<std::string>(kTraceColumnNames, kTraceColumnNames + kTraceCols)},
        {"rows", r.rows},
        {"wall_s", r.wall_s},
        {"cpu_s", r.cpu_s},
        {"sim_s", r.sim_s},
        {"steps_per_s", r.wall_s > 0 ? static_cast<double>(c.steps) / r.wall_s : 0.0},
        {"counters",
         {{"steps", c.steps},
          {"frames", c.frames},
          {"commands_invalid", c.commands_invalid},
          {"seq_mismatch", c.seq_mismatch},
          {"commands_not_finite", c.commands_not_finite},
          {"commands_out_of_range", c.commands_out_of_range},
          {"cmd_changes", c.cmd_changes},
          {"adc_clipped", c.adc_clipped},
          {"accel_dead", c.accel_dead},
          {"on_fraction", c.on_fraction},
          {"damper_power_W", c.damper_power_W},
          {"controller", ctl}}},
    };
}

namespace {

std::string column_names() {
    std::string s;
    for (int i = 0; i < kTraceCols; ++i) s += std::string(i ? "|" : "") + kTraceColumnNames[i];
    return s;
}

// "set" object -> KEY=VALUE strings, as the command line's --set takes them
std::vector<std::string> set_args(const json &set) {
    std::vector<std::string> out;
    if (set.is_null()) return out;
    if (!set.is_object()) throw ConfigError("request: \"set\" must be an object {\"key\": \"value\", ...}");
    for (const auto &[k, v] : set.items()) {
        std::string text;
        if (v.is_string())
            text = v.get<std::string>();
        else if (v.is_number())
            text = v.dump(); // shortest text that reads back as the same double
        else
            throw ConfigError("--set " + k + "=" + v.dump() + ": a value must be a string or a number");
        out.push_back(k + "=" + text);
    }
    return out;
}

std::vector<int> series_columns(const json &series) {
    std::vector<int> cols;
    if (series.is_null()) return cols;
    if (!series.is_array()) throw ConfigError("request: \"series\" must be a list of column names");
    for (const auto &s : series) {
        int found = -1;
        for (int i = 0; i < kTraceCols; ++i)
            if (s.is_string() && s.get<std::string>() == kTraceColumnNames[i]) found = i;
        if (found < 0) throw ConfigError("series " + s.dump() + ": unknown column (one of " + column_names() + ")");
        cols.push_back(found);
    }
    return cols;
}

void answer_line(std::FILE *out, const json &j) {
    const std::string line = j.dump() + "\n";
    std::fwrite(line.data(), 1, line.size(), out);
}

// One request; throws ConfigError / std::exception for an answer with "ok": false.
// The parts of one request that are known before its run.
struct Prepared {
    json id;
    std::string out; // PREFIX of PREFIX.npy / .json, or empty
    std::string model;
    std::vector<int> cols;
    bool analyse = false;     // "analysis": true, "with-series" or "all-kinds"
    bool keep_series = false; // "with-series"
    bool any_kind = false;    // "all-kinds"
    ParamSet ps;
    RigConfig rc;
};

Prepared prepare(const json &req) {
    if (!req.is_object()) throw ConfigError("request: expected a JSON object per line");
    if (!req.contains("model") || !req["model"].is_string())
        throw ConfigError("request: \"model\" (a string, rig-emu models lists them) is required");
    const std::string model = req["model"].get<std::string>();
    const std::string config = req.contains("config") && req["config"].is_string() ? req["config"].get<std::string>() : "";
    const std::vector<std::string> sets = set_args(req.value("set", json()));
    std::vector<int> cols = series_columns(req.value("series", json()));
    ParamSet ps = build_params(model, config, sets);
    RigConfig rc = resolve(model, ps);
    std::string out;
    if (req.contains("out")) {
        if (!req["out"].is_string() || req["out"].get<std::string>().empty())
            throw ConfigError("request: \"out\" must be a file prefix (a non-empty string)");
        out = req["out"].get<std::string>();
        const std::string probe = out + ".json"; // writable before the run, as rig-emu run
        std::FILE *pf = std::fopen(probe.c_str(), "w");
        if (!pf) throw ConfigError("--out " + out + ": cannot write " + probe + ": " + std::strerror(errno));
        std::fclose(pf);
    }
    bool analyse = false, keep_series = false, any_kind = false;
    if (req.contains("analysis")) {
        const json &a = req["analysis"];
        if (a.is_boolean())
            analyse = a.get<bool>();
        else if (a.is_string() && a.get<std::string>() == "with-series")
            analyse = keep_series = true;
        else if (a.is_string() && a.get<std::string>() == "all-kinds")
            analyse = any_kind = true;
        else
            throw ConfigError("request: \"analysis\": " + a.dump() +
                              ": must be true, false, \"with-series\" or \"all-kinds\"");
    }
    return Prepared{req.value("id", json()), out,      model,        std::move(cols), analyse,
                    keep_series,             any_kind, std::move(ps), std::move(rc)};
}

void answer_run(const Prepared &p, const RunResult &r, const json &lanes, std::FILE *out) {
    json meta = run_meta_json(p.model, "inproc", p.ps, p.rc, r);
    std::vector<int> cols = p.cols;
    if (p.analyse) {
        const SweepIndices si = sweep_indices(r, p.rc, 0.5, 1.5, p.any_kind);
        if (si.ok) {
            meta["analysis"] = {{"I1", si.I1}, {"I2", si.I2}, {"r_peak", si.r_peak}, {"n_segments", si.n_segments},
                                {"x_rms_m", si.x_rms_m}, {"x_peak_m", si.x_peak_m}, {"a_rms_mps2", si.a_rms_mps2},
                                {"a_peak_mps2", si.a_peak_mps2}};
            if (p.any_kind) meta["analysis"]["kind"] = si.kind; // (true: a chirp's, as before)
            if (si.kind == "random") {
                meta["analysis"]["steady_from_s"] = si.steady_from_s;
                // NaN (too short for 20 batches of 10) as null: JSON has no NaN
                if (std::isfinite(si.x_rms_se_rel)) meta["analysis"]["x_rms_se_rel"] = si.x_rms_se_rel;
                else meta["analysis"]["x_rms_se_rel"] = nullptr;
            }
            if (!p.keep_series) cols.clear(); // the indices are here: no series cross the pipe
        } else {
            meta["analysis"] = {{"why", si.why}};
        }
    }
    json names = json::array();
    for (int c : cols) names.push_back(kTraceColumnNames[c]);
    if (!p.out.empty()) { // the files of rig-emu run --out (main.cpp, cmd_run)
        write_npy(p.out + ".npy", r.trace.data(), r.rows, kTraceCols);
        meta["npy"] = p.out + ".npy";
        const std::string line = meta.dump() + "\n";
        std::FILE *jf = std::fopen((p.out + ".json").c_str(), "w");
        if (!jf || std::fputs(line.c_str(), jf) < 0 || std::fclose(jf) != 0)
            throw std::runtime_error("cannot write " + p.out + ".json");
    }
    meta["lanes"] = lanes;
    json head = {{"id", p.id}, {"ok", true}, {"series", names}, {"rows", r.rows},
                 {"bytes", r.rows * cols.size() * sizeof(double)}, {"meta", meta}};
    answer_line(out, head);
    // the column block, kept between answers (fresh pages cost a fault per 4 kB)
    static std::vector<double> block;
    block.resize(r.rows * cols.size());
    const double *row = r.trace.data();
    for (size_t i = 0; i < r.rows && !cols.empty(); ++i, row += kTraceCols)
        for (size_t j = 0; j < cols.size(); ++j) block[j * r.rows + i] = row[cols[j]];
    std::fwrite(block.data(), sizeof(double), block.size(), out); // x86-64: little-endian
}

// A batch: every item prepared (a refused one answered at its place), the runs together.
void serve_batch(const json &req, std::FILE *out) {
    const json &items = req["batch"];
    if (!items.is_array()) throw ConfigError("request: \"batch\" must be a list of requests");
    std::vector<Prepared> ok;
    std::vector<std::pair<json, std::string>> refused; // id, error
    std::vector<int> slot;                             // per item: index into ok, or -1 - index into refused
    for (const auto &it0 : items) {
        json it = it0;
        for (const char *k : {"series", "analysis"}) // the batch's own, for an item without
            if (it.is_object() && !it.contains(k) && req.contains(k)) it[k] = req[k];
        try {
            ok.push_back(prepare(it));
            slot.push_back(static_cast<int>(ok.size()) - 1);
        } catch (const std::exception &e) {
            refused.emplace_back(it.is_object() ? it.value("id", json()) : json(), e.what());
            slot.push_back(-static_cast<int>(refused.size()));
        }
    }
    std::vector<RigConfig> rcs;
    for (const auto &p : ok) rcs.push_back(p.rc);
    // answers in the items' order, each as soon as it and those before it are done; a
    // run's trace goes back to the pool once answered (the next group of lanes reuses it)
    std::vector<RunResult> res(ok.size());
    std::vector<std::string> how(ok.size());
    std::vector<bool> have(ok.size(), false);
    size_t next = 0;
    auto flush = [&]() {
        for (; next < slot.size(); ++next) {
            const int s = slot[next];
            if (s < 0) {
                const auto &[id, err] = refused[static_cast<size_t>(-s - 1)];
                answer_line(out, {{"id", id}, {"ok", false}, {"error", err}});
                continue;
            }
            const size_t k = static_cast<size_t>(s);
            if (!have[k]) return;
            if (!res[k].failure.empty()) {
                answer_line(out, {{"id", ok[k].id}, {"ok", false}, {"error", res[k].failure}});
            } else {
                answer_run(ok[k], res[k], json(how[k]), out);
                recycle_trace(std::move(res[k].trace));
            }
            res[k] = RunResult{};
        }
    };
    simulate_batch(rcs, [&](size_t k, RunResult &&r, const std::string &kind) {
        res[k] = std::move(r);
        how[k] = kind;
        have[k] = true;
        flush();
        std::fflush(out); // the client reads these while the next group runs
    });
    flush();
}

void serve_one(const json &req, std::FILE *out) {
    if (req.is_object() && req.contains("batch")) return serve_batch(req, out);
    const Prepared p = prepare(req);
    auto link = make_link("inproc", p.rc);
    const RunResult r = simulate(p.rc, *link, true);
    answer_run(p, r, json("scalar"), out);
}

} // namespace

int cmd_serve(std::FILE *in, std::FILE *out) {
    std::string line;
    for (int ch; (ch = std::fgetc(in)) != EOF;) {
        if (ch != '\n') {
            line.push_back(static_cast<char>(ch));
            continue;
        }
        if (line.find_first_not_of(" \t\r") == std::string::npos) {
            line.clear();
            continue;
        }
        json req;
        json id;
        try {
            req = json::parse(line);
            if (req.is_object()) id = req.value("id", json());
            serve_one(req, out);
        } catch (const json::exception &e) {
            answer_line(out, {{"id", id}, {"ok", false}, {"error", std::string("request: not valid JSON: ") + e.what()}});
        } catch (const std::exception &e) {
            answer_line(out, {{"id", id}, {"ok", false}, {"error", e.what()}});
        }
        std::fflush(out);
        line.clear();
    }
    return 0;
}

} // namespace satmd::emu
