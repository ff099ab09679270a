// The structure's off-tuning (primary.detune) and the excitation kinds.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "satmd_emu/excitation.hpp"

using namespace satmd::emu;
using namespace satmd::emu::test;

TEST(Detune, OnlyTheStructureAndTheSweepMove) {
    const RigConfig nom = config("ref-isa", {});
    for (double d : {-0.08, 0.04}) {
        const RigConfig rc = config("ref-isa", {"primary.detune=" + std::to_string(d)});
        EXPECT_NEAR(rc.plant.k_Npm / nom.plant.k_Npm, (1 + d) * (1 + d), 1e-12);
        EXPECT_NEAR(rc.plant.f_hz, 23.0 * (1 + d), 1e-12);
        // TMD, primary damper coefficient and the ideal damper hold their absolute values
        EXPECT_EQ(rc.plant.ka_Npm, nom.plant.ka_Npm);
        EXPECT_EQ(rc.plant.ca_Nspm, nom.plant.ca_Nspm);
        EXPECT_EQ(rc.plant.c_Nspm, nom.plant.c_Nspm);
        EXPECT_EQ(rc.damper.c_on_Nspm, nom.damper.c_on_Nspm);
        EXPECT_NEAR(rc.exc.f_start_hz, 11.0 * (1 + d), 1e-12);
        EXPECT_NEAR(rc.exc.f_stop_hz, 35.0 * (1 + d), 1e-12);
    }
}

TEST(Detune, BarePrimaryResonatesAtTheDetunedFrequency) {
    // driven at f0 (1 + d) the bare primary amplifies F/k' by 1/(2 zeta'),
    // zeta' = c / (2 sqrt(k' m)) = zeta / (1 + d); 2 % off that frequency it
    // is well below (a resonance 0.5 % off would cost ~20 %)
    for (double d : {-0.08, 0.08}) {
        const double f = 23.0 * (1 + d);
        for (double off : {0.0, 0.02}) {
            RigConfig rc = config("bare", {"primary.detune=" + std::to_string(d), "excitation.kind=sine",
                                           "excitation.freq_hz=" + std::to_string(f * (1 + off)),
                                           "excitation.duration_s=15", "excitation.ramp_s=0.5"});
            RunResult r = run(rc);
            const double amp = fit_amplitude(r, 2, f * (1 + off), 12.0, 15.0);
            const double h = amp / (rc.exc.amplitude_N / rc.plant.k_Npm);
            if (off == 0.0)
                EXPECT_NEAR(h, 50.0 * (1 + d), 0.01 * 50.0) << d;
            else
                EXPECT_LT(h, 0.5 * 50.0 * (1 + d)) << d;
        }
    }
}

TEST(Detune, OutOfRangeNamesTheKey) {
    try {
        config("ref-op", {"primary.detune=0.6"});
        FAIL() << "accepted";
    } catch (const ConfigError &e) {
        EXPECT_STREQ(e.what(), "--set primary.detune=0.6: out of range [-0.5, 0.5]");
    }
}

