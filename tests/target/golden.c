/* Golden vectors through the firmware core: runs each vector and reports
 * it; see golden.h. */
#include "golden.h"

#include <stdbool.h>
#include <string.h>

#include "golden_text.h"
#include "golden_vec.h"
#include "satmd/ctl_filter.h"

#define ROW_EVERY 250u

static const golden_meter_t *step_meter = NULL;

void golden_set_meter(const golden_meter_t *meter) { step_meter = meter; }

static void emit_sos(golden_write_fn write, const char *vec, const char *which,
                     const ctl_sos_t *f)
{
    line_t l = {{0}, 0u};
    ln_str(&l, "coef ");
    ln_str(&l, vec);
    ln_str(&l, " ");
    ln_str(&l, which);
    ln_ku(&l, "n", f->n);
    ln_kf(&l, "gain", f->gain);
    for (uint8_t i = 0u; i < f->n; ++i) {
        const ctl_biquad_t *b = &f->sec[i];
        ln_str(&l, " |");
        ln_kf(&l, "b0", b->b0);
        ln_kf(&l, "b1", b->b1);
        ln_kf(&l, "b2", b->b2);
        ln_kf(&l, "a1", b->a1);
        ln_kf(&l, "a2", b->a2);
    }
    ln_emit(&l, write);
}

/* what a vector run has seen so far */
typedef struct {
    uint32_t h;          /* hash of every status and output */
    uint32_t on_steps;
    bool cmd_const;
    bool all_in_range;
    float first_cmd;
    bool failsafe_seen;
    uint32_t insn_max;
    uint32_t insn_sum;
} vec_run_t;

static ctl_status_t metered_step(ctl_t *ctl, const ctl_in_t *in, ctl_out_t *out, vec_run_t *r)
{
    if (step_meter == NULL) {
        return ctl_step(ctl, in, out);
    }
    const uint32_t t0 = step_meter->start();
    const ctl_status_t st = ctl_step(ctl, in, out);
    const uint32_t n = step_meter->insns_since(t0);
    r->insn_max = (n > r->insn_max) ? n : r->insn_max;
    r->insn_sum += n;
    return st;
}

static void account(vec_run_t *r, uint32_t k, ctl_status_t st, const ctl_out_t *out)
{
    r->h = fnv_u32(r->h, (uint32_t)st);
    r->h = fnv_f32(r->h, out->cmd_V);
    r->h = fnv_u32(r->h, out->flags);
    r->h = fnv_f32(r->h, out->disp_est_m);
    r->h = fnv_f32(r->h, out->vel_est_mps);
    r->h = fnv_f32(r->h, out->relvel_est_mps);
    r->h = fnv_f32(r->h, out->s);
    if ((out->flags & CTL_F_ON) != 0u) {
        r->on_steps++;
    }
    if ((out->flags & CTL_F_FAILSAFE) != 0u) {
        r->failsafe_seen = true;
    }
    if (k == 0u) {
        r->first_cmd = out->cmd_V;
    } else if (f32_bits(out->cmd_V) != f32_bits(r->first_cmd)) {
        r->cmd_const = false;
    } else {
        /* unchanged */
    }
    if (!((out->cmd_V >= 0.0f) && (out->cmd_V <= 10.0f))) {
        r->all_in_range = false;
    }
}

static void emit_row(golden_write_fn write, const vec_t *v, uint32_t k, ctl_status_t st,
                     const ctl_out_t *out)
{
    line_t l = {{0}, 0u};
    ln_str(&l, "row ");
    ln_str(&l, v->name);
    ln_ku(&l, "k", k);
    ln_ku(&l, "st", (uint32_t)st);
    ln_kf(&l, "cmd", out->cmd_V);
    ln_ku(&l, "flags", out->flags);
    ln_kf(&l, "disp", out->disp_est_m);
    ln_kf(&l, "vel", out->vel_est_mps);
    ln_kf(&l, "relvel", out->relvel_est_mps);
    ln_kf(&l, "s", out->s);
    ln_emit(&l, write);
}

