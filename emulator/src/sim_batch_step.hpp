// satmd emulator: the lanes' vector type and the integrator's step of every lane
// (LaneStepper: Stepper<D> of physics.hpp written out over the lanes). Part of
// sim_batch_impl.hpp, included by it inside the namespace SATMD_BATCH_NS of its .cpp; no
// include guard (each .cpp includes it once, in a namespace of its own).
#include <cmath>
#include <cstring>
#include <vector>

#include <immintrin.h>

#include "satmd_emu/config.hpp"
#include "satmd_emu/physics.hpp"

namespace satmd::emu::SATMD_BATCH_NS {

#ifndef SATMD_BATCH_LANES
#define SATMD_BATCH_LANES 4
#endif
constexpr int kLanes = SATMD_BATCH_LANES;
// 4 doubles: one AVX2 register, or two SSE2 registers (GCC splits the operations); each
// operator is the scalar IEEE operation lane by lane
typedef double V __attribute__((vector_size(8 * kLanes)));
typedef long long VM __attribute__((vector_size(8 * kLanes))); // comparison masks
using Lane = double[kLanes];

#define SATMD_LANES for (int l = 0; l < kLanes; ++l)

inline V splat(double x) { return V{} + x; }
inline bool any(VM m) {
#if defined(__AVX__)
    if constexpr (kLanes == 4) return !_mm256_testz_si256((__m256i)m, (__m256i)m); // one test, not 4 extracts
#endif
    bool r = false;
    for (int l = 0; l < kLanes; ++l) r |= m[l] != 0;
    return r;
}
inline V sel(VM m, V a, V b) { return m ? a : b; }

template <DamperType D>
struct LaneStepper {
    // constants
    double h, hh, h6;
    V A10, A11, A12, A13, A30, A31, A32, A33, bex1, bd1, bd3;
    V sigma0, sigma1, wn2, tzw, inv_vs, fc_ratio, f_min;
    const DamperConfig *dc[kLanes];
    // state
    V q0{}, q1{}, q2{}, q3{}, y{}, yd{}, z{};
    // per-step frozen quantities
    V cmd_cache, req{}, cnspm{}, a{}, zh{}, z1{}, v_prev{};
    bool have_prev = false;
    // the midpoint prediction v = c15 v0 - c05 v_prev: (1, 0) until the first step is done
    // (1 v0 - 0 0 is v0, bit for bit), then (1.5, 0.5); h-based constants as vectors in
    // memory (operands of the arithmetic, not a broadcast at each use)
    V c15, c05, vhh, vh, vh6;
#ifdef SATMD_BATCH_EXP4
    const bool exp4 = exp_lanes::exp_lanes_ok(); // once per batch, not a guard test per step
#endif
    V k1q0{}, k1q1{}, k1q2{}, k1q3{}, k1y{}, k1yd{};
    // step info (stage 1)
    V fd0{}; // x'' and xa'' at t_n are k1q1, k1q3

    explicit LaneStepper(const std::vector<const RigConfig *> &rc) {
        h = 1.0 / rc[0]->sim_rate_hz;
        hh = 0.5 * h;
        h6 = h / 6.0;
        c15 = splat(1.0), c05 = splat(0.0), vhh = splat(hh), vh = splat(h), vh6 = splat(h6);
        for (int l = 0; l < kLanes; ++l) {
            const Structure st(rc[l]->plant);
            const DamperConfig &d = rc[l]->damper;
            A10[l] = st.A(1, 0), A11[l] = st.A(1, 1), A12[l] = st.A(1, 2), A13[l] = st.A(1, 3);
            A30[l] = st.A(3, 0), A31[l] = st.A(3, 1), A32[l] = st.A(3, 2), A33[l] = st.A(3, 3);
            bex1[l] = st.b_ex[1], bd1[l] = st.b_d[1], bd3[l] = st.b_d[3];
            sigma0[l] = d.sigma0_Npm, sigma1[l] = d.sigma1_Nspm;
            wn2[l] = d.act_wn_rps * d.act_wn_rps;
            tzw[l] = 2.0 * d.act_zeta * d.act_wn_rps;
            inv_vs[l] = 1.0 / d.v_s_mps;
            fc_ratio[l] = d.fc_ratio, f_min[l] = d.f_min_N;
            dc[l] = &d;
            cmd_cache[l] = -1;
        }
    }

