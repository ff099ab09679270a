// satmd emulator: several runs side by side in one pass (simulate_batch, sim_batch.hpp).
//
// Included by sim_batch.cpp (baseline x86-64: 2 doubles per SSE2 register) and by
// sim_batch_avx2.cpp (-mavx2: 4 per register), each inside its own namespace
// SATMD_BATCH_NS; sim_batch.cpp picks one at run time.
//
// The lanes are kLanes runs of the same shape (damper type, control mode, step, number of
// steps, analysis and sample periods, command delay: batch_shape_equal). The integrator's
// state and constants are held lane by lane in arrays (structure of arrays) and every
// step of Stepper<D> (physics.hpp) is written out (sim_batch_step.hpp) as one loop over the lanes that the
// compiler turns into vector instructions: the same operations on the same operands in
// the same order as the scalar Stepper, with -ffp-contract=off (no fused multiply-add),
// so each lane's trace is bit-identical to the scalar run's (tests/python/test_batch.py).
// Eigen's 4-term dot product of Stepper::deriv is the pairwise (a0 b0 + a1 b1) +
// (a2 b2 + a3 b3), written so here. The sensors' filters (LaneFilters), their ADC
// conversion (LaneAdc) and the rows (store_rows) are lane operations too; what stays lane
// after lane with the scalar objects themselves is std::exp where exp4 is not used, the
// command's lookup, the sensors' noise and drift draws and frame (SensorModel::draws,
// frame), the firmware core and the excitation grid (one grid for lanes that share it). A lane that diverges is marked failed (its error text is the scalar
// run's) and the others go on. A damper type without a lane form here would run on the
// scalar path (simulate_batch falls back per run for any shape it does not take).
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <immintrin.h>

#include "satmd_emu/config.hpp"
#include "satmd_emu/excitation.hpp"
#include "satmd_emu/link.hpp"
#include "satmd_emu/physics.hpp"
#include "satmd_emu/rig_loop.hpp"
#include "satmd_emu/sensors.hpp"
#include "satmd_emu/sim.hpp"
#include "satmd_emu/sim_batch.hpp"

#include "sim_batch_step.hpp"

namespace satmd::emu::SATMD_BATCH_NS {

// The sensors' filters (SensorModel::update) of every lane, channel by channel: table,
// auxiliary, armature accelerometers; the high-pass only where the lane has it.
struct LaneFilters {
    V hb0, hb1, hb2, ha1, ha2, lb0, lb1, lb2, la1, la2;
    VM hp_on{};
    bool any_hp = false;
    V hs1[3]{}, hs2[3]{}, ls1[3]{}, ls2[3]{}, out[3]{};

