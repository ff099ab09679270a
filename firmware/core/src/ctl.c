/*
 * satmd firmware core: online parameters, signal chain, control laws and
 * command shaping. See satmd/ctl.h for the contract.
 */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_filter.h"
#include "satmd/ctl_params.h"

#define CMD_MIN_V 0.0f
#define CMD_MAX_V 10.0f

const char *ctl_status_name(ctl_status_t st)
{
    switch (st) {
    case CTL_OK: return "ok";
    case CTL_E_CONFIG: return "config";
    case CTL_E_RANGE: return "range";
    case CTL_E_UNKNOWN: return "unknown";
    case CTL_E_INPUT: return "input";
    case CTL_E_MISSING: return "missing";
    case CTL_E_STALE: return "stale";
    default: return "?";
    }
}

/* ---- online parameters (the checks live in the table, ctl_params.c) ------ */

ctl_status_t ctl_set_param(ctl_t *ctl, ctl_param_t id, float value)
{
    const ctl_status_t st = ctl_params_request(&ctl->pending, id, value, ctl->cfg.rate_hz);
    if (st != CTL_OK) {
        ctl->counters.params_rejected++;
        ctl->param_rejected_flag = true;
        return st;
    }
    ctl->pending_dirty = true;
    ctl->counters.params_accepted++;
    return CTL_OK;
}

static void apply_pending(ctl_t *ctl)
{
    ctl_params_apply_online(&ctl->cfg, &ctl->pending);
    ctl->pending_dirty = false;
}

/* ---- init ----------------------------------------------------------------- */

static bool design_chain(ctl_t *ctl)
{
    const ctl_config_t *c = &ctl->cfg;
    bool ok = ctl_design_hp_integrator(&ctl->vel_filt, c->hp_order, 1u, c->hp_corner_hz, c->rate_hz) &&
              ctl_design_hp_integrator(&ctl->disp_filt, c->hp_order, 2u, c->hp_corner_hz, c->rate_hz);
    if (c->relvel_src == CTL_RELVEL_ACCEL) {
        ok = ok && ctl_design_hp_integrator(&ctl->relvel_filt, c->hp_order, 1u, c->hp_corner_hz,
                                            c->rate_hz);
    } else if (c->relvel_lp_hz > 0.0f) {
        /* first order: the least phase lag for the noise it removes */
        ok = ok && ctl_design_lowpass(&ctl->relvel_filt, 1u, c->relvel_lp_hz, c->rate_hz);
    } else {
        ctl->relvel_filt.n = 0u; /* pass-through */
        ctl->relvel_filt.gain = 1.0f;
    }
    return ok;
}

ctl_status_t ctl_init(ctl_t *ctl, const ctl_config_t *cfg)
{
    if (ctl == NULL || ctl_config_check(cfg, NULL) != CTL_OK) {
        return CTL_E_CONFIG;
    }
    ctl->cfg = *cfg;
    ctl->pending = *cfg;
    ctl->pending_dirty = false;
    ctl->period_nom_s = 1.0f / cfg->rate_hz;
    if (!design_chain(ctl)) {
        return CTL_E_CONFIG;
    }
    ctl_reset(ctl);
    return CTL_OK;
}

void ctl_reset(ctl_t *ctl)
{
    ctl_sos_reset(&ctl->vel_filt);
    ctl_sos_reset(&ctl->disp_filt);
    ctl_sos_reset(&ctl->relvel_filt);
    ctl->lvdt_prev_m = 0.0f;
    ctl->accel_prev_mps2 = 0.0f;
    ctl->accel_aux_prev_mps2 = 0.0f;
    ctl->accel_prev2_mps2 = 0.0f;
    ctl->accel_aux_prev2_mps2 = 0.0f;
    ctl->have_prev2 = false;
    ctl->have_prev = false;
    ctl->on = false;
    ctl->bad_run = 0u;
    ctl->param_rejected_flag = false;
    ctl->last_status = CTL_OK;
    /* before the first good sample the held command is the fail-safe level */
    ctl->last.cmd_V = ctl->cfg.cmd_failsafe_V;
    ctl->last.flags = 0u;
    ctl->last.disp_est_m = 0.0f;
    ctl->last.vel_est_mps = 0.0f;
    ctl->last.relvel_est_mps = 0.0f;
    ctl->last.s = 0.0f;
    ctl_counters_t zero = {0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u};
    ctl->counters = zero;
}