    struct Deriv {
        V q0, q1, q2, q3, y, yd, fd;
    };
    // What a stage's derivative takes of its bristle state z and force f: sigma0 z, a z and
    // b_ex f, the products the scalar deriv forms; stages with the same z (k2, k3) or the
    // same f share them (the same operations on the same operands: the same bits).
    struct Zf {
        V s0z, az, exf;
    };
    [[gnu::always_inline]] inline Zf zf(V zz, V f) const {
        if constexpr (D == DamperType::LuGre)
            return {sigma0 * zz, a * zz, bex1 * f};
        else
            return {V{}, V{}, bex1 * f};
    }

    // Stepper::deriv for every lane
    [[gnu::always_inline]] inline Deriv deriv(V qq0, V qq1, V qq2, V qq3, V yy, V yyd, const Zf &zz) const {
        Deriv r;
        const V v = qq1 - qq3;
        V fd = splat(0.0);
        if constexpr (D == DamperType::LuGre)
            fd = zz.s0z + sigma1 * (v + zz.az);
        else if constexpr (D == DamperType::Ideal)
            fd = cnspm * v;
        r.fd = fd;
        const V dot1 = (A10 * qq0 + A11 * qq1) + (A12 * qq2 + A13 * qq3);
        const V dot3 = (A30 * qq0 + A31 * qq1) + (A32 * qq2 + A33 * qq3);
        r.q0 = qq1;
        r.q1 = dot1 + zz.exf + bd1 * fd;
        r.q2 = qq3;
        r.q3 = dot3 + bd3 * fd;
        if constexpr (D == DamperType::LuGre) {
            r.y = yyd;
            r.yd = wn2 * (req - yy) - tzw * yyd;
        } else {
            r.y = splat(0.0);
            r.yd = splat(0.0);
        }
        return r;
    }

#ifdef SATMD_BATCH_EXP4
    static V exp_v(V x) {
        V e;
        for (int k = 0; k < kLanes; k += 4) {
            __m256d xk, ek;
            std::memcpy(&xk, reinterpret_cast<const double *>(&x) + k, sizeof xk);
            ek = exp_lanes::exp4(xk);
            std::memcpy(reinterpret_cast<double *>(&e) + k, &ek, sizeof ek);
        }
        return e;
    }
#endif