static bool expectations_met(const vec_t *v, const ctl_counters_t *c, const vec_run_t *r,
                             const vec_log_t *log, const ctl_out_t *out)
{
    bool ok = r->all_in_range && (c->steps == v->steps);
    if ((v->expect & EXP_SWITCHES) != 0u) {
        ok = ok && (c->switches > 0u) && (r->on_steps > 0u) && !r->cmd_const;
    }
    if ((v->expect & EXP_CONST) != 0u) {
        ok = ok && r->cmd_const && (c->switches == 0u);
    }
    if ((v->expect & EXP_FAILSAFE) != 0u) {
        ok = ok && r->failsafe_seen && (c->failsafe_steps > 0u) &&
             ((out->flags & CTL_F_FAILSAFE) == 0u);
    }
    if ((v->expect & EXP_INPUT_REJ) != 0u) {
        ok = ok && (c->rejected_nan > 0u) && (c->rejected_range > 0u) && (c->missing > 0u);
    }
    if ((v->expect & EXP_PARAM) != 0u) {
        ok = ok && (log->n_accepted > 0u);
    }
    if ((v->expect & EXP_PERIOD) != 0u) {
        ok = ok && (c->period_faults > 0u);
    }
    if ((v->expect & EXP_STUCK) != 0u) {
        ok = ok && (c->rejected_stuck > 0u);
    } else {
        ok = ok && (c->rejected_stuck == 0u); /* no other vector reads a stuck channel */
    }
    return ok;
}

/* the vector's summary line (and the target's instruction line); ok or not */
static bool emit_summary(golden_write_fn write, const vec_t *v, const ctl_counters_t *c,
                         const vec_run_t *r, const vec_log_t *log, const ctl_out_t *out)
{
    line_t l = {{0}, 0u};
    ln_str(&l, "vec ");
    ln_str(&l, v->name);
    ln_ku(&l, "steps", c->steps);
    ln_str(&l, " hash=");
    ln_hex(&l, r->h);
    ln_ku(&l, "on", r->on_steps);
    ln_ku(&l, "switches", c->switches);
    ln_ku(&l, "failsafe", c->failsafe_steps);
    ln_ku(&l, "nan", c->rejected_nan);
    ln_ku(&l, "range", c->rejected_range);
    ln_ku(&l, "missing", c->missing);
    ln_ku(&l, "period", c->period_faults);
    /* the vector's own count of its ctl_set_param outcomes (the core counts none) */
    ln_ku(&l, "p_ok", log->n_accepted);
    ln_ku(&l, "p_rej", log->n_rejected);
    ln_str(&l, " p_hash=");
    ln_hex(&l, log->hash_status);
    ln_kf(&l, "cmd_last", out->cmd_V);
    ln_ku(&l, "flags_last", out->flags);
    if ((v->expect & EXP_STUCK) != 0u) { /* only here: the other lines keep their text */
        ln_ku(&l, "stuck", c->rejected_stuck);
    }
    const bool ok = expectations_met(v, c, r, log, out);
    ln_str(&l, ok ? " ok" : " FAIL");
    ln_emit(&l, write);
    if (step_meter != NULL) {
        ln_str(&l, "#insn ");
        ln_str(&l, v->name);
        ln_ku(&l, "steps", v->steps);
        ln_ku(&l, "mean", (r->insn_sum + v->steps / 2u) / v->steps);
        ln_ku(&l, "max", r->insn_max);
        ln_emit(&l, write);
    }
    return ok;
}

/* the automatic law's state at the end (law auto vectors only): the
 * estimate, the schedule, the identification and their counters */
