// The worker's analysis of a sweep (sweep_indices.cpp): a non-finite sample in any column it
// reads, at the start, the middle or in the tail its 8-lane sums leave, is refused; a huge
// finite one is not; a changed force is analysed again (not the kept spectra).
#include <gtest/gtest.h>

#include <limits>

#include "helpers.hpp"
#include "satmd_emu/sweep_indices.hpp"

namespace satmd::emu::test {

TEST(SweepIndices, ANonFiniteSampleIsRefusedAFiniteOneIsNot) {
    const RigConfig rc = config("fw-davbg", {"excitation.duration_s=8.0025"});
    const RunResult good = run(rc);
    ASSERT_NE(good.rows % 8, 0u); // the sums' tail is there
    const SweepIndices ref = sweep_indices(good, rc);
    ASSERT_TRUE(ref.ok) << ref.why;
    const double inf = std::numeric_limits<double>::infinity();
    for (int c : {1, 2, 3, 4, 5, 6}) // force, x, x', xa, xa', damper force: what it reads
        for (double bad : {std::nan(""), inf, -inf})
            for (size_t row : {size_t{0}, good.rows / 2, good.rows - 1}) {
                RunResult r = good;
                r.trace[row * kTraceCols + c] = bad;
                const SweepIndices si = sweep_indices(r, rc);
                EXPECT_FALSE(si.ok) << c << " " << bad << " " << row;
                EXPECT_EQ(si.why, "a sample is not finite") << c << " " << bad << " " << row;
            }
    RunResult big = good;
    big.trace[(good.rows - 1) * kTraceCols + 2] = 1e300; // finite: x and x'' still analysed
    EXPECT_NE(sweep_indices(big, rc).why, "a sample is not finite");
    RunResult other = good; // another force: its own spectra, another H
    for (size_t i = 0; i < other.rows; ++i) other.trace[i * kTraceCols + 1] *= 2;
    const SweepIndices twice = sweep_indices(other, rc);
    ASSERT_TRUE(twice.ok);
    EXPECT_NEAR(twice.I1, ref.I1 / 2, 1e-9 * ref.I1);
    const SweepIndices again = sweep_indices(good, rc);
    EXPECT_EQ(again.I1, ref.I1);
    EXPECT_EQ(again.I2, ref.I2);
    EXPECT_EQ(again.x_rms_m, ref.x_rms_m);
    EXPECT_EQ(again.a_peak_mps2, ref.a_peak_mps2);
}

} // namespace satmd::emu::test