    void setup(int l, const SensorModel &m) {
        const Biquad &hq = m.highpass(), &lp = m.lowpass();
        hb0[l] = hq.b0, hb1[l] = hq.b1, hb2[l] = hq.b2, ha1[l] = hq.a1, ha2[l] = hq.a2;
        lb0[l] = lp.b0, lb1[l] = lp.b1, lb2[l] = lp.b2, la1[l] = lp.a1, la2[l] = lp.a2;
        hp_on[l] = m.highpass_on() ? -1 : 0;
        any_hp = any_hp || m.highpass_on();
    }
    [[gnu::always_inline]] inline void update(V in0, V in1, V in2) {
        if (any_hp)
            run<true>(in0, in1, in2);
        else
            run<false>(in0, in1, in2);
    }
    template <bool HP>
    [[gnu::always_inline]] inline void run(V in0, V in1, V in2) {
        const V in[3] = {in0, in1, in2};
        for (int c = 0; c < 3; ++c) {
            V x = in[c];
            if constexpr (HP) {
                const V yh = hb0 * x + hs1[c];
                hs1[c] = hb1 * x - ha1 * yh + hs2[c];
                hs2[c] = hb2 * x - ha2 * yh;
                x = sel(hp_on, yh, x);
            }
            const V yl = lb0 * x + ls1[c];
            ls1[c] = lb1 * x - la1 * yl + ls2[c];
            ls2[c] = lb2 * x - la2 * yl;
            out[c] = yl;
        }
    }
};

// AdcChannel::convert of every lane: the same operations (a step of 0 passes the input
// through); clipped gets -1 added where a lane is clipped. round_half_away's trunc is
// vroundpd's (its zero's sign can differ from the integer round trip's, which copysign
// then overwrites: the same result).
struct LaneAdc {
    V step{}, lo{}, hi{};
    VM quant{};
    void setup(int l, const AdcChannel &a) {
        step[l] = a.step, lo[l] = -a.range, hi[l] = a.range - a.step;
        quant[l] = a.step > 0 ? -1 : 0;
    }
    [[gnu::always_inline]] inline V convert(V x, VM &clipped) const {
        const V y = x / step;
        V t;
#if defined(__AVX__)
        if constexpr (kLanes == 4) {
            __m256d yy;
            std::memcpy(&yy, &y, sizeof yy);
            const __m256d tt = _mm256_round_pd(yy, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
            std::memcpy(&t, &tt, sizeof t);
        } else
#endif
            for (int l = 0; l < kLanes; ++l) t[l] = static_cast<double>(static_cast<int64_t>(y[l]));
        const VM sign = VM{} + static_cast<long long>(0x8000000000000000ULL);
        const VM big = ~((V)((VM)y & ~sign) < splat(0x1p52)); // large, inf, NaN: std::round
        const V d = y - t;
        t = sel(d >= splat(0.5), t + splat(1.0), sel(d <= splat(-0.5), t - splat(1.0), t));
        V r = (V)(((VM)t & ~sign) | ((VM)y & sign)); // copysign(t, y)
        if (__builtin_expect(any(big & quant), 0))
            for (int l = 0; l < kLanes; ++l)
                if (big[l]) r[l] = std::round(y[l]);
        V v = r * step;
        const VM below = v < lo, above = ~below & (v > hi);
        v = sel(below, lo, sel(above, hi, v));
        clipped += (below | above) & quant;
        return sel(quant, v, x);
    }
};

// Two excitations give the same grid: the sinusoidal kinds with the same numbers (a
// sine's second tone included: two sines that differ only there are different forces)
inline bool same_grid(const ExcitationConfig &a, const ExcitationConfig &b) {
    if (a.kind != b.kind || (a.kind != ExcitationKind::Chirp && a.kind != ExcitationKind::Sine)) return false;
    return a.f_start_hz == b.f_start_hz && a.f_stop_hz == b.f_stop_hz && a.duration_s == b.duration_s &&
           a.amplitude_N == b.amplitude_N && a.ramp_s == b.ramp_s && a.freq_hz == b.freq_hz &&
           a.amplitude2_N == b.amplitude2_N && a.freq2_hz == b.freq2_hz;
}

// A lane's excitation grid read ahead in blocks (ExcitationGrid::fill: the same values as
// next() one at a time; values read ahead past a lane's end are never used)
struct GridAhead {
    static constexpr int kBlock = 256;
    ExcitationGrid *g = nullptr;
    int pos = kBlock;
    alignas(32) double v[kBlock];
    double next() {
        if (pos == kBlock) {
            g->fill(v, kBlock);
            pos = 0;
        }
        return v[pos++];
    }
    // the next two (one test for the pair where both are in the block)
    [[gnu::always_inline]] inline void next2(double &a, double &b) {
        if (__builtin_expect(pos + 2 <= kBlock, 1)) {
            a = v[pos];
            b = v[pos + 1];
            pos += 2;
        } else {
            a = next();
            b = next();
        }
    }
};

// The whole force grid of a run (its n = 1 + 2 steps points), kept for the next batch of
// the same excitation and step: a worker's batches of a sweep grid or a Monte Carlo share
// one chirp, computed once (ExcitationGrid::fill: the same values as next() one at a time).
// 32 MB for a 200 s run at 10 kHz, one per worker thread.
inline const double *whole_grid(const ExcitationConfig &exc, double dt, size_t n) {
    struct Kept {
        ExcitationConfig exc;
        double dt = 0;
        std::vector<double> v;
    };
    static thread_local Kept kept;
    if (kept.v.size() != n || kept.dt != dt || !same_grid(kept.exc, exc)) {
        if (kept.v.size() != n) kept.v = huge_storage(n); // else overwritten by fill
        ExcitationGrid g(exc, dt);
        g.fill(kept.v.data(), n);
        kept.exc = exc;
        kept.dt = dt;
    }
    return kept.v.data();
}

// One lane's scalar parts: its sensors, excitation, controller link, counters, result.
struct LaneRun {
    const RigConfig *rc;
    RunResult res;
    std::unique_ptr<ControllerLink> link;
    std::unique_ptr<ExcitationGrid> grid;
    GridAhead ahead;
    std::unique_ptr<SensorModel> sensors;
    std::vector<double> pending;
    double *row = nullptr;
    double power_sum = 0.0;
    uint64_t on_steps = 0;
    double mid_V = 0, arm_kg = 1;
    bool failed = false;
    uint64_t steps_done = 0;
};

// row[l][0..3] = a[l], b[l], c[l], d[l] for every lane: a 4 x 4 transpose for 4 lanes
[[gnu::always_inline]] inline void store_rows(double *const row[kLanes], V a, V b, V c, V d) {
    if constexpr (kLanes == 4) {
        const V t0 = __builtin_shufflevector(a, b, 0, 4, 2, 6), t1 = __builtin_shufflevector(a, b, 1, 5, 3, 7);
        const V t2 = __builtin_shufflevector(c, d, 0, 4, 2, 6), t3 = __builtin_shufflevector(c, d, 1, 5, 3, 7);
        const V r0 = __builtin_shufflevector(t0, t2, 0, 1, 4, 5), r1 = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
        const V r2 = __builtin_shufflevector(t0, t2, 2, 3, 6, 7), r3 = __builtin_shufflevector(t1, t3, 2, 3, 6, 7);
        std::memcpy(row[0], &r0, sizeof r0);
        std::memcpy(row[1], &r1, sizeof r1);
        std::memcpy(row[2], &r2, sizeof r2);
        std::memcpy(row[3], &r3, sizeof r3);
    } else {
        for (int l = 0; l < kLanes; ++l) row[l][0] = a[l], row[l][1] = b[l], row[l][2] = c[l], row[l][3] = d[l];
    }
}

template <DamperType D>
void run_lanes(const std::vector<const RigConfig *> &rcs, std::vector<RunResult> &out,
               const std::vector<bool> &real) {
    using Clock = std::chrono::steady_clock;
    const RigConfig &r0 = *rcs[0];
    LaneStepper<D> st(rcs);
    const double h = st.h;
    const uint64_t n_steps = static_cast<uint64_t>(std::llround(r0.exc.duration_s * r0.sim_rate_hz));
    const uint64_t spa = static_cast<uint64_t>(r0.steps_per_analysis);
    const uint64_t sps = static_cast<uint64_t>(r0.steps_per_sample);
    const bool sampled = r0.ctl.mode == ControlMode::Sampled;
    const int delay = r0.ctl.delay_samples;
    const double period_s = sampled ? 1.0 / r0.ctl.rate_hz : h;

    std::vector<LaneRun> ln(kLanes);
    V cmd{}, f0{}, fh{}, f1{};
    LaneFilters filt;
    LaneAdc adc[5]; // SensorModel::adc(c) of every lane
    // lanes whose excitation is lane 0's read lane 0's grid (the same numbers)
    bool own_grid[kLanes];
    int n_grids = 0;
    for (int l = 0; l < kLanes; ++l) {
        LaneRun &L = ln[l];
        L.rc = rcs[l];
        L.link = make_link("inproc", *L.rc);
        L.grid = std::make_unique<ExcitationGrid>(L.rc->exc, 0.5 * h);
        L.ahead.g = L.grid.get();
        L.sensors = std::make_unique<SensorModel>(L.rc->sensors, L.rc->sim_rate_hz, L.rc->seed);
        filt.setup(l, *L.sensors);
        for (int c = 0; c < 5; ++c) adc[c].setup(l, L.sensors->adc(c));
        own_grid[l] = l == 0 || !same_grid(rcs[0]->exc, L.rc->exc);
        n_grids += own_grid[l] ? 1 : 0;
        L.pending.assign(static_cast<size_t>(delay) + 1, L.rc->ctl.cmd_off_V);
        L.mid_V = 0.5 * (L.rc->ctl.cmd_on_V + L.rc->ctl.cmd_off_V);
        L.arm_kg = L.rc->sensors.armature_mass_kg;
        L.res.rows = static_cast<size_t>((n_steps + spa - 1) / spa);
        if (real[l]) {
            // a previous answer's storage (sim_batch.hpp); every row is written before it
            // is read (a failed lane's trace is not returned), so one of the same size is
            // not cleared first
            L.res.trace = trace_storage(L.res.rows * kTraceCols);
        }
        L.row = L.res.trace.data();
        cmd[l] = L.rc->ctl.cmd_off_V;
        f0[l] = own_grid[l] ? L.ahead.next() : f0[0];
    }
    // every lane drives the same force (same_grid): the kept whole grid, read in step
    const double *force = n_grids == 1 ? whole_grid(r0.exc, 0.5 * h, 1 + 2 * static_cast<size_t>(n_steps)) : nullptr;
    const double *force_at = force ? force + 1 : nullptr; // f0 (point 0) read above
    auto set_cmd = [&](int l, double v) {
        const bool changed = v != cmd[l];
        if (changed) ++ln[l].res.counters.cmd_changes;
        cmd[l] = v;
        return changed;
    };
    V arm_kg_l{};
    for (int l = 0; l < kLanes; ++l) arm_kg_l[l] = ln[l].arm_kg;
    auto sense = [&]() { filt.update(st.k1q1, st.k1q3, f0 / arm_kg_l); };
    V power_v{}, mid_v{};
    VM on_v{};
    for (int l = 0; l < kLanes; ++l) mid_v[l] = ln[l].mid_V;
    VM on_now = cmd > mid_v; // the applied command above the middle: an ON step

    const double cpu0 = thread_cpu_s();
    const auto t0 = Clock::now();
    uint64_t to_sample = 0, to_row = 0;
    int live = 0;
    for (int l = 0; l < kLanes; ++l) live += real[l] ? 1 : 0;
    bool plain = live == kLanes; // every lane real and none failed (rows by store_rows)
    for (uint64_t n = 0; n < n_steps; ++n) {
        // t_n where it is needed (n < 2^63: the signed conversion gives the same double)
        const auto tn = [&] { return static_cast<double>(static_cast<int64_t>(n)) * h; };
        if (!sampled) {
            const double t = tn();
            st.begin(cmd, f0);
            bool again = false;
            for (int l = 0; l < kLanes; ++l) {
                const RigState s = st.state(l);
                RigState mid = s;
                mid.q[0] += 0.5 * h * s.q[1];
                mid.q[1] += 0.5 * h * st.k1q1[l];
                mid.q[2] += 0.5 * h * s.q[3];
                mid.q[3] += 0.5 * h * st.k1q3[l];
                const SensorFrame f = ideal_frame(mid, st.k1q1[l], st.k1q3[l], f0[l], ln[l].arm_kg, t + 0.5 * h,
                                                  static_cast<int64_t>(n), period_s);
                double v = cmd[l];
                take_command(ln[l].res.counters, ln[l].link->exchange(f), f, v);
                if (v != cmd[l]) {
                    set_cmd(l, v);
                    again = true;
                }
            }
            if (again) st.begin(cmd, f0);
            on_now = cmd > mid_v;
        } else if (to_sample != 0) {
            --to_sample;
            st.template begin<false>(cmd, f0); // the command changes only at a sample instant
            sense();
        } else {
            const double t = tn();
            to_sample = sps - 1;
            const uint64_t k = n / sps;
            const size_t slots = static_cast<size_t>(delay) + 1;
            if (delay > 0)
                for (int l = 0; l < kLanes; ++l) set_cmd(l, ln[l].pending[k % slots]);
            st.begin(cmd, f0);
            sense();
            // SensorModel::sample of every lane: its draws lane by lane, the 5 channels'
            // inputs and ADC conversions side by side, its frame lane by lane
            SensorModel::SampleDraws dr[kLanes];
            for (int l = 0; l < kLanes; ++l) ln[l].sensors->draws(period_s, dr[l]);
            V off[3], nz[5];
            for (int l = 0; l < kLanes; ++l) {
                for (int c = 0; c < 3; ++c) off[c][l] = dr[l].off[c];
                for (int c = 0; c < 5; ++c) nz[c][l] = dr[l].noise[c];
            }
            const V in[5] = {filt.out[0] + off[0] + nz[0], filt.out[1] + off[1] + nz[1], filt.out[2] + off[2] + nz[2],
                             st.q0 + nz[3], st.q2 - st.q0 + nz[4]};
            V conv[5];
            VM clipped{};
            for (int c = 0; c < 5; ++c) conv[c] = adc[c].convert(in[c], clipped);
            bool again = false;
            for (int l = 0; l < kLanes; ++l) {
                LaneRun &L = ln[l];
                const double cv[5] = {conv[0][l], conv[1][l], conv[2][l], conv[3][l], conv[4][l]};
                const SensorFrame f = L.sensors->frame(st.state(l), t, static_cast<int64_t>(k), period_s, cv,
                                                       static_cast<uint64_t>(-clipped[l]));
                double v = delay > 0 ? L.pending[(k + static_cast<uint64_t>(delay) + slots - 1) % slots] : cmd[l];
                take_command(L.res.counters, L.link->exchange(f), f, v);
                if (delay > 0) {
                    L.pending[(k + static_cast<uint64_t>(delay)) % slots] = v;
                } else if (v != cmd[l]) {
                    set_cmd(l, v);
                    again = true;
                }
            }
            if (again) st.begin(cmd, f0);
            on_now = cmd > mid_v; // the command changes only here
        }
        // RigLoop::end_step for every lane (the scalar run's operations, lane by lane)
        power_v += st.fd0 * (st.q1 - st.q3);
        on_v -= on_now; // a true comparison is -1
        if (to_row == 0) {
            to_row = spa;
            const double t = tn();
            const V sum_v = ((st.q0 + st.q1) + (st.q2 + st.q3)) + st.z + st.y;
            // x - x is 0 exactly where x is finite (NaN for an infinity or a NaN)
            const bool all_finite = !any(~((sum_v - sum_v) == splat(0.0)));
            if (__builtin_expect(all_finite && plain, 1)) {
                // every lane real and none failed: the 4 rows at once (two 4 x 4 transposes)
                double *rp[kLanes];
                for (int l = 0; l < kLanes; ++l) rp[l] = ln[l].row;
                store_rows(rp, splat(t), f0, st.q0, st.q1);
                for (int l = 0; l < kLanes; ++l) rp[l] += 4;
                store_rows(rp, st.q2, st.q3, st.fd0, cmd);
                for (int l = 0; l < kLanes; ++l) {
                    ln[l].link->on_row(ln[l].row);
                    ln[l].row += kTraceCols;
                }
            } else for (int l = 0; l < kLanes; ++l) {
                LaneRun &L = ln[l];
                if (L.failed) continue;
                if (!all_finite && !std::isfinite(sum_v[l])) {
                    L.failed = true;
                    L.steps_done = n;
                    L.res.failure = "simulation diverged at t = " + std::to_string(t) +
                                    " s (state not finite); try a higher sim.rate_hz";
                    if (real[l]) --live;
                    plain = false;
                    continue;
                }
                const double r[kTraceCols] = {t, f0[l], st.q0[l], st.q1[l], st.q2[l], st.q3[l], st.fd0[l], cmd[l]};
                L.link->on_row(r);
                if (real[l]) {
                    for (int i = 0; i < kTraceCols; ++i) L.row[i] = r[i];
                    L.row += kTraceCols;
                }
            }
            if (live == 0) break; // every real lane failed
        }
        --to_row;
        if (force_at) {
            fh = splat(force_at[0]);
            f1 = splat(force_at[1]);
            force_at += 2;
        } else {
            for (int l = 0; l < kLanes; ++l)
                if (own_grid[l]) {
                    double a, b;
                    ln[l].ahead.next2(a, b);
                    fh[l] = a;
                    f1[l] = b;
                } else {
                    fh[l] = fh[0];
                    f1[l] = f1[0];
                }
        }
        st.finish(fh, f1);
        f0 = f1;
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const double cpu = thread_cpu_s() - cpu0;
    int n_real = 0;
    for (int l = 0; l < kLanes; ++l) n_real += real[l] ? 1 : 0;
    for (int l = 0; l < kLanes; ++l) {
        ln[l].power_sum = power_v[l];
        ln[l].on_steps = static_cast<uint64_t>(on_v[l]);
    }
    for (int l = 0; l < kLanes; ++l) {
        if (!real[l]) continue;
        LaneRun &L = ln[l];
        RunResult &res = L.res;
        // the batch's loop time, shared equally by its runs
        res.wall_s = wall / n_real;
        res.cpu_s = cpu / n_real;
        const uint64_t steps = L.failed ? L.steps_done : n_steps;
        res.sim_s = static_cast<double>(steps) * h;
        RunCounters &cnt = res.counters;
        cnt.steps = steps;
        cnt.adc_clipped = L.sensors->counters().clipped;
        cnt.accel_dead = L.sensors->counters().dead;  // as rig_loop.hpp's scalar run
        const double nn = static_cast<double>(steps);
        cnt.on_fraction = steps ? static_cast<double>(L.on_steps) / nn : 0.0;
        cnt.damper_power_W = steps ? L.power_sum / nn : 0.0;
        res.link_counters = L.link->counters();
        out.push_back(std::move(res));
    }
}

// kLanes runs (the last repeated to fill the lanes); `real` marks the ones to return
inline std::vector<RunResult> simulate_lanes(const std::vector<const RigConfig *> &rcs) {
    std::vector<const RigConfig *> lanes(rcs);
    std::vector<bool> real(kLanes, false);
    for (size_t i = 0; i < rcs.size(); ++i) real[i] = true;
    while (lanes.size() < static_cast<size_t>(kLanes)) lanes.push_back(rcs.back());
    std::vector<RunResult> out;
    with_damper(rcs[0]->damper.type, [&](auto d) { run_lanes<decltype(d)::value>(lanes, out, real); });
    return out;
}

#undef SATMD_LANES

} // namespace satmd::emu::SATMD_BATCH_NS