/* ---- laws ----------------------------------------------------------------- */

float ctl_law_signal(ctl_law_t law, float w_per_s, float disp_m, float vel_mps)
{
    switch (law) {
    case CTL_LAW_DBG: return disp_m;
    case CTL_LAW_VBG: return vel_mps;
    case CTL_LAW_DAVBG: return w_per_s * disp_m + vel_mps;
    default: return 0.0f;
    }
}

bool ctl_law_on(float s, float relvel_mps)
{
    /* s * relvel > 0, by signs: no underflow for tiny products */
    return (s > 0.0f && relvel_mps > 0.0f) || (s < 0.0f && relvel_mps < 0.0f);
}

static float clamp_cmd(float v)
{
    if (!(v >= CMD_MIN_V)) { /* also NaN */
        return CMD_MIN_V;
    }
    return (v > CMD_MAX_V) ? CMD_MAX_V : v;
}

/* ---- step ----------------------------------------------------------------- */

typedef enum { SAMPLE_OK, SAMPLE_NAN, SAMPLE_RANGE } sample_check_t;

static sample_check_t check_value(float v, float max, sample_check_t prev)
{
    if (prev == SAMPLE_NAN) {
        return prev;
    }
    if (!isfinite(v)) {
        return SAMPLE_NAN;
    }
    return (fabsf(v) > max) ? SAMPLE_RANGE : prev;
}

static sample_check_t check_sample(const ctl_config_t *c, const ctl_in_t *in)
{
    sample_check_t r = SAMPLE_OK;
    if (c->sense == CTL_SENSE_IDEAL) {
        r = check_value(in->disp_m, c->disp_max_m, r);
        r = check_value(in->vel_mps, c->vel_max_mps, r);
        r = check_value(in->relvel_mps, c->vel_max_mps, r);
    } else {
        r = check_value(in->accel_primary_mps2, c->accel_max_mps2, r);
        if (c->relvel_src == CTL_RELVEL_ACCEL) {
            r = check_value(in->accel_aux_mps2, c->accel_max_mps2, r);
        } else {
            r = check_value(in->lvdt_rel_m, c->disp_max_m, r);
        }
    }
    return r;
}

