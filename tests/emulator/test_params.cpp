// Parameter registry: declarations, layering and the rejection messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <set>
#include <fstream>

#include "satmd_emu/config.hpp"
#include "satmd_emu/params.hpp"

using namespace satmd::emu;

namespace {

std::string error_of(const std::function<void()> &f) {
    try {
        f();
    } catch (const ConfigError &e) {
        return e.what();
    }
    return "(no error)";
}

std::string write_file(const std::string &name, const std::string &text) {
    const std::string path = ::testing::TempDir() + name;
    std::ofstream(path) << text;
    return path;
}

} // namespace

TEST(Params, EveryKeyDeclaredOnceWithDefaultInRange) {
    std::set<std::string> seen;
    for (const auto &d : param_defs()) {
        EXPECT_TRUE(seen.insert(d.key).second) << d.key << " declared twice";
        EXPECT_FALSE(d.help.empty()) << d.key;
        if (d.kind == ParamKind::Real || d.kind == ParamKind::Integer) {
            EXPECT_LE(d.min, d.def) << d.key;
            EXPECT_LE(d.def, d.max) << d.key;
        }
        if (d.kind == ParamKind::Enum) {
            EXPECT_NE(std::find(d.choices.begin(), d.choices.end(), d.def_text), d.choices.end()) << d.key;
        }
    }
    // the keys of interfaces.md
    for (const char *k : {"primary.mass", "primary.freq_hz", "primary.zeta", "tmd.mass_ratio", "tmd.beta",
                          "tmd.zeta", "damper.f_max", "damper.f_min_rel", "damper.sigma0", "damper.sigma1",
                          "damper.v_s", "damper.bandwidth_hz", "controller.algorithm", "controller.w",
                          "excitation.f_start", "excitation.f_stop", "excitation.duration_s",
                          "excitation.amplitude_n"})
        EXPECT_NE(find_param(k), nullptr) << k;
}

TEST(Params, OutOfRangeNamesKeyValueAndRange) {
    ParamSet ps;
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "tmd.beta=3"); }), "--set tmd.beta=3: out of range [0.5, 1.5]");
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "damper.f_min_rel=-0.1"); }),
              "--set damper.f_min_rel=-0.1: out of range [0, 1]");
}

TEST(Params, UnknownKeyNotANumberBadWordNaN) {
    ParamSet ps;
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "tmd.bta=0.9"); }),
              "--set tmd.bta=0.9: unknown key 'tmd.bta' (rig-emu params lists them)");
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "tmd.beta=abc"); }),
              "--set tmd.beta=abc: 'abc' is not a number (tmd.beta in [0.5, 1.5])");
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "controller.algorithm=pid"); }),
              "--set controller.algorithm=pid: 'pid' is not one of passive|dbg|vbg|davbg");
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "tmd.beta=nan"); }),
              "--set tmd.beta=nan: tmd.beta must be a finite number, range [0.5, 1.5]");
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "controller.hp_order=2.5"); }),
              "--set controller.hp_order=2.5: controller.hp_order must be an integer in [2, 4]");
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "tmd.beta"); }), "--set tmd.beta: expected KEY=VALUE");
    // nothing was changed by the refused writes
    EXPECT_DOUBLE_EQ(ps.num("tmd.beta"), 0.965);
}

TEST(Params, LaterWinsAndModelThenFileThenSet) {
    const std::string cfg = write_file("emu_later.toml", "[tmd]\nbeta = 0.9\nzeta = 0.02\n[controller]\nalgorithm = \"vbg\"\n");
    ParamSet ps = build_params("ref-dbg", cfg, {"tmd.beta=0.95", "tmd.beta=0.96"});
    EXPECT_DOUBLE_EQ(ps.num("tmd.beta"), 0.96);       // --set, last one
    EXPECT_DOUBLE_EQ(ps.num("tmd.zeta"), 0.02);       // file over model
    EXPECT_EQ(ps.text("controller.algorithm"), "vbg"); // file over model
    EXPECT_EQ(ps.text("damper.type"), "lugre");        // model
}

TEST(Params, TomlErrorsNameFileLineKeyAndRange) {
    const std::string bad_key = write_file("emu_badkey.toml", "[tmd]\nbeta = 0.9\nbetta = 1\n");
    EXPECT_EQ(error_of([&] { build_params("ref-dbg", bad_key, {}); }),
              bad_key + ":3: tmd.betta: unknown key 'tmd.betta' (rig-emu params lists them)");
    const std::string bad_range = write_file("emu_badrange.toml", "sim.rate_hz = 10\n");
    EXPECT_EQ(error_of([&] { build_params("ref-dbg", bad_range, {}); }),
              bad_range + ":1: sim.rate_hz=10: out of range [100, 10000000]");
    const std::string bad_syntax = write_file("emu_badsyntax.toml", "[tmd\nbeta = 0.9\n");
    EXPECT_NE(error_of([&] { build_params("ref-dbg", bad_syntax, {}); }).find("--config " + bad_syntax), std::string::npos);
    EXPECT_NE(error_of([&] { build_params("ref-dbg", "/nonexistent/x.toml", {}); }).find("/nonexistent/x.toml"),
              std::string::npos);
    const std::string bad_type = write_file("emu_badtype.toml", "[tmd]\nbeta = true\n");
    EXPECT_NE(error_of([&] { build_params("ref-dbg", bad_type, {}); }).find("tmd.beta: unsupported value type"),
              std::string::npos);
}

