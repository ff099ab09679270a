/*
 * satmd firmware core: the control laws as one table of operations.
 *
 * Two tables, both here:
 *
 * CTL_LAW_OPS_TABLE(X), the operations, X(ops, configure, reset, step):
 *   ops        its id, CTL_LAW_OPS_*
 *   configure  void (ctl_law_store_t *st, const ctl_config_t *cfg):
 *              the values its slot of st derives from the configuration
 *              (the law reads its parameters from cfg itself)
 *   reset      void (ctl_law_store_t *st, const ctl_config_t *cfg): clear
 *              its state, keep what it derived
 *   step       ctl_law_decision_t (const ctl_config_t *cfg,
 *              ctl_law_store_t *st, const ctl_in_t *in,
 *              const ctl_estimate_t *est, const ctl_gap_t *gap):
 *              the decision on one good sample
 *   The last row also serves a law id outside the law table (refused by the
 *   parameter checks; the groundhook step answers s = 0, OFF).
 *
 * CTL_LAW_TABLE(X), the laws indexed by id, X(id, name, ops):
 *   id         its ctl_law_t value (the wire's number, ctl_types.h)
 *   name       its name in the parameter table ("law=davbg"; ctl_params.c)
 *   ops        the row of CTL_LAW_OPS_TABLE that runs it
 *
 * ctl.c configures and resets every row of operations (each has its own
 * slot in ctl_law_store_t, so a law switched to online goes on from its own
 * state) and steps the row of the law in force (cfg->law). The dispatch is
 * expanded from the tables at compile time, not called through pointers,
 * and one step per row of operations (not per law): the steps stay inline
 * in ctl_step without a copy per law (the Cortex-M4F's instructions per
 * step and flash) and the worst-case stack stays computable (arm_budget.py
 * refuses indirect calls).
 *
 * Adding a law: docs/design.md, "Adding a control law".
 */
#ifndef SATMD_CTL_LAWS_H
#define SATMD_CTL_LAWS_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl_auto.h"
#include "satmd/ctl_chain.h"
#include "satmd/ctl_input.h"
#include "satmd/ctl_law.h"
#include "satmd/ctl_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Every law's derived values and state (fixed storage, no heap); the
 * groundhook family needs none, it reads law and w_per_s from the
 * configuration. */
typedef struct ctl_law_store {
    ctl_auto_derived_t auto_d; /* law auto (ctl_auto.h) */
    ctl_auto_state_t autos;
} ctl_law_store_t;

#define CTL_LAW_OPS_TABLE(X)                                                                       \
    X(CTL_LAW_OPS_AUTO, ctl_law_auto_configure, ctl_law_auto_reset, ctl_law_auto_step)              \
    X(CTL_LAW_OPS_GROUNDHOOK, ctl_law_none_configure, ctl_law_none_reset, ctl_law_gh_step)

#define CTL_LAW_TABLE(X)                                                                           \
    X(CTL_LAW_PASSIVE, "passive", CTL_LAW_OPS_GROUNDHOOK)                                          \
    X(CTL_LAW_DBG, "dbg", CTL_LAW_OPS_GROUNDHOOK)                                                  \
    X(CTL_LAW_VBG, "vbg", CTL_LAW_OPS_GROUNDHOOK)                                                  \
    X(CTL_LAW_DAVBG, "davbg", CTL_LAW_OPS_GROUNDHOOK)                                              \
    X(CTL_LAW_AUTO, "auto", CTL_LAW_OPS_AUTO)

typedef enum {
#define CTL_LAW_OPS_ID_(ops, configure, reset, step) ops,
    CTL_LAW_OPS_TABLE(CTL_LAW_OPS_ID_)
#undef CTL_LAW_OPS_ID_
    CTL_LAW_OPS_COUNT
} ctl_law_ops_t;

/* ---- the operations of the rows ------------------------------------------ */

