/* Golden vectors through the firmware core; see golden.h. */
#include "golden.h"

#include <stdbool.h>
#include <string.h>

#include "satmd/can_codec.h"
#include "satmd/ctl_filter.h"
#include "recorded_rig.h"

/* ---- text output ---------------------------------------------------------- */

typedef struct {
    char buf[320];
    size_t n;
} line_t;

static void ln_str(line_t *l, const char *s)
{
    while ((*s != '\0') && (l->n < (sizeof l->buf - 2u))) {
        l->buf[l->n] = *s;
        l->n++;
        s++;
    }
}

static void ln_u32(line_t *l, uint32_t v)
{
    char tmp[11];
    size_t k = 0u;
    do {
        tmp[k] = (char)('0' + (int)(v % 10u));
        k++;
        v /= 10u;
    } while (v != 0u);
    while ((k > 0u) && (l->n < (sizeof l->buf - 2u))) {
        k--;
        l->buf[l->n] = tmp[k];
        l->n++;
    }
}

static void ln_hex(line_t *l, uint32_t v)
{
    static const char digits[] = "0123456789abcdef";
    char tmp[9];
    for (int i = 7; i >= 0; --i) {
        tmp[i] = digits[v & 0xFu];
        v >>= 4;
    }
    tmp[8] = '\0';
    ln_str(l, tmp);
}

static uint32_t f32_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* key=value with the float's bit pattern */
static void ln_kf(line_t *l, const char *key, float f)
{
    ln_str(l, " ");
    ln_str(l, key);
    ln_str(l, "=");
    ln_hex(l, f32_bits(f));
}

static void ln_ku(line_t *l, const char *key, uint32_t v)
{
    ln_str(l, " ");
    ln_str(l, key);
    ln_str(l, "=");
    ln_u32(l, v);
}

static void ln_emit(line_t *l, golden_write_fn write)
{
    l->buf[l->n] = '\n';
    l->n++;
    write(l->buf, l->n);
    l->n = 0u;
}

/* ---- FNV-1a over 32-bit words (by value: independent of byte order) -------- */

#define FNV_OFFSET 2166136261u
#define FNV_PRIME 16777619u

static uint32_t fnv_u32(uint32_t h, uint32_t w)
{
    for (int i = 0; i < 4; ++i) {
        h ^= (w >> (8 * i)) & 0xFFu;
        h *= FNV_PRIME;
    }
    return h;
}

static uint32_t fnv_f32(uint32_t h, float f) { return fnv_u32(h, f32_bits(f)); }

static uint32_t fnv_sos(uint32_t h, const ctl_sos_t *f)
{
    h = fnv_u32(h, f->n);
    h = fnv_f32(h, f->gain);
    for (uint8_t i = 0u; i < f->n; ++i) {
        const ctl_biquad_t *b = &f->sec[i];
        h = fnv_f32(h, b->b0);
        h = fnv_f32(h, b->b1);
        h = fnv_f32(h, b->b2);
        h = fnv_f32(h, b->a1);
        h = fnv_f32(h, b->a2);
    }
    return h;
}

/* ---- synthetic sensors ------------------------------------------------------ */

#define TWO_PI_F 6.28318530717958648f

static float rand_unit(golden_sig_t *g)
{
    /* xorshift32, mapped to [-1, 1) through an exact int -> float scaling */
    uint32_t x = g->rng;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    g->rng = x;
    const int32_t v = (int32_t)(x >> 8) - 8388608; /* 24 bits, centred */
    return (float)v * (1.0f / 8388608.0f);
}

void golden_sig_init(golden_sig_t *g, float rate_hz, float f0_hz, float f1_hz,
                     uint32_t steps, uint32_t seed)
{
    g->rate_hz = rate_hz;
    g->f_hz = f0_hz;
    g->df_hz = (steps > 1u) ? ((f1_hz - f0_hz) / (float)steps) : 0.0f;
    g->c = 1.0f;
    g->s = 0.0f;
    g->amp_m = 4.0e-4f;
    g->rel_amp_m = 1.2e-3f;
    /* relative motion lags by ~100 degrees: cos, sin of 1.745 rad */
    g->rel_cos = -0.17364818f;
    g->rel_sin = 0.98480775f;
    g->rng = (seed != 0u) ? seed : 1u;
    g->seq = 0u;
}

