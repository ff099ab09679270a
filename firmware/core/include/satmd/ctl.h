/*
 * satmd firmware core: the semi-active TMD controller.
 *
 * Pure C99. No clock, no I/O, no heap, no hidden globals: the caller owns a
 * ctl_t, initialises it once from a validated ctl_config_t and calls
 * ctl_step() once per loop period with the newest sample. Data flows
 *
 *   ctl_in_t (sensor sample)
 *   -> input: period and sample checks, stale count, gap filling (ctl_input.h)
 *   -> signal chain: HP integrators, LVDT derivative, relvel filter (ctl_chain.h)
 *   -> control law: passive / DBG / VBG / DaVBG / auto, one table (ctl_laws.h)
 *   -> command shaping: levels, fail-safe, clamp to 0..10 V (ctl_shape.h)
 *   -> ctl_out_t
 *
 * Parameters that may change while the loop runs (law, w, command levels)
 * go through ctl_set_param(); they are range checked against the parameter
 * table (ctl_params.h) and take effect at the next ctl_step(). Expected
 * failures (NaN input, out-of-range value, missing sample) return a status
 * and are counted in ctl_counters_t; the output is always a valid voltage.
 */
#ifndef SATMD_CTL_H
#define SATMD_CTL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl_auto.h"
#include "satmd/ctl_chain.h"
#include "satmd/ctl_filter.h"
#include "satmd/ctl_input.h"
#include "satmd/ctl_law.h"
#include "satmd/ctl_laws.h"
#include "satmd/ctl_shape.h"
#include "satmd/ctl_types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Short stable name of a status ("ok", "config", "range", "unknown",
 * "input", "missing", "stale"; "?" for anything else), for logs/telemetry. */
const char *ctl_status_name(ctl_status_t st);

/* ---- configuration -------------------------------------------------------- */
/* Fill with the defaults of the parameter table (ctl_params.c). */
void ctl_config_default(ctl_config_t *cfg);

/* Validate against the ranges of the parameter table; on error returns
 * CTL_E_CONFIG and, if field != NULL, stores a static string naming the
 * offending field (e.g. "hp_order"). */
ctl_status_t ctl_config_check(const ctl_config_t *cfg, const char **field);

/* ---- online parameters ---------------------------------------------------- */
/* Names, units, ranges and the online ids of every parameter are in the
 * table of satmd/ctl_params.h (ctl_param_by_online_id). */

/* ---- the controller ------------------------------------------------------ */
typedef struct {
    /* the configuration, the one copy of every value: each stage reads it
     * (const); the online fields (law, w_per_s, cmd_*_V, the automatic law's
     * schedule) follow the changes applied at the start of a step */
    ctl_config_t cfg;
    /* online changes accepted by ctl_set_param(), applied at the next step */
    ctl_param_delta_t pending;
    bool param_rejected_flag; /* a ctl_set_param() refusal not yet reported */
    /* the data path: what each stage derives from cfg, and its state */
    ctl_input_derived_t input_d;
    ctl_input_state_t input;
    ctl_chain_state_t chain;  /* with the filters designed from cfg */
    ctl_shape_state_t shape;  /* the law (groundhook family) keeps no state */
    /* the latched fail-safe (failsafe_rearm manual) */
    bool ran;                 /* a usable sample reached the law since init / re-arm */
    bool latched;             /* fail-safe held until ctl_rearm() */
    ctl_status_t latch_cause; /* what latched it (CTL_E_STALE) */
    uint32_t rearms;          /* ctl_rearm() calls that released a latch */
    uint32_t settle_steps;    /* steps still held at the fail-safe level (ctl_hold_failsafe) */
    /* telemetry */
    ctl_counters_t counters;
    ctl_out_t last;           /* last output (held on bad input) */
    ctl_status_t last_status; /* status of the last ctl_step() */
    /* every law's derived values and state (ctl_laws.h), last: the other
     * parts keep the short offsets the Cortex-M4F's float loads reach */
    ctl_law_store_t laws;
} ctl_t;

ctl_status_t ctl_init(ctl_t *ctl, const ctl_config_t *cfg);

/* Release a latched fail-safe (failsafe_rearm manual): from the next step the
 * law drives the damper again, and the next stale run latches it again. A
 * stale run latches only after the law has run: a controller that has not yet
 * seen a usable sample (a board powered up before the sensors) waits at the
 * fail-safe level and starts with the first one.
 * Returns true when a latch was released. */
bool ctl_rearm(ctl_t *ctl);

/* Hold the output at the fail-safe level for the next `steps` steps while the
 * law and the chain run on (e.g. after a re-initialise, while the filters
 * settle): flagged CTL_F_FAILSAFE and counted as fail-safe steps. */
void ctl_hold_failsafe(ctl_t *ctl, uint32_t steps);

/* Reset filter states and counters, keep configuration. */
void ctl_reset(ctl_t *ctl);

/* Request a parameter change; range checked now, applied at the next step. A
 * refusal is flagged on the next output; the caller counts the outcome (the
 * application's queue, satmd/ctl_param_queue.h). */
ctl_status_t ctl_set_param(ctl_t *ctl, ctl_param_t id, float value);

/* One loop period. Always writes a valid *out. */
ctl_status_t ctl_step(ctl_t *ctl, const ctl_in_t *in, ctl_out_t *out);

/* ctl_law_signal() and ctl_law_on(), the switching rule shared with the
 * emulator, are declared in satmd/ctl_law.h. */

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_H */
