// satmd emulator: the run loop.
#include "satmd_emu/sim.hpp"

#include <chrono>
#include <ctime>
#include <cmath>
#include <stdexcept>

#include "satmd_emu/physics.hpp"
#include "satmd_emu/sensors.hpp"

namespace satmd::emu {

namespace {

// CPU time of this thread: the loop's own cost, unaffected by other load.
double thread_cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

template <DamperType D>
RunResult run(const RigConfig &rc, ControllerLink &link, bool keep_trace) {
    RunResult res;
    Stepper<D> st(rc);
    const double h = st.h();
    const uint64_t n_steps = static_cast<uint64_t>(std::llround(rc.exc.duration_s * rc.sim_rate_hz));
    const uint64_t spa = static_cast<uint64_t>(rc.steps_per_analysis);
    const uint64_t sps = static_cast<uint64_t>(rc.steps_per_sample);
    const bool sampled = rc.ctl.mode == ControlMode::Sampled;
    const int delay = rc.ctl.delay_samples;
    const double mid_V = 0.5 * (rc.ctl.cmd_on_V + rc.ctl.cmd_off_V);
    const double arm_kg = rc.sensors.armature_mass_kg;

    if (keep_trace) {
        res.rows = static_cast<size_t>((n_steps + spa - 1) / spa);
        res.trace.assign(res.rows * kTraceCols, 0.0);
    }
    double *row = res.trace.data();

    ExcitationGrid grid(rc.exc, 0.5 * h);
    SensorModel sensors(rc.sensors, rc.sim_rate_hz, rc.seed);
    RigState s;
    double f0 = grid.next();
    double cmd_V = rc.ctl.cmd_off_V; // applied command
    // delay line of the sampled mode: slot k % (delay+1) holds the command
    // that takes effect at sample k
    std::vector<double> pending(static_cast<size_t>(delay) + 1, rc.ctl.cmd_off_V);
    StepInfo info{0.0, 0.0, 0.0};
    RunCounters &cnt = res.counters;
    uint64_t on_steps = 0;
    double power_sum = 0.0;
    const double period_s = sampled ? 1.0 / rc.ctl.rate_hz : h;

    auto take = [&](const Command &c, const SensorFrame &f, double &into) {
        ++cnt.frames;
        if (!c.valid) {
            ++cnt.commands_invalid;
            return;
        }
        if (c.seq != f.seq) ++cnt.seq_mismatch;
        into = c.cmd_V;
    };
    auto apply = [&](double v) {
        if (v != cmd_V) ++cnt.cmd_changes;
        cmd_V = v;
    };

    // countdowns instead of n % spa, n % sps (a 64-bit division per step)
    uint64_t to_row = 0, to_sample = 0;
    const double cpu_begin = thread_cpu_s();
    const auto t_begin = std::chrono::steady_clock::now();
    for (uint64_t n = 0; n < n_steps; ++n) {
        const double t = static_cast<double>(n) * h;
        if (!sampled) {
            // The thesis's controller switches in continuous time. Holding a
            // decision taken at t_n over [t_n, t_n + h] would delay every
            // switch by h/2 on average (a first-order error); the law
            // therefore sees the state predicted for the step's midpoint,
            // which makes the held decision centred (second order).
            info = st.begin(s, cmd_V, f0);
            RigState mid = s;
            mid.q[0] += 0.5 * h * s.q[1];
            mid.q[1] += 0.5 * h * info.xdd_mps2;
            mid.q[2] += 0.5 * h * s.q[3];
            mid.q[3] += 0.5 * h * info.xadd_mps2;
            const SensorFrame f = ideal_frame(mid, info.xdd_mps2, info.xadd_mps2, f0, arm_kg, t + 0.5 * h,
                                              static_cast<int64_t>(n), period_s);
            double v = cmd_V;
            take(link.exchange(f), f, v);
            if (v != cmd_V) {
                apply(v);
                info = st.begin(s, cmd_V, f0);
            }
        } else if (to_sample != 0) {
            --to_sample;
            info = st.begin(s, cmd_V, f0);
            sensors.update(info.xdd_mps2, info.xadd_mps2, f0 / arm_kg);
        } else {
            to_sample = sps - 1;
            const uint64_t k = n / sps;
            const size_t slots = pending.size();
            if (delay > 0) apply(pending[k % slots]);
            info = st.begin(s, cmd_V, f0);
            sensors.update(info.xdd_mps2, info.xadd_mps2, f0 / arm_kg);
            const SensorFrame f = sensors.sample(s, t, static_cast<int64_t>(k), period_s);
            // an invalid answer holds the controller's previous output (sample k-1)
            double v = delay > 0 ? pending[(k + static_cast<uint64_t>(delay) + slots - 1) % slots] : cmd_V;
            take(link.exchange(f), f, v);
            if (delay > 0) {
                pending[(k + static_cast<uint64_t>(delay)) % slots] = v;
            } else if (v != cmd_V) {
                apply(v);
                info = st.begin(s, cmd_V, f0); // the new command acts from t_k
            }
        }
        const double v_rel = s.q[1] - s.q[3];
        power_sum += info.damper_force_N * v_rel;
        on_steps += cmd_V > mid_V;
        if (to_row == 0) {
            to_row = spa;
            if (!std::isfinite(s.q.sum() + s.z_m + s.y_N))
                throw std::runtime_error("simulation diverged at t = " + std::to_string(t) +
                                         " s (state not finite); try a higher sim.rate_hz");
            {
                // every analysis row to the link too (LCM: rig_truth), issue 3
                const double r[kTraceCols] = {t, f0, s.q[0], s.q[1], s.q[2], s.q[3], info.damper_force_N, cmd_V};
                link.on_row(r);
            }
            if (keep_trace) {
                row[0] = t;
                row[1] = f0;
                row[2] = s.q[0];
                row[3] = s.q[1];
                row[4] = s.q[2];
                row[5] = s.q[3];
                row[6] = info.damper_force_N;
                row[7] = cmd_V;
                row += kTraceCols;
            }
        }
        --to_row;
        const double fh = grid.next();
        const double f1 = grid.next();
        st.finish(s, fh, f1);
        f0 = f1;
    }
    const auto t_end = std::chrono::steady_clock::now();
    res.wall_s = std::chrono::duration<double>(t_end - t_begin).count();
    res.cpu_s = thread_cpu_s() - cpu_begin;
    res.sim_s = static_cast<double>(n_steps) * h;
    cnt.steps = n_steps;
    cnt.adc_clipped = sensors.counters().clipped;
    cnt.on_fraction = n_steps ? static_cast<double>(on_steps) / static_cast<double>(n_steps) : 0.0;
    cnt.damper_power_W = n_steps ? power_sum / static_cast<double>(n_steps) : 0.0;
    res.link_counters = link.counters();
    return res;
}

} // namespace

RunResult simulate(const RigConfig &rc, ControllerLink &link, bool keep_trace) {
    switch (rc.damper.type) {
    case DamperType::LuGre: return run<DamperType::LuGre>(rc, link, keep_trace);
    case DamperType::Ideal: return run<DamperType::Ideal>(rc, link, keep_trace);
    case DamperType::None: break;
    }
    return run<DamperType::None>(rc, link, keep_trace);
}

} // namespace satmd::emu