void golden_sig_next(golden_sig_t *g, ctl_in_t *in)
{
    const float w = TWO_PI_F * g->f_hz;      /* rad/s */
    const float d = w / g->rate_hz;         /* rad per step, < 0.4 */
    /* rotate the phasor by d (Taylor to d^5: plenty for a test signal) */
    const float d2 = d * d;
    const float sd = d * (1.0f - (d2 / 6.0f) * (1.0f - d2 / 20.0f));
    const float cd = 1.0f - (d2 / 2.0f) * (1.0f - d2 / 12.0f);
    const float c = g->c * cd - g->s * sd;
    const float s = g->s * cd + g->c * sd;
    /* renormalise against slow drift (one Newton step of 1/sqrt) */
    const float r2 = c * c + s * s;
    const float k = 1.5f - 0.5f * r2;
    g->c = c * k;
    g->s = s * k;

    /* primary: x = A sin, x' = A w cos, x'' = -A w^2 sin */
    const float x = g->amp_m * g->s;
    const float xd = g->amp_m * w * g->c;
    const float xdd = -g->amp_m * w * w * g->s;
    /* relative displacement xa - x = R sin(theta - phi) */
    const float sr = g->s * g->rel_cos - g->c * g->rel_sin;
    const float cr = g->c * g->rel_cos + g->s * g->rel_sin;
    const float rel = g->rel_amp_m * sr;
    const float reld = g->rel_amp_m * w * cr;
    const float reldd = -g->rel_amp_m * w * w * sr;

    memset(in, 0, sizeof *in);
    in->period_s = 1.0f / g->rate_hz;
    in->seq = g->seq;
    in->valid = true;
    in->accel_primary_mps2 = xdd + 0.02f * rand_unit(g);
    in->accel_aux_mps2 = (xdd + reldd) + 0.02f * rand_unit(g);
    in->lvdt_rel_m = rel + 2.0e-7f * rand_unit(g);
    in->disp_m = x;
    in->vel_mps = xd;
    in->relvel_mps = -reld; /* x' - xa' */

    g->seq++;
    g->f_hz += g->df_hz;
}

/* ---- vectors -------------------------------------------------------------- */

enum {
    EXP_SWITCHES = 1u << 0, /* the law switched the damper */
    EXP_CONST = 1u << 1,    /* command constant (passive) */
    EXP_FAILSAFE = 1u << 2, /* entered fail-safe and recovered */
    EXP_INPUT_REJ = 1u << 3, /* NaN, range and missing samples counted */
    EXP_PARAM = 1u << 4,    /* parameter changes: some accepted, some rejected */
    EXP_PERIOD = 1u << 5    /* period faults counted */
};

typedef struct {
    uint32_t hash_status; /* statuses of ctl_set_param calls */
    uint32_t n_rejected;
    uint32_t n_accepted;
} vec_log_t;

typedef struct {
    const char *name;
    void (*configure)(ctl_config_t *cfg);
    void (*perturb)(uint32_t k, ctl_t *ctl, ctl_in_t *in, vec_log_t *log);
    uint32_t steps;
    float f0_hz;
    float f1_hz;
    uint32_t seed;     /* synthetic source; 0 = the recorded rig sequence */
    uint32_t expect;
} vec_t;

/* one sample of the recorded rig sequence (16-bit counts -> SI) */
static void recorded_next(uint32_t k, ctl_in_t *in)
{
    const int16_t *r = rec_rig[k % REC_N];
    memset(in, 0, sizeof *in);
    in->period_s = 1.0f / REC_RATE_HZ;
    in->seq = k;
    in->valid = true;
    in->accel_primary_mps2 = (float)r[0] * REC_ACCEL_MPS2_PER_COUNT;
    in->accel_aux_mps2 = (float)r[1] * REC_ACCEL_MPS2_PER_COUNT;
    in->lvdt_rel_m = (float)r[2] * REC_LVDT_M_PER_COUNT;
}