static bool emit_auto(golden_write_fn write, const vec_t *v, const ctl_t *ctl,
                      uint32_t upd_3q)
{
    const ctl_auto_state_t *a = &ctl->laws.autos;
    line_t l = {{0}, 0u};
    ln_str(&l, "auto ");
    ln_str(&l, v->name);
    ln_kf(&l, "f", a->f_hz);
    ln_kf(&l, "cx", a->cx);
    ln_kf(&l, "cv", a->cv);
    ln_kf(&l, "rho", a->adapt.rho);
    ln_ku(&l, "upd", a->counters.updates);
    ln_ku(&l, "rej", a->counters.rejected);
    ln_ku(&l, "inv", a->counters.invalid_steps);
    ln_ku(&l, "clamp", a->counters.clamped);
    ln_ku(&l, "a_upd", a->counters.adapt_updates);
    ln_ku(&l, "a_held", a->counters.adapt_held);
    ln_ku(&l, "a_nonstat", a->counters.adapt_nonstat);
    ln_ku(&l, "a_off_band", a->counters.adapt_off_band);
    ln_ku(&l, "a_slewed", a->counters.adapt_slewed);
    ln_ku(&l, "bb", a->counters.broadband);
    ln_kf(&l, "env", a->env);
    ln_ku(&l, "upd_last_q", a->counters.updates - upd_3q);
    bool ok = true;
    if ((v->expect & EXP_AUTO) != 0u) {
        ok = a->valid && (a->counters.updates > 0u);
    }
    if ((v->expect & EXP_AUTO_FALLBACK) != 0u) {
        ok = ok && (a->counters.invalid_steps > 0u);
    }
    if ((v->expect & EXP_AUTO_RECOVER) != 0u) {
        /* two estimates per period over the last quarter: at least half of them */
        const float quarter_s = 0.25f * (float)v->steps / ctl->cfg.rate_hz;
        ok = ok && ((float)(a->counters.updates - upd_3q) >= quarter_s * v->f0_hz);
    }
    if ((v->expect & EXP_ADAPT_NONSTAT) != 0u) {
        ok = ok && (a->counters.adapt_nonstat > 0u);
    }
    ln_str(&l, ok ? " ok" : " FAIL");
    ln_emit(&l, write);
    return ok;
}

static bool run_vector(const vec_t *v, golden_write_fn write)
{
    static ctl_t ctl; /* large: keep it off the stack */
    ctl_config_t cfg;
    v->configure(&cfg);
    const ctl_status_t st_init = ctl_init(&ctl, &cfg);
    if (st_init != CTL_OK) {
        line_t l = {{0}, 0u};
        ln_str(&l, "vec ");
        ln_str(&l, v->name);
        ln_ku(&l, "init_status", (uint32_t)st_init);
        ln_str(&l, " FAIL");
        ln_emit(&l, write);
        return false;
    }
    emit_sos(write, v->name, "vel", &ctl.chain.vel_filt);
    emit_sos(write, v->name, "disp", &ctl.chain.disp_filt);
    emit_sos(write, v->name, "relvel", &ctl.chain.relvel_filt);

    golden_sig_t sig;
    golden_sig_init(&sig, cfg.rate_hz, v->f0_hz, v->f1_hz, v->steps, v->seed);
    vec_log_t log = {FNV_OFFSET, 0u, 0u};
    vec_run_t r = {FNV_OFFSET, 0u, true, true, 0.0f, false, 0u, 0u};
    ctl_out_t out;
    memset(&out, 0, sizeof out);
    uint32_t upd_3q = 0u; /* the automatic law's estimates at 3/4 of the run */
    for (uint32_t k = 0u; k < v->steps; ++k) {
        ctl_in_t in;
        if (k == (3u * v->steps) / 4u) {
            upd_3q = ctl.laws.autos.counters.updates;
        }
        if (v->seed == 0u) {
            golden_recorded_next(k, &in);
        } else {
            golden_sig_next(&sig, &in);
        }
        if (v->perturb != NULL) {
            v->perturb(k, &ctl, &in, &log);
        }
        const ctl_status_t st = metered_step(&ctl, &in, &out, &r);
        account(&r, k, st, &out);
        if (((k + 1u) % ROW_EVERY) == 0u) {
            emit_row(write, v, k, st, &out);
        }
    }
    bool ok = emit_summary(write, v, &ctl.counters, &r, &log, &out);
    if (cfg.law == CTL_LAW_AUTO) {
        ok = emit_auto(write, v, &ctl, upd_3q) && ok;
    }
    return ok;
}

