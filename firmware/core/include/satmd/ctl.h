/*
 * satmd firmware core: the semi-active TMD controller.
 *
 * Pure C99. No clock, no I/O, no heap, no hidden globals: the caller owns a
 * ctl_t, initialises it once from a validated ctl_config_t and calls
 * ctl_step() once per loop period with the newest sample. Data flows
 *
 *   ctl_in_t (sensor sample) -> signal chain (HP integrators, LVDT derivative)
 *   -> control law (passive / DBG / VBG / DaVBG) -> command shaping (0..10 V)
 *   -> ctl_out_t
 *
 * Parameters that may change while the loop runs (law, w, command levels)
 * go through ctl_set_param(); they are range checked and take effect at the
 * next ctl_step(). Expected failures (NaN input, out-of-range value, missing
 * sample) return a status and are counted in ctl_counters_t; the output is
 * always a valid voltage.
 */
#ifndef SATMD_CTL_H
#define SATMD_CTL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl_filter.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- status ------------------------------------------------------------ */
typedef enum {
    CTL_OK = 0,
    CTL_E_CONFIG = 1,  /* configuration rejected by ctl_config_check() */
    CTL_E_RANGE = 2,   /* parameter value outside its range */
    CTL_E_UNKNOWN = 3, /* unknown parameter id */
    CTL_E_INPUT = 4,   /* sample rejected (NaN/Inf/out of range); output held */
    CTL_E_MISSING = 5, /* caller reported no new sample this period */
    CTL_E_STALE = 6    /* too many consecutive bad/missing samples: fail-safe */
} ctl_status_t;

/* Short stable name of a status ("ok", "config", "range", "unknown",
 * "input", "missing", "stale"; "?" for anything else), for logs/telemetry. */
const char *ctl_status_name(ctl_status_t st);

/* ---- enumerations ------------------------------------------------------- */
typedef enum {
    CTL_LAW_PASSIVE = 0, /* constant command cmd_passive_V */
    CTL_LAW_DBG = 1,     /* s = x */
    CTL_LAW_VBG = 2,     /* s = x' */
    CTL_LAW_DAVBG = 3,   /* s = w x + x' */
    CTL_LAW_COUNT = 4
} ctl_law_t;

typedef enum {
    /* caller supplies disp_m, vel_mps, relvel_mps directly (thesis reference
     * models: ideal noiseless sensors) */
    CTL_SENSE_IDEAL = 0,
    /* primary displacement and velocity integrated from accel_primary_mps2
     * through high-pass filters; relative velocity per relvel_src */
    CTL_SENSE_ACCEL = 1,
    CTL_SENSE_COUNT = 2
} ctl_sense_t;

typedef enum {
    CTL_RELVEL_LVDT = 0,  /* -d/dt lvdt_rel_m, low-pass filtered */
    CTL_RELVEL_ACCEL = 1, /* HP-integrated (accel_primary - accel_aux) */
    CTL_RELVEL_COUNT = 2
} ctl_relvel_src_t;

/* Gap filling (CTL_SENSE_ACCEL): bad or missing samples are never fed to the
 * filters; when the next good sample arrives after g - 1 bad ones, the
 * integrators are first stepped through the g - 1 missing instants with
 * values interpolated between the last good samples and this one (quadratic
 * through the two good samples before the gap and this one; linear if only
 * one is known), if g - 1 <= CTL_GAP_FILL_MAX (so a lost frame does not leave a lasting
 * integration error). Longer gaps resume without filling. */
#define CTL_GAP_FILL_MAX 8u

/* output flags (ctl_out_t.flags, also telemetry) */
#define CTL_F_ON 0x01u             /* damper requested ON */
#define CTL_F_INPUT_REJECTED 0x02u /* this step's sample was rejected */
#define CTL_F_MISSING 0x04u        /* this step had no new sample */
#define CTL_F_FAILSAFE 0x08u       /* output is cmd_failsafe_V */
#define CTL_F_PARAM_REJECTED 0x10u /* a parameter was rejected since last step */
#define CTL_F_PERIOD 0x20u         /* period_s deviates > 50 % from nominal */