static void cfg_ideal(ctl_config_t *c, ctl_law_t law)
{
    ctl_config_default(c);
    c->sense = CTL_SENSE_IDEAL;
    c->law = law;
}

static void cfg_ideal_passive(ctl_config_t *c) { cfg_ideal(c, CTL_LAW_PASSIVE); }
static void cfg_ideal_dbg(ctl_config_t *c) { cfg_ideal(c, CTL_LAW_DBG); }
static void cfg_ideal_vbg(ctl_config_t *c) { cfg_ideal(c, CTL_LAW_VBG); }
static void cfg_ideal_davbg(ctl_config_t *c) { cfg_ideal(c, CTL_LAW_DAVBG); }

/* the product chain: 500 Hz, HP3 at 1.5 Hz, LVDT derivative + 100 Hz LP */
static void cfg_accel_davbg(ctl_config_t *c) { ctl_config_default(c); }

static void cfg_accel_dbg_relacc(ctl_config_t *c)
{
    ctl_config_default(c);
    c->law = CTL_LAW_DBG;
    c->hp_order = 4u;
    c->hp_corner_hz = 2.0f;
    c->relvel_src = CTL_RELVEL_ACCEL;
}

static void cfg_accel_vbg_fast(ctl_config_t *c)
{
    ctl_config_default(c);
    c->law = CTL_LAW_VBG;
    c->rate_hz = 2000.0f;
    c->hp_order = 2u;
    c->hp_corner_hz = 0.8f;
    c->relvel_lp_hz = 0.0f;
    c->cmd_off_V = 1.5f;
}

static void cfg_accel_passive(ctl_config_t *c)
{
    ctl_config_default(c);
    c->law = CTL_LAW_PASSIVE;
    c->cmd_passive_V = 3.25f;
}

static void cfg_accel_vbg(ctl_config_t *c)
{
    ctl_config_default(c);
    c->law = CTL_LAW_VBG;
}

static void cfg_accel_w5000(ctl_config_t *c)
{
    ctl_config_default(c);
    c->w_per_s = 5000.0f;
}

static void log_param(vec_log_t *log, ctl_status_t st)
{
    log->hash_status = fnv_u32(log->hash_status, (uint32_t)st);
    if (st == CTL_OK) {
        log->n_accepted++;
    } else {
        log->n_rejected++;
    }
}

/* online w change 5000 -> 115 (the thesis's live demonstration), then a law
 * change and a new ON level, all while the loop runs */
static void perturb_w_change(uint32_t k, ctl_t *ctl, ctl_in_t *in, vec_log_t *log)
{
    (void)in;
    if (k == 1000u) {
        log_param(log, ctl_set_param(ctl, CTL_P_W, 115.0f));
    } else if (k == 1500u) {
        log_param(log, ctl_set_param(ctl, CTL_P_LAW, (float)CTL_LAW_VBG));
    } else if (k == 1750u) {
        log_param(log, ctl_set_param(ctl, CTL_P_CMD_ON, 8.0f));
    } else {
        /* nothing */
    }
}

/* out-of-range and malformed parameter requests between good ones */
static void perturb_param_reject(uint32_t k, ctl_t *ctl, ctl_in_t *in, vec_log_t *log)
{
    (void)in;
    float nan_f;
    const uint32_t nan_bits = 0x7FC00000u;
    memcpy(&nan_f, &nan_bits, sizeof nan_f);
    switch (k) {
    case 200u: log_param(log, ctl_set_param(ctl, CTL_P_W, -1.0f)); break;
    case 300u: log_param(log, ctl_set_param(ctl, CTL_P_W, nan_f)); break;
    case 400u: log_param(log, ctl_set_param(ctl, CTL_P_CMD_ON, 10.5f)); break;
    case 500u: log_param(log, ctl_set_param(ctl, CTL_P_LAW, 7.0f)); break;
    case 600u: log_param(log, ctl_set_param(ctl, (ctl_param_t)99, 1.0f)); break;
    case 700u: log_param(log, ctl_set_param(ctl, CTL_P_W, 40.0f)); break;
    case 800u: log_param(log, ctl_set_param(ctl, CTL_P_CMD_FAILSAFE, -0.1f)); break;
    case 900u: log_param(log, ctl_set_param(ctl, CTL_P_CMD_OFF, 0.5f)); break;
    default: break;
    }
}

