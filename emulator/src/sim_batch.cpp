// satmd emulator: simulate_batch (sim_batch.hpp): grouping by shape, the choice of lanes.
#define SATMD_BATCH_NS base
#include "sim_batch_impl.hpp"

#include <cstdint>
#include <cstdlib>
#include <cstring>

#include <sys/mman.h>

#include "satmd_emu/sim_batch.hpp"

namespace satmd::emu {

namespace avx2 {
std::vector<RunResult> run_batch(const std::vector<const RigConfig *> &rcs);
}

namespace {
std::vector<std::vector<double>> &trace_pool() {
    static thread_local std::vector<std::vector<double>> pool;
    return pool;
}
} // namespace

void recycle_trace(std::vector<double> &&trace) {
    auto &pool = trace_pool();
    if (pool.size() < 8 && trace.capacity() > 0) pool.push_back(std::move(trace));
}

std::vector<double> reuse_trace() {
    auto &pool = trace_pool();
    if (pool.empty()) return {};
    std::vector<double> v = std::move(pool.back());
    pool.pop_back();
    return v;
}

std::vector<double> trace_storage(size_t n) {
    std::vector<double> v = reuse_trace();
    if (v.size() == n) return v; // rows are written before they are read: not cleared
    if (v.capacity() >= n) {
        v.assign(n, 0.0);
        return v;
    }
    return huge_storage(n);
}

std::vector<double> huge_storage(size_t n) {
    std::vector<double> v;
    v.reserve(n);
    // a fresh trace (26 MB for a 200 s run) in transparent huge pages where the kernel
    // gives them on request (THP "madvise"): its first writes take ~13 page faults, not
    // ~6000 (a fresh `rig-emu serve`'s first batch spent ~17 % of its CPU in the kernel).
    // Only the 2 MB-aligned interior of the block; a kernel without THP ignores it.
    constexpr uintptr_t kHuge = uintptr_t{2} << 20;
    const uintptr_t a = (reinterpret_cast<uintptr_t>(v.data()) + kHuge - 1) & ~(kHuge - 1);
    const uintptr_t e = (reinterpret_cast<uintptr_t>(v.data() + n)) & ~(kHuge - 1);
#ifdef MADV_HUGEPAGE
    if (n && e > a) (void)madvise(reinterpret_cast<void *>(a), e - a, MADV_HUGEPAGE);
#endif
    v.assign(n, 0.0);
    return v;
}

bool batch_shape_equal(const RigConfig &a, const RigConfig &b) {
    return a.damper.type == b.damper.type && a.ctl.mode == b.ctl.mode && a.sim_rate_hz == b.sim_rate_hz &&
           std::llround(a.exc.duration_s * a.sim_rate_hz) == std::llround(b.exc.duration_s * b.sim_rate_hz) &&
           a.steps_per_analysis == b.steps_per_analysis && a.steps_per_sample == b.steps_per_sample &&
           a.ctl.delay_samples == b.ctl.delay_samples &&
           (a.ctl.mode != ControlMode::Sampled || a.ctl.rate_hz == b.ctl.rate_hz);
}

std::string batch_lanes_kind() {
    const char *e = std::getenv("SATMD_EMU_LANES");
    if (e && (!std::strcmp(e, "off") || !std::strcmp(e, "sse2") || !std::strcmp(e, "avx2"))) {
        if (!std::strcmp(e, "avx2") && !__builtin_cpu_supports("avx2")) return "sse2";
        return e;
    }
    return __builtin_cpu_supports("avx2") ? "avx2" : "sse2";
}

std::vector<RunResult> simulate_batch(const std::vector<RigConfig> &rcs, std::vector<std::string> *how) {
    std::vector<RunResult> out(rcs.size());
    if (how) how->assign(rcs.size(), "scalar");
    simulate_batch(rcs, [&](size_t i, RunResult &&r, const std::string &kind) {
        out[i] = std::move(r);
        if (how) (*how)[i] = kind;
    });
    return out;
}

void simulate_batch(const std::vector<RigConfig> &rcs, const BatchDone &done_fn) {
    const std::string kind = batch_lanes_kind();
    std::vector<bool> done(rcs.size(), false);
    for (size_t i = 0; i < rcs.size(); ++i) {
        if (done[i]) continue;
        // up to kLanes runs of i's shape, from i on
        std::vector<size_t> group = {i};
        for (size_t j = i + 1; j < rcs.size() && group.size() < static_cast<size_t>(base::kLanes); ++j)
            if (!done[j] && batch_shape_equal(rcs[i], rcs[j])) group.push_back(j);
        for (size_t g : group) done[g] = true;
        // a damper without a lane form (RunLanes::deriv knows LuGre, Ideal and none; the MR
        // damper's Bouc-Wen state is not there) runs on the scalar path, each run alone
        const DamperType dt = rcs[i].damper.type;
        const bool lane_form = dt == DamperType::None || dt == DamperType::LuGre || dt == DamperType::Ideal;
        if (group.size() == 1 || kind == "off" || !lane_form) {
            for (size_t g : group) {
                RunResult r;
                try {
                    auto link = make_link("inproc", rcs[g]);
                    r = simulate(rcs[g], *link, true);
                } catch (const std::runtime_error &e) {
                    r = RunResult{};
                    r.failure = e.what();
                }
                done_fn(g, std::move(r), "scalar");
            }
            continue;
        }
        std::vector<const RigConfig *> ptrs;
        for (size_t g : group) ptrs.push_back(&rcs[g]);
        std::vector<RunResult> res = kind == "avx2" ? avx2::run_batch(ptrs) : base::simulate_lanes(ptrs);
        for (size_t k = 0; k < group.size(); ++k) done_fn(group[k], std::move(res[k]), kind);
    }
}

} // namespace satmd::emu
