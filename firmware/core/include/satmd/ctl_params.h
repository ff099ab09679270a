/*
 * satmd firmware core: the parameter table.
 *
 * One const descriptor per ctl_config_t field is the single source of every
 * controller parameter's name, unit, type, default, range and online id.
 * ctl_config_default(), ctl_config_check() and ctl_set_param() are driven by
 * it; the host-side text form (firmware/host: --set, --print-config, JSON),
 * the emulator's controller.* keys and the Python tools read it instead of
 * repeating it.
 *
 * A value v of an entry d is accepted when
 *   v is finite,
 *   v > d->min (min_exclusive) or v >= d->min,
 *   v <= d->max (d->max is INFINITY when only finiteness bounds it),
 *   v < d->max_rate_frac * rate_hz when d->max_rate_frac > 0,
 *   v is a whole number for u8, u32 and enum entries (enums: 0 .. n_values - 1).
 */
#ifndef SATMD_CTL_PARAMS_H
#define SATMD_CTL_PARAMS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl_types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    CTL_PTYPE_FLOAT = 0, /* float */
    CTL_PTYPE_U8 = 1,    /* uint8_t */
    CTL_PTYPE_U32 = 2,   /* uint32_t */
    CTL_PTYPE_ENUM = 3   /* a C enum; values[] names each value */
} ctl_ptype_t;

/* Field order: the 4-byte members in pairs between the pointers and the two
 * bools side by side, so little padding is left (2 bytes with 64-bit pointers
 * and int-sized enums, 1 on the Cortex-M4F). The layout is in no wire format;
 * only ctl_params.c initialises it, by member name. */
typedef struct {
    const char *key;           /* canonical name = the ctl_config_t field name */
    const char *alias;         /* legacy name also accepted on input, or NULL */
    const char *unit;          /* "" when dimensionless */
    ctl_ptype_t type;
    uint32_t n_values;         /* number of values (enum), 0 otherwise */
    const char *const *values; /* enum value names, index = value; NULL otherwise */
    float def;                 /* default (enums: the index) */
    float min;                 /* lower bound */
    float max;                 /* upper bound, INFINITY when there is none */
    float max_rate_frac;       /* > 0: also v < max_rate_frac * rate_hz; 0: no such bound */
    bool min_exclusive;        /* true: v > min; false: v >= min */
    bool online;               /* may change while the loop runs (ctl_set_param) */
    ctl_param_t online_id;     /* CTL_P_* when online, CTL_P_COUNT otherwise */
    const char *help;          /* one line for humans */
    size_t offset;             /* offsetof(ctl_config_t, <key>) */
    size_t size;               /* sizeof that field */
} ctl_param_desc_t;

/* The table, in ctl_config_t field order (which is also the order in which
 * ctl_config_check() reports the first bad field). */
const ctl_param_desc_t *ctl_params_table(void);
size_t ctl_params_count(void);

/* The one walk over the table, for persistence (ctl_store: save, load, its
 * fingerprint) and telemetry (the server's change announcements over CAN and
 * LCM, --print-config): entry e->index into *e with its value (cfg's, delta's
 * waiting one over it; delta may be NULL, cfg NULL gives 0) and true; false
 * past the table (below). An iterator, not a callback: arm_budget.py refuses
 * indirect calls; inline, so that a walk without values calls nothing deeper.
 *   ctl_param_entry_t e = {0u, NULL, 0.0f};
 *   while (ctl_params_visit(cfg, delta, &e)) { ... e.index++; }  (the core: MISRA 14.2) */
typedef struct {
    uint32_t index; /* table index: the store's slot, the index on a bus */
    const ctl_param_desc_t *d;
    float value;
} ctl_param_entry_t;

/* The table index of d (an entry of the table), ctl_params_count() for NULL. */
uint32_t ctl_param_index(const ctl_param_desc_t *d);

/* By key or alias; NULL if none. The _n form compares the first len
 * characters of name (no terminator needed: "w_per_s=3" with len 7). */
const ctl_param_desc_t *ctl_param_find(const char *name);
const ctl_param_desc_t *ctl_param_find_n(const char *name, size_t len);

/* The online entry with this id; NULL for an unknown id. */
const ctl_param_desc_t *ctl_param_by_online_id(ctl_param_t id);

/* The field of cfg as float (integers and enums converted). */
float ctl_param_get(const ctl_config_t *cfg, const ctl_param_desc_t *d);

/* Store value into the field of cfg (converted to the field's type). Only
 * for values that pass ctl_param_check(). */
void ctl_param_put(ctl_config_t *cfg, const ctl_param_desc_t *d, float value);

/* CTL_OK if value is acceptable for d (see the top of this file), else
 * CTL_E_RANGE. rate_hz is the loop rate the rate-relative bound refers to;
 * pass 0 to leave that bound out (ctl_config_check applies it). */
ctl_status_t ctl_param_check(const ctl_param_desc_t *d, float value, float rate_hz);

/* Every entry of cfg in table order; on the first failure returns
 * CTL_E_CONFIG and stores the entry in *bad (if bad != NULL), else CTL_OK and
 * NULL. cfg must not be NULL. */
ctl_status_t ctl_params_check_config(const ctl_config_t *cfg, const ctl_param_desc_t **bad);

/* Online change into *delta: CTL_E_UNKNOWN for an id without an online
 * entry, CTL_E_RANGE for a value ctl_param_check() refuses (delta left
 * alone), else CTL_OK with the value waiting in delta (a value of the same id
 * waiting before is replaced). Used by ctl_set_param(). */
ctl_status_t ctl_params_request(ctl_param_delta_t *delta, ctl_param_t id, float value,
                                float rate_hz);

/* Every value waiting in delta into cfg (delta is left as it is). */
void ctl_params_apply(ctl_config_t *cfg, const ctl_param_delta_t *delta);

/* The value of entry d in cfg with the waiting changes of delta over it
 * (delta may be NULL: cfg's). */
float ctl_params_value(const ctl_config_t *cfg, const ctl_param_delta_t *delta,
                       const ctl_param_desc_t *d);

static inline bool ctl_params_visit(const ctl_config_t *cfg, const ctl_param_delta_t *delta,
                                    ctl_param_entry_t *e)
{
    const bool in = e->index < (uint32_t)ctl_params_count();
    if (in) {
        e->d = &ctl_params_table()[e->index];
        e->value = (cfg != NULL) ? ctl_params_value(cfg, delta, e->d) : 0.0f;
    }
    return in;
}

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_PARAMS_H */