/* missing samples past the stale limit, NaN/Inf and out-of-range samples,
 * a late period, then recovery */
static void perturb_stale(uint32_t k, ctl_t *ctl, ctl_in_t *in, vec_log_t *log)
{
    (void)ctl;
    (void)log;
    float bad;
    if ((k >= 300u) && (k < 320u)) {
        in->valid = false; /* 20 missing: > stale_limit 5 -> fail-safe */
    } else if ((k >= 500u) && (k < 503u)) {
        const uint32_t nan_bits = 0x7FC00000u;
        memcpy(&bad, &nan_bits, sizeof bad);
        in->accel_primary_mps2 = bad;
    } else if (k == 503u) {
        const uint32_t inf_bits = 0x7F800000u;
        memcpy(&bad, &inf_bits, sizeof bad);
        in->lvdt_rel_m = bad;
    } else if ((k >= 700u) && (k < 710u)) {
        in->accel_primary_mps2 = 1.0e6f; /* out of range, 10 in a row */
    } else if ((k >= 900u) && (k < 940u)) {
        in->valid = ((k % 2u) == 0u); /* intermittent: never stale */
    } else if (k == 1100u) {
        in->period_s = 3.0f * in->period_s; /* a late sample */
    } else {
        /* clean */
    }
}

static const vec_t vectors[] = {
    {"ideal_passive", cfg_ideal_passive, NULL, 1000u, 18.0f, 28.0f, 11u, EXP_CONST},
    {"ideal_dbg", cfg_ideal_dbg, NULL, 2000u, 15.0f, 30.0f, 12u, EXP_SWITCHES},
    {"ideal_vbg", cfg_ideal_vbg, NULL, 2000u, 15.0f, 30.0f, 13u, EXP_SWITCHES},
    {"ideal_davbg", cfg_ideal_davbg, NULL, 2000u, 15.0f, 30.0f, 14u, EXP_SWITCHES},
    {"accel_davbg_lvdt", cfg_accel_davbg, NULL, 3000u, 15.0f, 30.0f, 21u, EXP_SWITCHES},
    {"accel_dbg_relacc_hp4", cfg_accel_dbg_relacc, NULL, 3000u, 15.0f, 30.0f, 22u, EXP_SWITCHES},
    {"accel_vbg_2khz_hp2", cfg_accel_vbg_fast, NULL, 6000u, 15.0f, 30.0f, 23u, EXP_SWITCHES},
    {"accel_passive", cfg_accel_passive, NULL, 1000u, 20.0f, 25.0f, 24u, EXP_CONST},
    {"online_w_5000_to_115", cfg_accel_w5000, perturb_w_change, 2000u, 24.8f, 24.8f, 31u,
     EXP_SWITCHES | EXP_PARAM},
    {"param_rejection", cfg_accel_davbg, perturb_param_reject, 1000u, 23.0f, 23.0f, 32u,
     EXP_SWITCHES | EXP_PARAM},
    {"stale_failsafe", cfg_accel_davbg, perturb_stale, 1500u, 22.0f, 24.0f, 33u,
     EXP_SWITCHES | EXP_FAILSAFE | EXP_INPUT_REJ | EXP_PERIOD},
    /* the emulated rig's motion, recorded (recorded_rig.h) */
    {"recorded_rig_davbg", cfg_accel_davbg, NULL, REC_N, 0.0f, 0.0f, 0u, EXP_SWITCHES},
    {"recorded_rig_vbg", cfg_accel_vbg, NULL, REC_N, 0.0f, 0.0f, 0u, EXP_SWITCHES},
    {"recorded_rig_dbg_relacc", cfg_accel_dbg_relacc, NULL, REC_N, 0.0f, 0.0f, 0u,
     EXP_SWITCHES},
};

#define N_VECTORS (sizeof vectors / sizeof vectors[0])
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