/* ---- configuration (const after init; serialisable) -------------------- */
typedef struct {
    float rate_hz;               /* loop rate [Hz], 10 .. 50000 */
    ctl_sense_t sense;           /* input mode */
    float hp_corner_hz;          /* integrator high-pass corner [Hz], > 0, < 0.1 rate */
    uint8_t hp_order;            /* Butterworth high-pass order, 2 .. 4 */
    ctl_relvel_src_t relvel_src; /* relative velocity source (CTL_SENSE_ACCEL) */
    float relvel_lp_hz;          /* LP after LVDT derivative [Hz]; 0 = none; < 0.45 rate */
    ctl_law_t law;               /* initial law (online: CTL_P_LAW) */
    float w_per_s;               /* DaVBG displacement weight [1/s], 0 .. 1e6 */
    float cmd_on_V;              /* command when ON [V], 0 .. 10 */
    float cmd_off_V;             /* command when OFF [V], 0 .. 10 */
    float cmd_passive_V;         /* command of the passive law [V], 0 .. 10 */
    float cmd_failsafe_V;        /* command while inputs are stale [V], 0 .. 10 */
    uint32_t stale_limit;        /* consecutive bad/missing samples before fail-safe, 1 .. 1e6 */
    float accel_max_mps2;        /* |accel| above this is rejected [m/s^2], > 0 */
    float disp_max_m;            /* |lvdt|, |disp| above this is rejected [m], > 0 */
    float vel_max_mps;           /* |vel| above this is rejected (ideal mode) [m/s], > 0 */
} ctl_config_t;

/* Fill with the defaults: 500 Hz, CTL_SENSE_ACCEL, HP 3rd order at 1.5 Hz,
 * LVDT relative velocity with 100 Hz LP, DaVBG w = 115, ON 10 V, OFF 0 V,
 * passive 5 V, fail-safe 5 V, stale after 5 samples. */
void ctl_config_default(ctl_config_t *cfg);

/* Validate; on error returns CTL_E_CONFIG and, if field != NULL, stores a
 * static string naming the offending field (e.g. "hp_order"). */
ctl_status_t ctl_config_check(const ctl_config_t *cfg, const char **field);

/* ---- online parameters -------------------------------------------------- */
typedef enum {
    CTL_P_LAW = 0,          /* 0..3 (ctl_law_t) */
    CTL_P_W = 1,            /* [1/s] */
    CTL_P_CMD_ON = 2,       /* [V] */
    CTL_P_CMD_OFF = 3,      /* [V] */
    CTL_P_CMD_PASSIVE = 4,  /* [V] */
    CTL_P_CMD_FAILSAFE = 5, /* [V] */
    CTL_P_COUNT = 6
} ctl_param_t;

/* Names, units, ranges and the online ids of every parameter are in the
 * table of satmd/ctl_params.h (ctl_param_by_online_id). */

/* Compatibility for callers not yet moved to satmd/ctl_params.h: name is the
 * table key ("law", "w_per_s", "cmd_on_V", ...). NULL for an unknown id. */
typedef struct {
    const char *name;
    const char *unit;
    float min;
    float max;
} ctl_param_info_t;
const ctl_param_info_t *ctl_param_info(ctl_param_t id);

/* ---- sample in, command out -------------------------------------------- */
typedef struct {
    float period_s;           /* time since the previous step as seen by the port [s] */
    uint32_t seq;             /* sample sequence number (echoed in telemetry) */
    bool valid;               /* false: no new sample this period (counted, output held) */
    /* CTL_SENSE_ACCEL */
    float accel_primary_mps2; /* primary (table) acceleration [m/s^2] */
    float accel_aux_mps2;     /* auxiliary mass acceleration [m/s^2] */
    float lvdt_rel_m;         /* auxiliary relative to primary, xa - x [m] */
    /* CTL_SENSE_IDEAL */
    float disp_m;             /* primary displacement x [m] */
    float vel_mps;            /* primary velocity x' [m/s] */
    float relvel_mps;         /* damper sliding velocity x' - xa' [m/s] */
} ctl_in_t;

