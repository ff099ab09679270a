/*
 * satmd firmware core: the types every part of the controller shares
 * (status, enumerations, configuration, sample in, command out, counters).
 * The contract is described in satmd/ctl.h.
 */
#ifndef SATMD_CTL_TYPES_H
#define SATMD_CTL_TYPES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- status ------------------------------------------------------------ */
typedef enum {
    CTL_OK = 0,
    CTL_E_CONFIG = 1,  /* configuration rejected by ctl_config_check() */
    CTL_E_RANGE = 2,   /* parameter value outside its range */
    CTL_E_UNKNOWN = 3, /* unknown parameter id */
    CTL_E_INPUT = 4,   /* sample rejected (NaN/Inf/out of range/stuck); output held */
    CTL_E_MISSING = 5, /* caller reported no new sample this period */
    CTL_E_STALE = 6    /* too many consecutive bad/missing samples: fail-safe */
} ctl_status_t;

/* ---- enumerations ------------------------------------------------------- */
typedef enum {
    CTL_LAW_PASSIVE = 0, /* constant command cmd_passive_V */
    CTL_LAW_DBG = 1,     /* s = x */
    CTL_LAW_VBG = 2,     /* s = x' */
    CTL_LAW_DAVBG = 3,   /* s = w x + x' */
    CTL_LAW_AUTO = 4,    /* s = w x + x', w scheduled on the estimated frequency (ctl_auto.h) */
    CTL_LAW_COUNT = 5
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

/* What ends the fail-safe state once the inputs are usable again. */
typedef enum {
    CTL_REARM_AUTO = 0,   /* the next usable sample (the loop resumes by itself) */
    CTL_REARM_MANUAL = 1, /* latched: only ctl_rearm() (an operator) ends it */
    CTL_REARM_COUNT = 2
} ctl_rearm_t;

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
#define CTL_F_LATCHED 0x40u        /* fail-safe latched (failsafe_rearm manual): held until ctl_rearm() */

/* ---- configuration (serialisable). Names, units, defaults and the range of
 * every field: the parameter table, ctl_params.c (satmd/ctl_params.h). ---- */
typedef struct {
    float rate_hz;               /* loop rate [Hz] */
    ctl_sense_t sense;           /* input mode */
    float hp_corner_hz;          /* integrator high-pass corner [Hz] */
    uint8_t hp_order;            /* Butterworth high-pass order */
    ctl_relvel_src_t relvel_src; /* relative velocity source (CTL_SENSE_ACCEL) */
    float relvel_lp_hz;          /* LP after LVDT derivative [Hz]; 0 = none */
    ctl_law_t law;               /* initial law (online: CTL_P_LAW) */
    float w_per_s;               /* DaVBG displacement weight [1/s] */
    float cmd_on_V;              /* command when ON [V] */
    float cmd_off_V;             /* command when OFF [V] */
    float cmd_passive_V;         /* command of the passive law [V] */
    float cmd_failsafe_V;        /* command while inputs are stale [V] */
    uint32_t stale_limit;        /* consecutive bad/missing samples before fail-safe */
    ctl_rearm_t failsafe_rearm;  /* auto: resume with usable samples; manual: latched */
    float accel_max_mps2;        /* |accel| above this is rejected [m/s^2] */
    float disp_max_m;            /* |lvdt|, |disp| above this is rejected [m] */
    float vel_max_mps;           /* |vel| above this is rejected (ideal mode) [m/s] */
    /* the automatic law (ctl_auto.h) */
    float auto_f0_hz;            /* nominal structure frequency [Hz] */
    float auto_phi_lo_deg;       /* phase below the step [deg] */
    float auto_phi_hi_deg;       /* phase above the step [deg] */
    float auto_rc;               /* centre of the step, r = f / f_ref */
    float auto_width;            /* width of the step in r */
    float auto_slope_lo_deg;     /* phase slope below the step [deg per unit r] */
    float auto_slope_hi_deg;     /* phase slope above the step [deg per unit r] */
    float auto_w_max_per_s;      /* |w| limit [1/s] */
    float auto_lead_s;           /* sliding velocity predicted this far ahead [s] */
    float auto_spread_max;       /* period spread (RMS, relative) of a broadband excitation */
    float auto_phi_bb_deg;       /* phase for a broadband excitation [deg] */
    float auto_alpha;            /* frequency smoothing per half period */
    float auto_min_amp_m;        /* vibration threshold [m] */
    float auto_timeout_s;        /* no crossing for this long: fallback w [s] */
    uint8_t auto_adapt;          /* 1: identify f_ref and adapt the schedule */
    float auto_lambda;           /* identification forgetting per half period */
    float auto_adapt_tol;        /* relative standard error of k for a fit to count */
    float auto_m_kg;             /* primary mass for the identification [kg] */
    float auto_ma_kg;            /* auxiliary mass for the identification [kg] */
    float auto_zeta;             /* primary damping ratio for the identification */
    float auto_detune_max;       /* |f_ref / f0 - 1| limit */
    float auto_adapt_dead;       /* identified |f_ref / f0 - 1| below this is not acted on */
    float auto_follow_lo;        /* fraction of a lower f_ref the schedule follows */
    float auto_g_lo_deg;         /* phi_lo change per unit off-tuning [deg] */
    float auto_g_hi_deg;         /* phi_hi change per unit off-tuning [deg] */
    float auto_g_rc;             /* r_c change per unit off-tuning */
    uint32_t stuck_limit;        /* accel samples in a row equal to the one before: failed; 0 = off */
} ctl_config_t;

/* ---- online parameters (ids of the table entries that may change online;
 * the numbers are on the wire) --------------------------------------------- */
typedef enum {
    CTL_P_LAW = 0, /* ctl_law_t */
    CTL_P_W_PER_S = 1,
    CTL_P_CMD_ON_V = 2,
    CTL_P_CMD_OFF_V = 3,
    CTL_P_CMD_PASSIVE_V = 4,
    CTL_P_CMD_FAILSAFE_V = 5,
    /* the automatic law's schedule (ctl_auto.h) */
    CTL_P_AUTO_PHI_LO_DEG = 6,
    CTL_P_AUTO_PHI_HI_DEG = 7,
    CTL_P_AUTO_RC = 8,
    CTL_P_AUTO_WIDTH = 9,
    CTL_P_AUTO_PHI_BB_DEG = 10,
    CTL_P_COUNT = 11
} ctl_param_t;

/* Online changes accepted (ctl_set_param) and not yet in force: the value of
 * each online id whose bit is set in mask. The controller applies them to its
 * configuration at the start of the next step; several requests before one
 * step apply together, the last value of each wins. */
typedef struct {
    uint32_t mask;            /* bit 1 << id: a value of that id waits */
    float value[CTL_P_COUNT]; /* the accepted value of each waiting id */
} ctl_param_delta_t;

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
    uint32_t period_faults;   /* period_s off nominal by > 50 % */
    uint32_t switches;        /* OFF->ON transitions */
    uint32_t rejected_stuck;  /* accel samples rejected as a stuck channel (stuck_limit) */
} ctl_counters_t;

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_TYPES_H */