static bool run_vector(const vec_t *v, golden_write_fn write)
{
    static ctl_t ctl; /* large: keep it off the stack */
    ctl_config_t cfg;
    line_t l = {{0}, 0u};

    v->configure(&cfg);
    const ctl_status_t st_init = ctl_init(&ctl, &cfg);
    if (st_init != CTL_OK) {
        ln_str(&l, "vec ");
        ln_str(&l, v->name);
        ln_ku(&l, "init_status", (uint32_t)st_init);
        ln_str(&l, " FAIL");
        ln_emit(&l, write);
        return false;
    }
    emit_sos(write, v->name, "vel", &ctl.vel_filt);
    emit_sos(write, v->name, "disp", &ctl.disp_filt);
    emit_sos(write, v->name, "relvel", &ctl.relvel_filt);

    golden_sig_t sig;
    golden_sig_init(&sig, cfg.rate_hz, v->f0_hz, v->f1_hz, v->steps, v->seed);
    vec_log_t log = {FNV_OFFSET, 0u, 0u};
    uint32_t h = FNV_OFFSET;
    uint32_t on_steps = 0u;
    bool cmd_const = true;
    bool all_in_range = true;
    float first_cmd = 0.0f;
    bool failsafe_seen = false;
    ctl_out_t out;
    memset(&out, 0, sizeof out);
    uint32_t insn_max = 0u;
    uint32_t insn_sum = 0u;

    for (uint32_t k = 0u; k < v->steps; ++k) {
        ctl_in_t in;
        if (v->seed == 0u) {
            recorded_next(k, &in);
        } else {
            golden_sig_next(&sig, &in);
        }
        if (v->perturb != NULL) {
            v->perturb(k, &ctl, &in, &log);
        }
        ctl_status_t st;
        if (step_meter != NULL) {
            const uint32_t t0 = step_meter->start();
            st = ctl_step(&ctl, &in, &out);
            const uint32_t n = step_meter->insns_since(t0);
            insn_max = (n > insn_max) ? n : insn_max;
            insn_sum += n;
        } else {
            st = ctl_step(&ctl, &in, &out);
        }
        h = fnv_u32(h, (uint32_t)st);
        h = fnv_f32(h, out.cmd_V);
        h = fnv_u32(h, out.flags);
        h = fnv_f32(h, out.disp_est_m);
        h = fnv_f32(h, out.vel_est_mps);
        h = fnv_f32(h, out.relvel_est_mps);
        h = fnv_f32(h, out.s);
        if ((out.flags & CTL_F_ON) != 0u) {
            on_steps++;
        }
        if ((out.flags & CTL_F_FAILSAFE) != 0u) {
            failsafe_seen = true;
        }
        if (k == 0u) {
            first_cmd = out.cmd_V;
        } else if (f32_bits(out.cmd_V) != f32_bits(first_cmd)) {
            cmd_const = false;
        } else {
            /* unchanged */
        }
        if (!((out.cmd_V >= 0.0f) && (out.cmd_V <= 10.0f))) {
            all_in_range = false;
        }
        if (((k + 1u) % ROW_EVERY) == 0u) {
            ln_str(&l, "row ");
            ln_str(&l, v->name);
            ln_ku(&l, "k", k);
            ln_ku(&l, "st", (uint32_t)st);
            ln_kf(&l, "cmd", out.cmd_V);
            ln_ku(&l, "flags", out.flags);
            ln_kf(&l, "disp", out.disp_est_m);
            ln_kf(&l, "vel", out.vel_est_mps);
            ln_kf(&l, "relvel", out.relvel_est_mps);
            ln_kf(&l, "s", out.s);
            ln_emit(&l, write);
        }
    }

    const ctl_counters_t *c = &ctl.counters;
    ln_str(&l, "vec ");
    ln_str(&l, v->name);
    ln_ku(&l, "steps", c->steps);
    ln_str(&l, " hash=");
    ln_hex(&l, h);
    ln_ku(&l, "on", on_steps);
    ln_ku(&l, "switches", c->switches);
    ln_ku(&l, "failsafe", c->failsafe_steps);
    ln_ku(&l, "nan", c->rejected_nan);
    ln_ku(&l, "range", c->rejected_range);
    ln_ku(&l, "missing", c->missing);
    ln_ku(&l, "period", c->period_faults);
    ln_ku(&l, "p_ok", c->params_accepted);
    ln_ku(&l, "p_rej", c->params_rejected);
    ln_str(&l, " p_hash=");
    ln_hex(&l, log.hash_status);
    ln_kf(&l, "cmd_last", out.cmd_V);
    ln_ku(&l, "flags_last", out.flags);

    bool ok = all_in_range && (c->steps == v->steps);
    if ((v->expect & EXP_SWITCHES) != 0u) {
        ok = ok && (c->switches > 0u) && (on_steps > 0u) && !cmd_const;
    }
    if ((v->expect & EXP_CONST) != 0u) {
        ok = ok && cmd_const && (c->switches == 0u);
    }
    if ((v->expect & EXP_FAILSAFE) != 0u) {
        ok = ok && failsafe_seen && (c->failsafe_steps > 0u) &&
             ((out.flags & CTL_F_FAILSAFE) == 0u);
    }
    if ((v->expect & EXP_INPUT_REJ) != 0u) {
        ok = ok && (c->rejected_nan > 0u) && (c->rejected_range > 0u) && (c->missing > 0u);
    }
    if ((v->expect & EXP_PARAM) != 0u) {
        ok = ok && (c->params_accepted == log.n_accepted) &&
             (c->params_rejected == log.n_rejected) && (log.n_accepted > 0u);
    }
    if ((v->expect & EXP_PERIOD) != 0u) {
        ok = ok && (c->period_faults > 0u);
    }
    ln_str(&l, ok ? " ok" : " FAIL");
    ln_emit(&l, write);
    if (step_meter != NULL) {
        ln_str(&l, "#insn ");
        ln_str(&l, v->name);
        ln_ku(&l, "steps", v->steps);
        ln_ku(&l, "mean", (insn_sum + v->steps / 2u) / v->steps);
        ln_ku(&l, "max", insn_max);
        ln_emit(&l, write);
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

/* The CAN codec on the same signals: scaling and rounding (float), E2E CRC,
 * receiver checks. Hashes every encoded byte and every decoded value. */
static float f32_from_bits(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static uint32_t fnv_frame(uint32_t h, const canc_frame_t *f)
{
    h = fnv_u32(h, f->id);
    h = fnv_u32(h, f->dlc);
    for (size_t i = 0u; i < 8u; ++i) {
        h = fnv_u32(h, f->data[i]);
    }
    return h;
}

static bool run_can_codec(golden_write_fn write)
{
    golden_sig_t sig;
    golden_sig_init(&sig, 500.0f, 15.0f, 30.0f, 1000u, 41u);
    canc_rx_t rx;
    canc_rx_init(&rx, 3u);
    canc_sample_rx_t srx;
    canc_sample_init(&srx);
    uint32_t h_tx = FNV_OFFSET;
    uint32_t h_rx = FNV_OFFSET;
    uint32_t n_frames = 0u;
    uint32_t n_samples = 0u;
    for (uint32_t k = 0u; k < 1000u; ++k) {
        ctl_in_t in;
        golden_sig_next(&sig, &in);
        canc_sample_t smp;
        memset(&smp, 0, sizeof smp);
        smp.seq = in.seq;
        smp.have = 0x7u;
        smp.accel.accel_primary_mps2 = in.accel_primary_mps2;
        smp.accel.accel_aux_mps2 = in.accel_aux_mps2;
        smp.lvdt.lvdt_primary_m = in.disp_m;
        smp.lvdt.lvdt_rel_m = in.lvdt_rel_m;
        smp.exc.accel_shaker_mps2 = 40.0f * in.accel_primary_mps2;
        smp.exc.force_N = 2.943f * smp.exc.accel_shaker_mps2;
        canc_frame_t fr[4];
        h_tx = fnv_u32(h_tx, (uint32_t)canc_encode_sample(&smp, fr));
        for (size_t i = 0u; i < 4u; ++i) {
            if ((k % 97u) == 5u && i == 1u) {
                fr[i].data[3] ^= 0x10u; /* a corrupted frame now and then */
            }
            h_tx = fnv_frame(h_tx, &fr[i]);
            n_frames++;
            canc_msg_data_t m;
            const canc_status_t st = canc_rx_accept(&rx, &fr[i], &m);
            h_rx = fnv_u32(h_rx, (uint32_t)st);
            canc_sample_t got;
            if ((st == CANC_OK) && canc_sample_feed(&srx, &m, &got)) {
                n_samples++;
                h_rx = fnv_u32(h_rx, got.seq);
                h_rx = fnv_u32(h_rx, got.have);
                h_rx = fnv_f32(h_rx, got.accel.accel_primary_mps2);
                h_rx = fnv_f32(h_rx, got.accel.accel_aux_mps2);
                h_rx = fnv_f32(h_rx, got.lvdt.lvdt_primary_m);
                h_rx = fnv_f32(h_rx, got.lvdt.lvdt_rel_m);
                h_rx = fnv_f32(h_rx, got.exc.accel_shaker_mps2);
                h_rx = fnv_f32(h_rx, got.exc.force_N);
            }
        }
    }
    /* edge values of the damper command: limits, half steps, out of range,
     * NaN and Inf (sent as INVALID) */
    static const uint32_t cmd_bits[] = {
        0xBF800000u, /* -1 */ 0x00000000u, 0x3A03126Fu, /* 0.0005 */
        0x3AC49BA6u, /* 0.0015 */ 0x411FFEF9u, /* 9.9995 */ 0x41200000u, /* 10 */
        0x41300000u, /* 11 */ 0x7FC00000u, /* NaN */ 0x7F800000u, /* Inf */
        0x80000000u, /* -0 */ 0x00000001u, /* denormal */
    };
    uint32_t h_edge = FNV_OFFSET;
    for (size_t i = 0u; i < (sizeof cmd_bits / sizeof cmd_bits[0]); ++i) {
        canc_msg_data_t m;
        memset(&m, 0, sizeof m);
        m.msg = CANC_MSG_CTRL_CMD;
        m.counter = (uint8_t)i;
        m.u.cmd.cmd_V = f32_from_bits(cmd_bits[i]);
        m.u.cmd.seq = 0xABCDEFu;
        canc_frame_t f;
        h_edge = fnv_u32(h_edge, (uint32_t)canc_encode(&m, &f));
        h_edge = fnv_frame(h_edge, &f);
        canc_msg_data_t back;
        h_edge = fnv_u32(h_edge, (uint32_t)canc_decode(&f, &back));
        h_edge = fnv_f32(h_edge, back.u.cmd.cmd_V);
    }
    const canc_rx_counters_t *c = &rx.counters;
    line_t l = {{0}, 0u};
    ln_str(&l, "can frames=");
    ln_u32(&l, n_frames);
    ln_ku(&l, "samples", n_samples);
    ln_str(&l, " tx_hash=");
    ln_hex(&l, h_tx);
    ln_str(&l, " rx_hash=");
    ln_hex(&l, h_rx);
    ln_str(&l, " edge_hash=");
    ln_hex(&l, h_edge);
    ln_ku(&l, "rx_ok", c->rx_ok);
    ln_ku(&l, "rx_crc", c->rx_crc);
    ln_ku(&l, "rx_lost", c->rx_lost);
    ln_ku(&l, "incomplete", srx.incomplete);
    const bool ok = (c->rx_crc > 0u) && (c->rx_ok + c->rx_crc == n_frames) &&
                    (n_samples == 1000u) && (srx.incomplete > 0u);
    ln_str(&l, ok ? " ok" : " FAIL");
    ln_emit(&l, write);
    return ok;
}

int golden_run_all(golden_write_fn write)
{
    int failures = 0;
    line_t l = {{0}, 0u};
    ln_str(&l, "golden satmd-core vectors=");
    ln_u32(&l, (uint32_t)N_VECTORS);
    ln_emit(&l, write);

    run_filter_designs(write);
    if (!run_config_rejection(write)) {
        failures++;
    }
    if (!run_can_codec(write)) {
        failures++;
    }
    if (!golden_run_app(write)) {
        failures++;
    }
    for (size_t i = 0u; i < N_VECTORS; ++i) {
        if (!run_vector(&vectors[i], write)) {
            failures++;
        }
    }
    ln_str(&l, "end failures=");
    ln_u32(&l, (uint32_t)failures);
    ln_emit(&l, write);
    return failures;
}