    // Stepper::begin for every lane; NEW_CMD false: the command is the one the previous
    // begin() saw (between sample instants), so its cached request stands
    template <bool NEW_CMD = true>
    [[gnu::always_inline]] inline void begin(const V cmd, const V f0) {
        if (NEW_CMD && __builtin_expect(any(cmd != cmd_cache), 0))
            for (int l = 0; l < kLanes; ++l)
                if (cmd[l] != cmd_cache[l]) {
                    cmd_cache[l] = cmd[l];
                    req[l] = dc[l]->request_N(cmd[l]);
                    cnspm[l] = 0.1 * cmd[l] * dc[l]->c_on_Nspm;
                }
        if constexpr (D == DamperType::LuGre) {
            const V v0 = q1 - q3;
            const V v = c15 * v0 - c05 * v_prev;
            const V lev = y + vhh * yd;
            const V fs = sel(lev > f_min, lev, f_min);
            const V fc = fc_ratio * fs;
            const V u = v * inv_vs;
            V g = fc;
            const VM near = (u > splat(-6.0)) & (u < splat(6.0));
            if (any(near)) {
#ifdef SATMD_BATCH_EXP4
                if (exp4) {
                    // std::exp's bits for 4 lanes at once (exp_lanes.hpp)
                    const V e = exp_v(-u * u);
                    g = sel(near, fc + (fs - fc) * e, g);
                } else
#endif
                    // std::exp lane by lane, where the scalar code calls it
                    for (int l = 0; l < kLanes; ++l)
                        if (near[l]) g[l] = fc[l] + (fs[l] - fc[l]) * std::exp(-u[l] * u[l]);
            }
            g = sel(g < splat(1e-9), splat(1e-9), g);
            // -sigma0 |v| / g (std::fabs: the sign bit cleared)
            const V av = (V)((VM)v & (VM{} + 0x7fffffffffffffffLL));
            a = -sigma0 * av / g;
            const V x = a * vhh;
            const V x2 = x * x, x4 = x2 * x2;
            const V p01 = splat(1.0) + x * splat(1.0 / 2), p23 = splat(1.0 / 6) + x * splat(1.0 / 24);
            const V p45 = splat(1.0 / 120) + x * splat(1.0 / 720), p67 = splat(1.0 / 5040) + x * splat(1.0 / 40320);
            const V p89 = splat(1.0 / 362880) + x * splat(1.0 / 3628800);
            const V p = (p01 + x2 * p23) + x4 * ((p45 + x2 * p67) + x4 * p89);
            V ph = vhh * p;
            V eh = splat(1.0) + x * p;
            const VM far = ~(x > splat(-0.125));
            if (any(far)) {
#ifdef SATMD_BATCH_EXP4
                if (exp4) {
                    // the 4 lanes in one exp4 (the others at x = -1, in its fast range)
                    const V e = exp_v(sel(far, x, splat(-1.0)));
                    eh = sel(far, e, eh);
                    ph = sel(far, (e - splat(1.0)) / a, ph);
                } else
#endif
                for (int l = 0; l < kLanes; ++l)
                    if (far[l]) {
                        eh[l] = std::exp(x[l]);
                        ph[l] = (eh[l] - 1.0) / a[l];
                    }
            }
            const V e_full = eh * eh;
            const V phi_full = ph * (splat(1.0) + eh);
            zh = eh * z + ph * v;
            z1 = e_full * z + phi_full * v;
        }
        const Deriv k1 = deriv(q0, q1, q2, q3, y, yd, zf(z, f0));
        k1q0 = k1.q0, k1q1 = k1.q1, k1q2 = k1.q2, k1q3 = k1.q3, k1y = k1.y, k1yd = k1.yd;
        fd0 = k1.fd; // Stepper::begin's damper force: the same expression of the same state
    }

    // Stepper::finish for every lane
    [[gnu::always_inline]] inline void finish(const V fh, const V f1) {
        const V Hh = vhh, H = vh, H6 = vh6, two = splat(2.0);
        const Zf mid = zf(zh, fh);
        const Deriv k2 = deriv(q0 + Hh * k1q0, q1 + Hh * k1q1, q2 + Hh * k1q2, q3 + Hh * k1q3, y + Hh * k1y,
                               yd + Hh * k1yd, mid);
        const Deriv k3 = deriv(q0 + Hh * k2.q0, q1 + Hh * k2.q1, q2 + Hh * k2.q2, q3 + Hh * k2.q3, y + Hh * k2.y,
                               yd + Hh * k2.yd, mid);
        const Deriv k4 = deriv(q0 + H * k3.q0, q1 + H * k3.q1, q2 + H * k3.q2, q3 + H * k3.q3, y + H * k3.y,
                               yd + H * k3.yd, zf(z1, f1));
        if constexpr (D == DamperType::LuGre) {
            v_prev = q1 - q3;
            if (__builtin_expect(!have_prev, 0)) {
                have_prev = true;
                c15 = splat(1.5), c05 = splat(0.5);
            }
            y += H6 * (k1y + two * (k2.y + k3.y) + k4.y);
            yd += H6 * (k1yd + two * (k2.yd + k3.yd) + k4.yd);
            z = z1;
        }
        q0 += H6 * (k1q0 + two * (k2.q0 + k3.q0) + k4.q0);
        q1 += H6 * (k1q1 + two * (k2.q1 + k3.q1) + k4.q1);
        q2 += H6 * (k1q2 + two * (k2.q2 + k3.q2) + k4.q2);
        q3 += H6 * (k1q3 + two * (k2.q3 + k3.q3) + k4.q3);
    }

    RigState state(int l) const {
        RigState s;
        s.q << q0[l], q1[l], q2[l], q3[l];
        s.y_N = y[l];
        s.yd_Nps = yd[l];
        s.z_m = z[l];
        return s;
    }
};

} // namespace satmd::emu::SATMD_BATCH_NS
