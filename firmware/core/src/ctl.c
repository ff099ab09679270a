/*
 * satmd firmware core: the controller. ctl_step() runs the data path of
 * satmd/ctl.h, one stage per module: input (ctl_input), signal chain
 * (ctl_chain), law (the table of ctl_laws.h), command shaping (ctl_shape). Each stage's
 * per-sample code is static inline in its header (one call per step on the
 * Cortex-M4F); its .c file holds configuration, reset and design. The
 * parameters are in ctl_params.c.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_params.h"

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

/* ---- online parameters (checked against the table, ctl_params.c) --------- */

ctl_status_t ctl_set_param(ctl_t *ctl, ctl_param_t id, float value)
{
    const ctl_status_t st = ctl_params_request(&ctl->pending, id, value, ctl->cfg.rate_hz);
    if (st != CTL_OK) {
        ctl->param_rejected_flag = true; /* counted by the caller: the app's queue */
    }
    return st;
}

/* the waiting online changes into the configuration; what the laws derive
 * from it again (the other stages read the online fields directly) */
static void apply_pending(ctl_t *ctl)
{
    ctl_params_apply(&ctl->cfg, &ctl->pending);
    ctl_laws_configure(&ctl->laws, &ctl->cfg);
    ctl->pending.mask = 0u;
}

/* ---- init ------------------------------------------------------------------ */

ctl_status_t ctl_init(ctl_t *ctl, const ctl_config_t *cfg)
{
    if (ctl == NULL || ctl_config_check(cfg, NULL) != CTL_OK) {
        return CTL_E_CONFIG;
    }
    if (cfg != &ctl->cfg) {
        ctl->cfg = *cfg;
    }
    ctl->pending.mask = 0u;
    ctl_input_derive(&ctl->input_d, &ctl->cfg);
    ctl_laws_configure(&ctl->laws, &ctl->cfg);
    if (!ctl_chain_design(&ctl->cfg, &ctl->chain)) {
        return CTL_E_CONFIG;
    }
    ctl_reset(ctl);
    return CTL_OK;
}

void ctl_reset(ctl_t *ctl)
{
    ctl_input_reset(&ctl->input);
    ctl_chain_reset(&ctl->chain);
    ctl_shape_reset(&ctl->shape);
    ctl_laws_reset(&ctl->laws, &ctl->cfg);
    ctl->param_rejected_flag = false;
    ctl->last_status = CTL_OK;
    /* before the first good sample the held command is the fail-safe level */
    ctl->last.cmd_V = ctl->cfg.cmd_failsafe_V;
    ctl->last.flags = 0u;
    ctl->last.disp_est_m = 0.0f;
    ctl->last.vel_est_mps = 0.0f;
    ctl->last.relvel_est_mps = 0.0f;
    ctl->last.s = 0.0f;
    const ctl_counters_t zero = {0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u};
    ctl->counters = zero;
    ctl->ran = false;
    ctl->latched = false;
    ctl->latch_cause = CTL_OK;
    ctl->rearms = 0u;
    ctl->settle_steps = 0u;
}

void ctl_hold_failsafe(ctl_t *ctl, uint32_t steps)
{
    ctl->settle_steps = steps;
}

bool ctl_rearm(ctl_t *ctl)
{
    if (!ctl->latched) {
        return false;
    }
    ctl->latched = false;
    ctl->latch_cause = CTL_OK;
    ctl->ran = false;
    ctl->rearms++;
    return true;
}

/* ---- step ------------------------------------------------------------------ */

/* The fail-safe level into *out (and its flags); one step of a hold
 * (ctl_hold_failsafe) counted down. */
static void failsafe(ctl_t *ctl, uint32_t flags, ctl_out_t *out)
{
    if (ctl->settle_steps != 0u) {
        ctl->settle_steps--;
    }
    out->cmd_V = ctl_shape_failsafe(&ctl->cfg, &ctl->shape, &ctl->counters);
    out->flags = flags | CTL_F_FAILSAFE | (ctl->latched ? CTL_F_LATCHED : 0u);
}

/* No usable sample: hold the last output, or the fail-safe level once stale
 * (latched from then on when failsafe_rearm is manual). */
static ctl_status_t hold(ctl_t *ctl, ctl_status_t st, uint32_t flags, ctl_out_t *out)
{
    *out = ctl->last;
    if ((st == CTL_E_STALE) && (ctl->cfg.failsafe_rearm == CTL_REARM_MANUAL) && ctl->ran &&
        !ctl->latched) {
        ctl->latched = true;
        ctl->latch_cause = st;
    }
    if ((st == CTL_E_STALE) || ctl->latched || (ctl->settle_steps != 0u)) {
        failsafe(ctl, flags, out);
    } else {
        out->flags = flags | (out->flags & CTL_F_ON); /* the held command keeps its state */
    }
    ctl->last_status = st;
    return st;
}

ctl_status_t ctl_step(ctl_t *ctl, const ctl_in_t *in, ctl_out_t *out)
{
    ctl->counters.steps++;
    if (ctl->pending.mask != 0u) {
        apply_pending(ctl);
    }
    uint32_t flags = 0u;
    if (ctl->param_rejected_flag) {
        flags |= CTL_F_PARAM_REJECTED;
        ctl->param_rejected_flag = false;
    }
    ctl_gap_t gap;
    ctl_fill_t fill;
    const ctl_config_t *cfg = &ctl->cfg;
    const ctl_status_t st = ctl_input_accept(cfg, &ctl->input_d, &ctl->input, in, &ctl->counters,
                                             &flags, &gap, &fill);
    if (st != CTL_OK) {
        return hold(ctl, st, flags, out);
    }
    const ctl_estimate_t est = ctl_chain_step(cfg, &ctl->input_d, &ctl->chain, in, &gap, &fill);
    const ctl_law_decision_t law = ctl_laws_step(cfg, &ctl->laws, in, &est, &gap);
    out->cmd_V = ctl_shape_command(cfg, &ctl->shape, law.request, &ctl->counters);
    if (ctl->shape.on) {
        flags |= CTL_F_ON;
    }
    out->flags = flags;
    out->disp_est_m = est.disp_m;
    out->vel_est_mps = est.vel_mps;
    out->relvel_est_mps = est.relvel_mps;
    out->s = law.s;
    if (ctl->latched || (ctl->settle_steps != 0u)) { /* the chain tracks; the damper stays at fail-safe */
        failsafe(ctl, flags & ~CTL_F_ON, out);
    } else {
        ctl->ran = true;
    }
    ctl->last = *out;
    ctl->last_status = CTL_OK;
    return CTL_OK;
}