TEST(Params, CurveTable) {
    ParamSet ps;
    apply_assignment(ps, "damper.curve=0:30,5:120,10:190");
    RigConfig rc = resolve("x", ps);
    EXPECT_DOUBLE_EQ(rc.damper.request_N(0), 30);
    EXPECT_DOUBLE_EQ(rc.damper.request_N(2.5), 75);
    EXPECT_DOUBLE_EQ(rc.damper.request_N(10), 190);
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "damper.curve=0:30,0:40"); }),
              "--set damper.curve=0:30,0:40: voltages must increase strictly (0 then 0)");
    EXPECT_EQ(error_of([&] { apply_assignment(ps, "damper.curve=0:30,12:40"); }),
              "--set damper.curve=0:30,12:40: voltage 12 out of range [0, 10]");
    const std::string arr = write_file("emu_curve.toml", "[damper]\ncurve = [[0, 10], [10, 100]]\n");
    ParamSet ps2 = build_params("ref-dbg", arr, {});
    EXPECT_EQ(ps2.text("damper.curve"), "0:10,10:100");
    // default: linear f_min .. f_max
    RigConfig d = resolve("x", ParamSet());
    EXPECT_DOUBLE_EQ(d.damper.request_N(0), 6.5);
    EXPECT_DOUBLE_EQ(d.damper.request_N(10), 130);
    EXPECT_DOUBLE_EQ(d.damper.request_N(5), 68.25);
}

TEST(Params, CrossChecksBeforeTheRun) {
    EXPECT_EQ(error_of([] { resolve("x", build_params("fw-davbg", "", {"controller.rate_hz=700"})); }),
              "controller.rate_hz=700: must divide sim.rate_hz=20000 into an integer (ratio 28.57142857)");
    EXPECT_EQ(error_of([] { resolve("x", build_params("ref-dbg", "", {"sim.analysis_rate_hz=3000"})); }),
              "sim.analysis_rate_hz=3000: must divide sim.rate_hz=20000 into an integer (ratio 6.666666667)");
    EXPECT_EQ(error_of([] { resolve("x", build_params("ref-dbg", "", {"excitation.f_stop=10"})); }),
              "excitation.f_stop=10: must exceed excitation.f_start=11");
    EXPECT_EQ(error_of([] { build_params("nope", "", {}); }),
              "--model nope: unknown model (one of ref-op|ref-isa|ref-dbg|ref-vbg|davbg|bare|fw-davbg|fw-dbg|fw-vbg|fw-passive)");
}

TEST(Models, PresetsMatchTheThesisTable) {
    const double mu = 0.03;
    ParamSet op = build_params("ref-op", "", {});
    EXPECT_NEAR(op.num("tmd.beta"), 1 / (1 + mu), 1e-12);
    EXPECT_NEAR(op.num("tmd.zeta"), std::sqrt(3 * mu / (8 * std::pow(1 + mu, 3))), 1e-12);
    EXPECT_EQ(op.text("damper.type"), "none");
    // derived values follow the mass ratio but never override an explicit key
    ParamSet op5 = build_params("ref-op", "", {"tmd.mass_ratio=0.05", "tmd.zeta=0.2"});
    EXPECT_NEAR(op5.num("tmd.beta"), 1 / 1.05, 1e-12);
    EXPECT_DOUBLE_EQ(op5.num("tmd.zeta"), 0.2);
    EXPECT_DOUBLE_EQ(build_params("ref-isa", "", {}).num("tmd.beta"), 0.943);
    EXPECT_EQ(build_params("ref-isa", "", {}).text("damper.type"), "ideal");
    EXPECT_DOUBLE_EQ(build_params("ref-dbg", "", {}).num("tmd.beta"), 0.965);
    EXPECT_DOUBLE_EQ(build_params("ref-vbg", "", {}).num("tmd.beta"), 0.92);
    EXPECT_DOUBLE_EQ(build_params("davbg", "", {}).num("tmd.beta"), 0.852);
    EXPECT_DOUBLE_EQ(build_params("davbg", "", {}).num("controller.w"), 115);
    EXPECT_EQ(build_params("fw-davbg", "", {}).text("controller.mode"), "sampled");
    EXPECT_EQ(build_params("fw-davbg", "", {}).text("controller.sensing"), "accel");
    RigConfig bare = resolve("bare", build_params("bare", "", {}));
    EXPECT_FALSE(bare.plant.has_tmd);
    EXPECT_EQ(bare.damper.type, DamperType::None);
}