namespace {

std::string error_of(const std::vector<std::string> &sets, const std::string &model = "ref-op") {
    try {
        config(model, sets);
    } catch (const ConfigError &e) {
        return e.what();
    }
    return "(no error)";
}

// upward zero crossings of the force column per second over [t0, t1)
double crossings_per_s(const RunResult &r, double t0, double t1) {
    int n = 0;
    for (size_t i = 1; i < r.rows; ++i) {
        const double t = col(r, i, 0);
        if (t >= t0 && t < t1 && col(r, i - 1, 1) < 0 && col(r, i, 1) >= 0) ++n;
    }
    return n / (t1 - t0);
}

std::string write_text_file(const std::string &name, const std::string &text) {
    const std::string path = testing::TempDir() + name;
    std::FILE *f = std::fopen(path.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
    return path;
}

} // namespace

TEST(Excitation, DownSweepRunsItsLawBackwards) {
    const RigConfig rc = config("ref-op", {"excitation.f_start=35", "excitation.f_stop=11"});
    const Excitation e(rc.exc);
    EXPECT_DOUBLE_EQ(e.inst_freq_hz(0), 35);
    EXPECT_DOUBLE_EQ(e.inst_freq_hz(100), 23);
    EXPECT_DOUBLE_EQ(e.inst_freq_hz(200), 11);
    ExcitationGrid grid(rc.exc, 1.0 / 40000);
    double err = 0;
    for (uint64_t j = 0; j < 8000000; j += 1) {
        const double f = grid.next();
        if (j % 97 == 0) err = std::max(err, std::fabs(f - e.force_N(static_cast<double>(j) / 40000)));
    }
    EXPECT_LT(err, 1e-8 * 160);
}

TEST(Excitation, StepsChangeFrequencyWithContinuousPhase) {
    RigConfig rc = config("ref-op", {"excitation.kind=steps", "excitation.steps=0:20,4:22.5,8:23.4",
                                     "excitation.duration_s=12", "sim.analysis_rate_hz=10000"});
    RunResult r = run(rc);
    EXPECT_NEAR(crossings_per_s(r, 1, 4), 20, 0.34);
    EXPECT_NEAR(crossings_per_s(r, 4, 8), 22.5, 0.26);
    EXPECT_NEAR(crossings_per_s(r, 8, 12), 23.4, 0.26);
    // no jump at a step: one sample's change stays below 2 pi f A dt
    double worst = 0;
    for (size_t i = 1; i < r.rows; ++i) worst = std::max(worst, std::fabs(col(r, i, 1) - col(r, i - 1, 1)));
    EXPECT_LT(worst, 2 * M_PI * 23.4 * 160 / 10000 * 1.01);
    const Excitation e(rc.exc);
    EXPECT_EQ(e.inst_freq_hz(3.99), 20);
    EXPECT_EQ(e.inst_freq_hz(4.0), 22.5);
    EXPECT_EQ(e.inst_freq_hz(11), 23.4);
}

TEST(Excitation, StepsAsFrequenciesWithADwellTime) {
    const RigConfig rc = config("ref-op", {"excitation.kind=steps", "excitation.steps=20,22.5,23.4",
                                           "excitation.dwell_s=4", "excitation.duration_s=12"});
    ASSERT_EQ(rc.exc.steps.size(), 3u);
    EXPECT_EQ(rc.exc.steps[2].t_s, 8.0);
    EXPECT_EQ(rc.exc.steps[2].f_hz, 23.4);
    EXPECT_EQ(error_of({"excitation.kind=steps", "excitation.steps=0:20", "excitation.dwell_s=4"}),
              "excitation.steps=0:20: step '0:20' is not FREQ_HZ (excitation.dwell_s=4 gives the times; 0 = "
              "TIME_S:FREQ_HZ)");
}

TEST(Excitation, StepsBadListsNameTheKey) {
    EXPECT_EQ(error_of({"excitation.kind=steps"}),
              "excitation.steps: empty; kind steps needs TIME_S:FREQ_HZ,... (e.g. 0:22,60:23.1)");
    EXPECT_EQ(error_of({"excitation.kind=steps", "excitation.steps=0:20,5"}),
              "excitation.steps=0:20,5: step '5' is not TIME_S:FREQ_HZ (e.g. 0:22,60:23.1)");
    EXPECT_EQ(error_of({"excitation.kind=steps", "excitation.steps=0:20,5:21,5:22"}),
              "excitation.steps=0:20,5:21,5:22: times must increase strictly (5 then 5)");
    EXPECT_EQ(error_of({"excitation.kind=steps", "excitation.steps=0:20,300:21"}),
              "excitation.steps=0:20,300:21: step at 300 s is not inside the run (excitation.duration_s=200)");
    EXPECT_EQ(error_of({"excitation.kind=steps", "excitation.steps=0:-3"}),
              "excitation.steps=0:-3: frequency -3 out of range (0, 10000]");
}

TEST(Excitation, RandomForceHasItsRmsAndBand) {
    RigConfig rc = config("ref-op", {"excitation.kind=random", "excitation.band_lo_hz=15", "excitation.band_hi_hz=30",
                                     "excitation.rms_n=80", "excitation.duration_s=60"});
    ASSERT_TRUE(rc.exc.table);
    // the table over the run: exactly the RMS asked for
    double ss = 0;
    size_t n = 0;
    for (double t = 0; t <= 60; t += 1e-3, ++n) ss += std::pow(table_force_N(*rc.exc.table, t), 2);
    EXPECT_NEAR(std::sqrt(ss / n), 80.0, 0.4);
    RunResult r = run(rc);
    EXPECT_NEAR(rms(r, 1, 2, 60), 80.0, 80.0 * 0.03); // after the 1 s ramp
    // band: a 10 Hz and a 40 Hz probe see nearly nothing, 22 Hz does
    const double in = fit_amplitude(r, 1, 22.0, 2, 60), lo = fit_amplitude(r, 1, 10.0, 2, 60),
                 hi = fit_amplitude(r, 1, 40.0, 2, 60);
    EXPECT_LT(lo, 0.1 * in);
    EXPECT_LT(hi, 0.1 * in);
    // seeded: the same seed draws the same force, another a different one (drawn again, not
    // the kept table: forget_random_tables)
    forget_random_tables();
    const RigConfig same = config("ref-op", {"excitation.kind=random", "excitation.band_lo_hz=15",
                                             "excitation.band_hi_hz=30", "excitation.rms_n=80",
                                             "excitation.duration_s=60"});
    const RigConfig other = config("ref-op", {"excitation.kind=random", "excitation.band_lo_hz=15",
                                              "excitation.band_hi_hz=30", "excitation.rms_n=80",
                                              "excitation.duration_s=60", "excitation.seed=2"});
    ASSERT_NE(same.exc.table.get(), rc.exc.table.get());
    EXPECT_EQ(same.exc.table->f_N, rc.exc.table->f_N);
    EXPECT_EQ(table_force_N(*same.exc.table, 7.3), table_force_N(*rc.exc.table, 7.3));
    EXPECT_NE(table_force_N(*other.exc.table, 7.3), table_force_N(*rc.exc.table, 7.3));
}

TEST(Excitation, RandomForceTableIsKeptForTheSameKeys) {
    // rig-emu serve runs one scenario's force for every model: drawn once, the same table
    const std::vector<std::string> keys = {"excitation.kind=random", "excitation.band_lo_hz=15",
                                           "excitation.band_hi_hz=30", "excitation.rms_n=80",
                                           "excitation.duration_s=20", "excitation.seed=5"};
    const RigConfig a = config("ref-op", keys), b = config("fw-davbg", keys);
    EXPECT_EQ(a.exc.table.get(), b.exc.table.get());
    // any key of the draw changed: another table
    for (const char *k : {"excitation.band_lo_hz=16", "excitation.band_hi_hz=31", "excitation.rms_n=81",
                          "excitation.duration_s=21", "excitation.seed=6"}) {
        std::vector<std::string> changed = keys;
        changed.push_back(k); // the later setting of a key wins
        const RigConfig c = config("ref-op", changed);
        EXPECT_NE(c.exc.table.get(), a.exc.table.get()) << k;
        EXPECT_NE(c.exc.table->f_N, a.exc.table->f_N) << k;
    }
}

TEST(Excitation, RandomBadBandNamesTheKey) {
    EXPECT_EQ(error_of({"excitation.kind=random", "excitation.band_lo_hz=40"}),
              "excitation.band_hi_hz=35: must exceed excitation.band_lo_hz=40");
    EXPECT_EQ(error_of({"excitation.kind=random", "excitation.band_hi_hz=2000"}),
              "excitation.band_hi_hz=2000: out of range (band_lo_hz, 500] for sim.rate_hz=10000");
}

TEST(Excitation, FileForceIsReproduced) {
    // force at 100 Hz; the trace at 2 kHz hits every sample exactly
    std::string csv = "# force, N\nforce_N\n";
    std::vector<double> fs;
    for (int i = 0; i < 300; ++i) fs.push_back(50.0 * std::sin(0.37 * i) + (i % 7) - 3.0);
    for (double f : fs) csv += std::to_string(f) + "\n";
    const std::string path = write_text_file("force.csv", csv);
    RigConfig rc = config("ref-op", {"excitation.kind=file", "excitation.file=" + path, "excitation.file_rate_hz=100",
                                     "excitation.duration_s=3.5"});
    RunResult r = run(rc);
    for (size_t i = 0; i < r.rows; ++i) {
        const double t = col(r, i, 0);
        const long k = std::lround(t * 100);
        if (std::fabs(t * 100 - k) < 1e-9 && k < 300) {
            EXPECT_NEAR(col(r, i, 1), std::stod(std::to_string(fs[k])), 1e-9);
        }
        if (t > 2.991) {
            EXPECT_EQ(col(r, i, 1), 0.0); // silent after the file
        }
    }
    // the same series with a time column starting at 0.5 s
    std::string tcsv;
    for (int i = 0; i < 300; ++i) tcsv += std::to_string(0.5 + 0.01 * i) + "," + std::to_string(fs[i]) + "\n";
    RigConfig rt = config("ref-op", {"excitation.kind=file", "excitation.file=" + write_text_file("tforce.csv", tcsv)});
    EXPECT_NEAR(rt.exc.table->rate_hz, 100.0, 1e-9);
    EXPECT_DOUBLE_EQ(rt.exc.table->t0_s, 0.5);
    EXPECT_NEAR(table_force_N(*rt.exc.table, 0.5 + 0.01 * 17), std::stod(std::to_string(fs[17])), 1e-9);
    EXPECT_EQ(table_force_N(*rt.exc.table, 0.4), 0.0);
}

TEST(Excitation, BadFilesNameTheKeyAndTheProblem) {
    const std::string dir = testing::TempDir();
    EXPECT_EQ(error_of({"excitation.kind=file", "excitation.file=" + dir + "none.csv"}),
              "excitation.file=" + dir + "none.csv: cannot read: No such file or directory");
    const std::string bad = write_text_file("bad.csv", "1\n2\nx3\n");
    EXPECT_EQ(error_of({"excitation.kind=file", "excitation.file=" + bad, "excitation.file_rate_hz=100"}),
              "excitation.file=" + bad + ": line 3: 'x3' is not numbers");
    const std::string one = write_text_file("one.csv", "1\n2\n3\n");
    EXPECT_EQ(error_of({"excitation.kind=file", "excitation.file=" + one}),
              "excitation.file=" + one +
                  ": one column and excitation.file_rate_hz=0: give the sample rate (excitation.file_rate_hz) or a "
                  "time column first");
    const std::string two = write_text_file("two.csv", "0,1\n0.1,2\n0.25,3\n");
    EXPECT_EQ(error_of({"excitation.kind=file", "excitation.file=" + two}),
              "excitation.file=" + two +
                  ": time column not uniform at sample 1 (t = 0.1 s, expected 0.125 s for a step of 0.125 s)");
    EXPECT_EQ(error_of({"excitation.kind=file", "excitation.file=" + two, "excitation.file_rate_hz=10"}),
              "excitation.file=" + two +
                  ": 2 columns (time, force) but excitation.file_rate_hz=10: give one force column, or "
                  "excitation.file_rate_hz=0 to use the time column");
    const std::string npy = write_text_file("bad.npy", "not numpy");
    EXPECT_EQ(error_of({"excitation.kind=file", "excitation.file=" + npy}), "excitation.file=" + npy + ": not a .npy file");
}

TEST(Excitation, UnbalanceForceIsMeOmegaSquaredOnItsSpeedProfile) {
    // run-up 11 -> 35 Hz over 20 s: the envelope m e (2 pi f(t))^2 and the chirp's phase
    const double me = 0.0077;
    const RigConfig up = config("ref-op", {"excitation.kind=unbalance", "excitation.duration_s=20",
                                           "excitation.me_kgm=0.0077", "excitation.ramp_s=0"});
    const Excitation e(up.exc);
    for (double t : {0.5, 7.3, 13.0, 19.9}) {
        const double f = 11.0 + 24.0 * t / 20.0, w = 2 * M_PI * f;
        EXPECT_NEAR(e.inst_freq_hz(t), f, 1e-12);
        EXPECT_NEAR(e.force_N(t), me * w * w * std::sin(2 * M_PI * (11.0 * t + 0.5 * 1.2 * t * t)), 1e-9);
    }
    // spin-down with the same keys: 35 -> 11 Hz, so the force falls from 372 N to 37 N
    const RigConfig down = config("ref-op", {"excitation.kind=unbalance", "excitation.speed_profile=down",
                                             "excitation.duration_s=20", "excitation.ramp_s=0"});
    EXPECT_DOUBLE_EQ(down.exc.f_start_hz, 35);
    EXPECT_DOUBLE_EQ(down.exc.f_stop_hz, 11);
    const Excitation ed(down.exc);
    EXPECT_NEAR(ed.inst_freq_hz(5), 29, 1e-12);
    // steady speed: amplitude m e (2 pi 23)^2 = 160.8 N in the written force
    RigConfig st = config("ref-op", {"excitation.kind=unbalance", "excitation.speed_profile=steady",
                                     "excitation.duration_s=4", "sim.analysis_rate_hz=10000"});
    RunResult r = run(st);
    const double w23 = 2 * M_PI * 23;
    EXPECT_NEAR(fit_amplitude(r, 1, 23, 1.5, 4), me * w23 * w23, 1e-3 * me * w23 * w23);
    // dwell steps: each dwell's amplitude follows its own speed squared
    RigConfig sp = config("ref-op", {"excitation.kind=unbalance", "excitation.speed_profile=steps",
                                     "excitation.steps=15,30", "excitation.dwell_s=3", "excitation.duration_s=6",
                                     "sim.analysis_rate_hz=10000"});
    RunResult rs = run(sp);
    const double a15 = fit_amplitude(rs, 1, 15, 1.5, 3), a30 = fit_amplitude(rs, 1, 30, 4, 6);
    EXPECT_NEAR(a15, me * std::pow(2 * M_PI * 15, 2), 1e-3 * a15);
    EXPECT_NEAR(a30 / a15, 4.0, 4e-3);
    EXPECT_NEAR(crossings_per_s(rs, 3, 6), 30, 0.34);
    // the speed ramp follows the structure's detuning as the chirp does
    const RigConfig det = config("ref-op", {"excitation.kind=unbalance", "primary.detune=-0.08"});
    EXPECT_NEAR(det.exc.f_start_hz, 11 * 0.92, 1e-12);
}

TEST(Excitation, UnbalanceBadValuesNameTheKey) {
    EXPECT_EQ(error_of({"excitation.kind=unbalance", "excitation.f_stop=11"}),
              "excitation.f_stop=11: equals excitation.f_start (a speed ramp needs two speeds; a constant speed is "
              "excitation.speed_profile=steady)");
    EXPECT_EQ(error_of({"excitation.kind=unbalance", "excitation.me_kgm=0"}),
              "excitation.me_kgm=0: out of range (0, 100] for kind unbalance");
    EXPECT_EQ(error_of({"excitation.me_kgm=101"}), "--set excitation.me_kgm=101: out of range [0, 100]");
    EXPECT_EQ(error_of({"excitation.speed_profile=sideways"}),
              "--set excitation.speed_profile=sideways: 'sideways' is not one of up|down|steady|steps");
    EXPECT_EQ(error_of({"excitation.kind=unbalance", "excitation.speed_profile=steps"}),
              "excitation.steps: empty; kind steps needs TIME_S:FREQ_HZ,... (e.g. 0:22,60:23.1)");
}

TEST(Excitation, TwoToneIsTheSumOfBothSines) {
    const RigConfig rc = config("ref-op", {"excitation.kind=sine", "excitation.freq_hz=21", "excitation.freq2_hz=25",
                                           "excitation.amplitude2_n=60", "excitation.ramp_s=0"});
    const Excitation e(rc.exc);
    ExcitationGrid grid(rc.exc, 1e-4);
    for (int j = 0; j < 50000; ++j) {
        const double t = j * 1e-4, f = grid.next();
        if (j % 997 == 0) {
            EXPECT_NEAR(f, 160 * std::sin(2 * M_PI * 21 * t) + 60 * std::sin(2 * M_PI * 25 * t), 1e-9) << t;
        }
    }
}

// ExcitationGrid::fill (the vector lanes read the grid in blocks) gives next()'s values bit
// for bit: a chirp with its ramp, blocks that straddle the re-anchoring every 4096 points,
// a sine, and a kind without the phasor (random: fill calls next()).
TEST(Excitation, GridFillIsNextBitForBit) {
    const std::vector<std::vector<std::string>> kinds = {
        {"excitation.ramp_s=2"}, {"excitation.kind=sine", "excitation.freq_hz=21", "excitation.ramp_s=0.5"},
        {"excitation.kind=random", "excitation.duration_s=5"}};
    for (const auto &sets : kinds) {
        const RigConfig rc = config("ref-op", sets);
        ExcitationGrid one(rc.exc, 1.0 / 20000), blocks(rc.exc, 1.0 / 20000);
        std::vector<double> v(1000);
        size_t mismatches = 0, n = 0;
        for (const size_t len : {1u, 255u, 256u, 4095u, 1000u, 3u, 4097u, 1000u, 1000u, 1000u}) {
            for (size_t done = 0; done < 20000; done += len) {
                v.resize(len);
                blocks.fill(v.data(), len);
                for (size_t i = 0; i < len; ++i, ++n) {
                    const double a = one.next();
                    mismatches += std::memcmp(&a, &v[i], sizeof a) != 0;
                }
            }
        }
        EXPECT_EQ(mismatches, 0u) << sets[0] << " (" << n << " points)";
        EXPECT_EQ(one.index(), blocks.index());
    }
}