ctl_status_t ctl_step(ctl_t *ctl, const ctl_in_t *in, ctl_out_t *out)
{
    ctl->counters.steps++;
    if (ctl->pending_dirty) {
        apply_pending(ctl);
    }
    const ctl_config_t *c = &ctl->cfg;
    uint32_t flags = 0u;
    if (ctl->param_rejected_flag) {
        flags |= CTL_F_PARAM_REJECTED;
        ctl->param_rejected_flag = false;
    }
    /* period check (NaN fails the comparison and counts as a fault) */
    const float dev = fabsf(in->period_s - ctl->period_nom_s);
    if (!(dev <= 0.5f * ctl->period_nom_s)) {
        ctl->counters.period_faults++;
        flags |= CTL_F_PERIOD;
    }

    ctl_status_t st = CTL_OK;
    if (!in->valid) {
        ctl->counters.missing++;
        flags |= CTL_F_MISSING;
        st = CTL_E_MISSING;
    } else {
        const sample_check_t chk = check_sample(c, in);
        if (chk != SAMPLE_OK) {
            if (chk == SAMPLE_NAN) {
                ctl->counters.rejected_nan++;
            } else {
                ctl->counters.rejected_range++;
            }
            flags |= CTL_F_INPUT_REJECTED;
            st = CTL_E_INPUT;
        }
    }

    if (st != CTL_OK) {
        if (ctl->bad_run < UINT32_MAX) {
            ctl->bad_run++;
        }
        *out = ctl->last;
        if (ctl->bad_run >= c->stale_limit) {
            ctl->counters.failsafe_steps++;
            ctl->on = false;
            out->cmd_V = clamp_cmd(c->cmd_failsafe_V);
            flags |= CTL_F_FAILSAFE;
            st = CTL_E_STALE;
        } else {
            flags |= (out->flags & CTL_F_ON); /* the held command keeps its state */
        }
        out->flags = flags;
        ctl->last_status = st;
        return st;
    }

    /* good sample: signal chain */
    const uint32_t gap = ctl->bad_run + 1u; /* nominal periods since the last good sample */
    ctl->bad_run = 0u;
    float disp;
    float vel;
    float relvel;
    if (c->sense == CTL_SENSE_IDEAL) {
        disp = in->disp_m;
        vel = in->vel_mps;
        relvel = in->relvel_mps;
    } else {
        const float a = in->accel_primary_mps2;
        const float a_aux = in->accel_aux_mps2;
        /* fill a short gap (see CTL_GAP_FILL_MAX): quadratic through the two good
         * samples before it and this one, linear if only one is known */
        const uint32_t fill = (ctl->have_prev && gap > 1u && gap - 1u <= CTL_GAP_FILL_MAX) ? gap - 1u : 0u;
        const float g = (float)gap;
        for (uint32_t k = 1u; k <= fill; ++k) {
            /* Lagrange weights at t = k on the nodes t = -1, 0, g */
            const float kf = (float)k;
            float w2 = 0.0f;
            float w0;
            float wg;
            if (ctl->have_prev2) {
                w2 = (kf * (kf - g)) / (1.0f + g);
                w0 = -((kf + 1.0f) * (kf - g)) / g;
                wg = ((kf + 1.0f) * kf) / ((g + 1.0f) * g);
            } else {
                w0 = 1.0f - kf / g;
                wg = kf / g;
            }
            const float ak = (w2 * ctl->accel_prev2_mps2 + w0 * ctl->accel_prev_mps2) + wg * a;
            (void)ctl_sos_step(&ctl->vel_filt, ak);
            (void)ctl_sos_step(&ctl->disp_filt, ak);
            if (c->relvel_src == CTL_RELVEL_ACCEL) {
                const float auxk =
                    (w2 * ctl->accel_aux_prev2_mps2 + w0 * ctl->accel_aux_prev_mps2) + wg * a_aux;
                (void)ctl_sos_step(&ctl->relvel_filt, ak - auxk);
            }
        }
        ctl->have_prev2 = ctl->have_prev && gap == 1u;
        ctl->accel_prev2_mps2 = ctl->accel_prev_mps2;
        ctl->accel_aux_prev2_mps2 = ctl->accel_aux_prev_mps2;
        ctl->accel_prev_mps2 = a;
        ctl->accel_aux_prev_mps2 = a_aux;
        vel = ctl_sos_step(&ctl->vel_filt, a);
        disp = ctl_sos_step(&ctl->disp_filt, a);
        if (c->relvel_src == CTL_RELVEL_ACCEL) {
            relvel = ctl_sos_step(&ctl->relvel_filt, a - a_aux);
            ctl->have_prev = true;
        } else {
            /* lvdt = xa - x, so x' - xa' = -d/dt lvdt (backward difference
             * over the time since the last good sample) */
            float d = 0.0f;
            if (ctl->have_prev) {
                const float dt = (float)gap * ctl->period_nom_s;
                d = -(in->lvdt_rel_m - ctl->lvdt_prev_m) / dt;
            }
            ctl->lvdt_prev_m = in->lvdt_rel_m;
            /* the LP sees the gap's average velocity at each missing instant */
            if (ctl->relvel_filt.n > 0u) {
                for (uint32_t k = 0u; k < fill; ++k) {
                    (void)ctl_sos_step(&ctl->relvel_filt, d);
                }
                relvel = ctl_sos_step(&ctl->relvel_filt, d);
            } else {
                relvel = d;
            }
            ctl->have_prev = true;
        }
    }

    /* law and command shaping */
    const float s = ctl_law_signal(c->law, c->w_per_s, disp, vel);
    float cmd;
    bool on = false;
    if (c->law == CTL_LAW_PASSIVE) {
        cmd = c->cmd_passive_V;
    } else {
        on = ctl_law_on(s, relvel);
        cmd = on ? c->cmd_on_V : c->cmd_off_V;
    }
    if (on && !ctl->on) {
        ctl->counters.switches++;
    }
    ctl->on = on;
    if (on) {
        flags |= CTL_F_ON;
    }
    out->cmd_V = clamp_cmd(cmd);
    out->flags = flags;
    out->disp_est_m = disp;
    out->vel_est_mps = vel;
    out->relvel_est_mps = relvel;
    out->s = s;
    ctl->last = *out;
    ctl->last_status = CTL_OK;
    return CTL_OK;
}
