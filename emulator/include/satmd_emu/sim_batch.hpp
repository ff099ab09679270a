// satmd emulator: several runs in one pass, lane by lane (src/sim_batch_impl.hpp).
//
// simulate_batch(rcs) returns one RunResult per configuration, in order, each bit-identical
// to simulate(rc) (trace, counters; wall_s and cpu_s are the shared loop's time divided
// among its runs). Runs of the same shape (batch_shape_equal) are integrated kLanes (4) at
// a time in vector registers (AVX2 where the CPU has it, else SSE2); a shape alone, and
// with SATMD_EMU_LANES=off every run, goes through simulate(). A run that fails (state not
// finite) has its reason in RunResult::failure instead of throwing.
#ifndef SATMD_EMU_SIM_BATCH_HPP
#define SATMD_EMU_SIM_BATCH_HPP

#include <functional>
#include <string>
#include <vector>

#include "satmd_emu/config.hpp"
#include "satmd_emu/sim.hpp"

namespace satmd::emu {

// Same damper type, control mode, step, number of steps, analysis and sample periods and
// command delay: the runs can share one pass.
bool batch_shape_equal(const RigConfig &a, const RigConfig &b);

// how (optional): per run "avx2" / "sse2" (in lanes) or "scalar" (alone)
std::vector<RunResult> simulate_batch(const std::vector<RigConfig> &rcs, std::vector<std::string> *how = nullptr);

// The same runs, each handed to done(index, result, how) as soon as its group of lanes has
// finished (in the order of the groups, not of rcs), so a caller can answer a run and
// recycle its trace before the next group starts: a batch then holds one group's traces,
// not every run's.
using BatchDone = std::function<void(size_t, RunResult &&, const std::string &)>;
void simulate_batch(const std::vector<RigConfig> &rcs, const BatchDone &done);

// Storage for traces: a run's trace vector handed back after its answer is reused by the
// next batch (the same capacity, no fresh pages: each 200 s run's 26 MB trace otherwise
// costs ~6000 page faults). At most a few are kept.
void recycle_trace(std::vector<double> &&trace);
std::vector<double> reuse_trace();
// n doubles for a trace: a recycled one of that size, else fresh storage (in huge pages
// where the kernel gives them: sim_batch.cpp)
std::vector<double> trace_storage(size_t n);
// n zeroed doubles in fresh storage, in huge pages where the kernel gives them (a trace, the
// lanes' whole force grid)
std::vector<double> huge_storage(size_t n);

// "avx2", "sse2" or "off" (SATMD_EMU_LANES, else what the CPU has)
std::string batch_lanes_kind();

} // namespace satmd::emu

#endif