/* Configuration rejection: ctl_config_check names the offending field. */
static bool run_config_rejection(golden_write_fn write)
{
    typedef struct {
        const char *expect_field;
        int what;
    } bad_t;
    static const bad_t bads[] = {
        {"hp_order", 0}, {"rate_hz", 1}, {"w_per_s", 2}, {"cmd_on_V", 3}, {"hp_corner_hz", 4},
    };
    bool all_ok = true;
    for (size_t i = 0u; i < (sizeof bads / sizeof bads[0]); ++i) {
        ctl_config_t cfg;
        ctl_config_default(&cfg);
        switch (bads[i].what) {
        case 0: cfg.hp_order = 9u; break;
        case 1: cfg.rate_hz = 5.0f; break;
        case 2: cfg.w_per_s = -3.0f; break;
        case 3: cfg.cmd_on_V = 12.0f; break;
        default: cfg.hp_corner_hz = 100.0f; break;
        }
        const char *field = NULL;
        const ctl_status_t st = ctl_config_check(&cfg, &field);
        static ctl_t ctl;
        const ctl_status_t st_init = ctl_init(&ctl, &cfg);
        line_t l = {{0}, 0u};
        ln_str(&l, "config_reject expect=");
        ln_str(&l, bads[i].expect_field);
        ln_ku(&l, "status", (uint32_t)st);
        ln_ku(&l, "init", (uint32_t)st_init);
        ln_str(&l, " field=");
        ln_str(&l, (field != NULL) ? field : "(null)");
        const bool ok = (st == CTL_E_CONFIG) && (st_init == CTL_E_CONFIG);
        ln_str(&l, ok ? " ok" : " FAIL");
        all_ok = all_ok && ok;
        ln_emit(&l, write);
    }
    return all_ok;
}

/* Filter design from corner frequencies over a grid: start-up maths. */
static void run_filter_designs(golden_write_fn write)
{
    static const float rates[] = {500.0f, 1000.0f, 10000.0f};
    static const float hp_corners[] = {0.5f, 1.5f, 3.0f};
    static const float lp_corners[] = {20.0f, 100.0f, 200.0f};
    uint32_t h_hp = FNV_OFFSET;
    uint32_t h_lp = FNV_OFFSET;
    uint32_t n_ok = 0u;
    uint32_t n_refused = 0u;
    for (size_t r = 0u; r < 3u; ++r) {
        for (size_t c = 0u; c < 3u; ++c) {
            for (uint8_t order = 1u; order <= 6u; ++order) {
                for (uint8_t k = 0u; k <= 2u; ++k) {
                    ctl_sos_t f;
                    const bool ok =
                        ctl_design_hp_integrator(&f, order, k, hp_corners[c], rates[r]);
                    h_hp = fnv_u32(h_hp, ok ? 1u : 0u);
                    h_hp = fnv_sos(h_hp, &f);
                    if (ok) {
                        n_ok++;
                    } else {
                        n_refused++;
                    }
                }
                ctl_sos_t f;
                const bool ok = ctl_design_lowpass(&f, order, lp_corners[c], rates[r]);
                h_lp = fnv_u32(h_lp, ok ? 1u : 0u);
                h_lp = fnv_sos(h_lp, &f);
            }
        }
    }
    line_t l = {{0}, 0u};
    ln_str(&l, "design hp_integrator grid=3x3x6x3 hash=");
    ln_hex(&l, h_hp);
    ln_ku(&l, "designed", n_ok);
    ln_ku(&l, "refused", n_refused);
    ln_emit(&l, write);
    ln_str(&l, "design lowpass grid=3x3x6 hash=");
    ln_hex(&l, h_lp);
    ln_emit(&l, write);
}

int golden_run_all(golden_write_fn write)
{
    int failures = 0;
    line_t l = {{0}, 0u};
    ln_str(&l, "golden satmd-core vectors=");
    ln_u32(&l, (uint32_t)golden_n_vectors);
    ln_emit(&l, write);

    run_filter_designs(write);
    if (!run_config_rejection(write)) {
        failures++;
    }
    if (!golden_run_can_codec(write)) {
        failures++;
    }
    if (!golden_run_app(write)) {
        failures++;
    }
    for (size_t i = 0u; i < golden_n_vectors; ++i) {
        if (!run_vector(&golden_vectors[i], write)) {
            failures++;
        }
    }
    ln_str(&l, "end failures=");
    ln_u32(&l, (uint32_t)failures);
    ln_emit(&l, write);
    return failures;
}