/* A law without a slot of its own. */
static inline void ctl_law_none_configure(ctl_law_store_t *st, const ctl_config_t *cfg)
{
    (void)st;
    (void)cfg;
}

static inline void ctl_law_none_reset(ctl_law_store_t *st, const ctl_config_t *cfg)
{
    (void)st;
    (void)cfg;
}

/* Passive and the groundhook family (ctl_law.h): stateless. */
static inline ctl_law_decision_t ctl_law_gh_step(const ctl_config_t *c, ctl_law_store_t *st,
                                                 const ctl_in_t *in, const ctl_estimate_t *est,
                                                 const ctl_gap_t *gap)
{
    (void)st;
    (void)in;
    (void)gap;
    return ctl_law_step(c, est->disp_m, est->vel_mps, est->relvel_mps);
}

/* The automatic law (ctl_auto.h), adapted to the row's signatures. */
static inline void ctl_law_auto_configure(ctl_law_store_t *st, const ctl_config_t *cfg)
{
    ctl_auto_derive(&st->auto_d, cfg);
}

static inline void ctl_law_auto_reset(ctl_law_store_t *st, const ctl_config_t *cfg)
{
    ctl_auto_reset(cfg, &st->autos);
}

static inline ctl_law_decision_t ctl_law_auto_step(const ctl_config_t *cfg, ctl_law_store_t *st,
                                                   const ctl_in_t *in, const ctl_estimate_t *est,
                                                   const ctl_gap_t *gap)
{
    const uint32_t periods = gap->have_prev ? gap->gap : 1u;
    return ctl_auto_law(cfg, st, in, periods, est->disp_m, est->vel_mps, est->relvel_mps);
}

/* ---- the tables' dispatch ------------------------------------------------ */

/* Whether a row of operations runs law id `law`, from the law table (folds
 * to compares against the row's ids). */
static inline bool ctl_law_ops_runs(ctl_law_ops_t ops, uint32_t law)
{
#define CTL_LAW_RUNS_(id, name, law_ops) || (((law_ops) == ops) && (law == (uint32_t)(id)))
    return false CTL_LAW_TABLE(CTL_LAW_RUNS_);
#undef CTL_LAW_RUNS_
}

/* Every row's derived values from cfg (init, and each applied online change). */
static inline void ctl_laws_configure(ctl_law_store_t *st, const ctl_config_t *cfg)
{
#define CTL_LAW_CONFIGURE_(ops, configure, reset, step) configure(st, cfg);
    CTL_LAW_OPS_TABLE(CTL_LAW_CONFIGURE_)
#undef CTL_LAW_CONFIGURE_
}

/* Every row's state cleared (ctl_reset). */
static inline void ctl_laws_reset(ctl_law_store_t *st, const ctl_config_t *cfg)
{
#define CTL_LAW_RESET_(ops, configure, reset, step) reset(st, cfg);
    CTL_LAW_OPS_TABLE(CTL_LAW_RESET_)
#undef CTL_LAW_RESET_
}

/* The decision of the law in force (c->law) on one good sample: the step of
 * its row of operations, the last row's for an id the law table lacks. */
static inline ctl_law_decision_t ctl_laws_step(const ctl_config_t *c, ctl_law_store_t *st,
                                               const ctl_in_t *in, const ctl_estimate_t *est,
                                               const ctl_gap_t *gap)
{
    const uint32_t law = (uint32_t)c->law;
    ctl_law_decision_t d;
#define CTL_LAW_STEP_(ops, configure, reset, step)                                                 \
    if ((((uint32_t)(ops) + 1u) == (uint32_t)CTL_LAW_OPS_COUNT) || ctl_law_ops_runs(ops, law)) {   \
        return step(c, st, in, est, gap);                                                          \
    }
    CTL_LAW_OPS_TABLE(CTL_LAW_STEP_)
#undef CTL_LAW_STEP_
    d.s = 0.0f; /* not reached: the last row takes every other id */
    d.request = CTL_REQ_OFF;
    return d;
}

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_LAWS_H */