typedef struct {
    float cmd_V;          /* damper voltage command, always within [0, 10] V */
    uint32_t flags;       /* CTL_F_* */
    float disp_est_m;     /* primary displacement estimate [m] */
    float vel_est_mps;    /* primary velocity estimate [m/s] */
    float relvel_est_mps; /* sliding velocity estimate [m/s] */
    float s;              /* characteristic signal of the active law */
} ctl_out_t;

/* ---- counters (telemetry) ---------------------------------------------- */
typedef struct {
    uint32_t steps;           /* ctl_step calls */
    uint32_t rejected_nan;    /* samples with NaN/Inf */
    uint32_t rejected_range;  /* samples outside accel_max/disp_max/vel_max */
    uint32_t missing;         /* steps with valid == false */
    uint32_t failsafe_steps;  /* steps spent in fail-safe */
    uint32_t params_rejected; /* ctl_set_param() refusals */
    uint32_t params_accepted; /* ctl_set_param() acceptances */
    uint32_t period_faults;   /* period_s off nominal by > 50 % */
    uint32_t switches;        /* OFF->ON transitions */
} ctl_counters_t;

/* ---- the controller ------------------------------------------------------ */
typedef struct {
    ctl_config_t cfg;       /* as initialised; law/w/cmd_* track online changes */
    ctl_config_t pending;   /* online changes, applied at the next step */
    bool pending_dirty;
    /* signal chain */
    ctl_sos_t vel_filt;     /* accel -> velocity */
    ctl_sos_t disp_filt;    /* accel -> displacement */
    ctl_sos_t relvel_filt;  /* lvdt -> relative velocity, or rel accel -> rel velocity */
    float lvdt_prev_m;      /* last good lvdt_rel_m [m] */
    bool have_prev;         /* a good ACCEL-mode sample has been seen (lvdt_prev, accel_prev) */
    /* law */
    bool on;
    uint32_t bad_run;       /* consecutive bad/missing samples */
    ctl_out_t last;         /* last output (held on bad input) */
    ctl_counters_t counters;
    /* gap filling (CTL_GAP_FILL_MAX) */
    float accel_prev_mps2;  /* last good accel_primary [m/s^2] */
    float accel_aux_prev_mps2; /* last good accel_aux [m/s^2] */
    float accel_prev2_mps2; /* good accel_primary one period before accel_prev [m/s^2] */
    float accel_aux_prev2_mps2; /* same for accel_aux [m/s^2] */
    bool have_prev2;        /* accel_prev2 valid (no gap between it and accel_prev) */
    /* bookkeeping */
    float period_nom_s;     /* 1 / rate_hz */
    bool param_rejected_flag; /* a ctl_set_param() refusal not yet reported */
    ctl_status_t last_status; /* status of the last ctl_step() (telemetry) */
} ctl_t;

ctl_status_t ctl_init(ctl_t *ctl, const ctl_config_t *cfg);

/* Reset filter states and counters, keep configuration. */
void ctl_reset(ctl_t *ctl);

/* Request a parameter change; range checked now, applied at the next step. */
ctl_status_t ctl_set_param(ctl_t *ctl, ctl_param_t id, float value);

/* One loop period. Always writes a valid *out. */
ctl_status_t ctl_step(ctl_t *ctl, const ctl_in_t *in, ctl_out_t *out);

/* The switching rule (docs/physics.md, control laws), shared by every caller:
 * characteristic signal s of the law and whether the damper is ON
 * (s * relvel > 0). Passive returns s = 0, false. */
float ctl_law_signal(ctl_law_t law, float w_per_s, float disp_m, float vel_mps);
bool ctl_law_on(float s, float relvel_mps);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_H */
