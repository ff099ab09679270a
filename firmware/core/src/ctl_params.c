/*
 * satmd firmware core: the parameter table and the functions driven by it
 * (defaults, configuration check, online parameter changes). See
 * satmd/ctl_params.h.
 */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_laws.h"
#include "satmd/ctl_params.h"
#include "satmd/ctl_shape.h"

static const char *const k_sense_names[CTL_SENSE_COUNT] = {"ideal", "accel"};
static const char *const k_relvel_names[CTL_RELVEL_COUNT] = {"lvdt", "accel"};
/* the laws' names from their table (ctl_laws.h), by id */
#define LAW_NAME_(id, name, ops) [(id)] = (name),
static const char *const k_law_names[CTL_LAW_COUNT] = {CTL_LAW_TABLE(LAW_NAME_)};
#undef LAW_NAME_
static const char *const k_rearm_names[CTL_REARM_COUNT] = {"auto", "manual"};

/* a field's size; the compound literal is only the operand of sizeof */
#define FIELD_SIZE(name) sizeof(((ctl_config_t){0}).name)
/* the entry of ctl_config_t's field name: its key, offset and size */
#define FIELD(name) .key = #name, .offset = offsetof(ctl_config_t, name), .size = FIELD_SIZE(name)
#define ONLINE(id) .online = true, .online_id = (id)
#define OFFLINE .online = false, .online_id = CTL_P_COUNT

/* Designated initialisers: a member left out is zero (no alias, no enum values,
 * no rate-relative bound, inclusive minimum). */
static const ctl_param_desc_t k_table[] = {
    {FIELD(rate_hz), .unit = "Hz", .type = CTL_PTYPE_FLOAT,
     .def = 500.0f, .min = 10.0f, .max = 50000.0f,
     OFFLINE, .help = "controller loop rate"},
    {FIELD(sense), .alias = "sensing", .unit = "",
     .type = CTL_PTYPE_ENUM, .n_values = CTL_SENSE_COUNT, .values = k_sense_names,
     .def = (float)CTL_SENSE_ACCEL, .min = 0.0f, .max = (float)CTL_SENSE_COUNT - 1.0f,
     OFFLINE, .help = "ideal: x, x', x'-xa' given directly; accel: integrated from accelerometers / LVDT"},
    /* 3rd-order Butterworth at 1.5 Hz: HP_3/s^2 has a zero at DC, so a
     * constant accelerometer bias leaves no steady-state displacement error;
     * the phase lead it adds is ~2 fc/f rad (15.6 deg at 11 Hz, 7.5 deg at
     * 23 Hz, 4.9 deg at 35 Hz), the same on x and x' so DaVBG's signal keeps
     * its shape. See firmware/README.md for the trade-off. */
    {FIELD(hp_corner_hz), .alias = "hp_hz", .unit = "Hz", .type = CTL_PTYPE_FLOAT,
     .def = 1.5f, .min = 0.0f, .max = INFINITY, .max_rate_frac = 0.1f, .min_exclusive = true,
     OFFLINE, .help = "integrator high-pass corner (accel sensing)"},
    {FIELD(hp_order), .unit = "", .type = CTL_PTYPE_U8,
     .def = 3.0f, .min = 2.0f, .max = 4.0f,
     OFFLINE, .help = "integrator Butterworth high-pass order"},
    {FIELD(relvel_src), .alias = "relvel", .unit = "",
     .type = CTL_PTYPE_ENUM, .n_values = CTL_RELVEL_COUNT, .values = k_relvel_names,
     .def = (float)CTL_RELVEL_LVDT, .min = 0.0f, .max = (float)CTL_RELVEL_COUNT - 1.0f,
     OFFLINE,
     .help = "relative velocity source (accel sensing): LVDT derivative or integrated accel difference"},
    {FIELD(relvel_lp_hz), .unit = "Hz", .type = CTL_PTYPE_FLOAT,
     .def = 100.0f, .min = 0.0f, .max = INFINITY, .max_rate_frac = 0.45f,
     OFFLINE, .help = "low-pass after the LVDT derivative; 0 = none"},
    {FIELD(law), .alias = "algorithm", .unit = "",
     .type = CTL_PTYPE_ENUM, .n_values = CTL_LAW_COUNT, .values = k_law_names,
     .def = (float)CTL_LAW_DAVBG, .min = 0.0f, .max = (float)CTL_LAW_COUNT - 1.0f,
     ONLINE(CTL_P_LAW),
     .help = "control law: constant command, displacement/velocity/displacement-and-velocity groundhook, auto (scheduled)"},
    {FIELD(w_per_s), .alias = "w", .unit = "1/s", .type = CTL_PTYPE_FLOAT,
     .def = 115.0f, .min = 0.0f, .max = 1.0e6f,
     ONLINE(CTL_P_W_PER_S), .help = "DaVBG displacement weight: s = w x + x'"},
    {FIELD(cmd_on_V), .alias = "cmd_on", .unit = "V", .type = CTL_PTYPE_FLOAT,
     .def = 10.0f, .min = CTL_CMD_MIN_V, .max = CTL_CMD_MAX_V,
     ONLINE(CTL_P_CMD_ON_V), .help = "command when ON"},
    {FIELD(cmd_off_V), .alias = "cmd_off", .unit = "V", .type = CTL_PTYPE_FLOAT,
     .def = 0.0f, .min = CTL_CMD_MIN_V, .max = CTL_CMD_MAX_V,
     ONLINE(CTL_P_CMD_OFF_V), .help = "command when OFF"},
    {FIELD(cmd_passive_V), .alias = "cmd_passive", .unit = "V", .type = CTL_PTYPE_FLOAT,
     .def = 5.0f, .min = CTL_CMD_MIN_V, .max = CTL_CMD_MAX_V,
     ONLINE(CTL_P_CMD_PASSIVE_V), .help = "command of the passive law"},
    {FIELD(cmd_failsafe_V), .alias = "cmd_failsafe", .unit = "V", .type = CTL_PTYPE_FLOAT,
     .def = 5.0f, .min = CTL_CMD_MIN_V, .max = CTL_CMD_MAX_V,
     ONLINE(CTL_P_CMD_FAILSAFE_V), .help = "command while inputs are stale"},
    {FIELD(stale_limit), .unit = "", .type = CTL_PTYPE_U32,
     .def = 5.0f, .min = 1.0f, .max = 1.0e6f,
     OFFLINE, .help = "consecutive bad or missing samples before fail-safe"},
    {FIELD(failsafe_rearm), .unit = "",
     .type = CTL_PTYPE_ENUM, .n_values = CTL_REARM_COUNT, .values = k_rearm_names,
     .def = (float)CTL_REARM_AUTO, .min = 0.0f, .max = (float)CTL_REARM_COUNT - 1.0f,
     OFFLINE, .help = "end of fail-safe: auto with the next usable sample, manual latched until a re-arm"},
    /* sensor classes of the rig (docs/physics.md, Sensors) with margin:
     * accelerometers +-50 m/s^2 (~5 g), LVDTs +-5 mm, velocities 1 m/s */
    {FIELD(accel_max_mps2), .unit = "m/s^2", .type = CTL_PTYPE_FLOAT,
     .def = 50.0f, .min = 0.0f, .max = 1.0e5f, .min_exclusive = true,
     OFFLINE, .help = "|accel| above this is rejected"},
    {FIELD(disp_max_m), .unit = "m", .type = CTL_PTYPE_FLOAT,
     .def = 0.005f, .min = 0.0f, .max = 1.0f, .min_exclusive = true,
     OFFLINE, .help = "|lvdt|, |disp| above this is rejected"},
    {FIELD(vel_max_mps), .unit = "m/s", .type = CTL_PTYPE_FLOAT,
     .def = 1.0f, .min = 0.0f, .max = 100.0f, .min_exclusive = true,
     OFFLINE, .help = "|vel|, |relvel| above this is rejected (ideal sensing)"},
    {FIELD(auto_f0_hz), .unit = "Hz", .type = CTL_PTYPE_FLOAT,
     .def = 23.0f, .min = 1.0f, .max = 1000.0f, .min_exclusive = true,
     OFFLINE, .help = "auto: nominal structure frequency (f_ref prior)"},
    {FIELD(auto_phi_lo_deg), .unit = "deg", .type = CTL_PTYPE_FLOAT,
     .def = 70.0f, .min = -179.0f, .max = 179.0f,
     ONLINE(CTL_P_AUTO_PHI_LO_DEG), .help = "auto: phase below the step"},
    {FIELD(auto_phi_hi_deg), .unit = "deg", .type = CTL_PTYPE_FLOAT,
     .def = -36.0f, .min = -179.0f, .max = 179.0f,
     ONLINE(CTL_P_AUTO_PHI_HI_DEG), .help = "auto: phase above the step"},
    {FIELD(auto_rc), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 1.0f, .min = 0.5f, .max = 2.0f,
     ONLINE(CTL_P_AUTO_RC), .help = "auto: centre of the step in r = f / f_ref"},
    {FIELD(auto_width), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 0.034f, .min = 0.0f, .max = 1.0f, .min_exclusive = true,
     ONLINE(CTL_P_AUTO_WIDTH), .help = "auto: width of the tanh step in r"},
    {FIELD(auto_slope_lo_deg), .unit = "deg", .type = CTL_PTYPE_FLOAT,
     .def = 0.0f, .min = -10000.0f, .max = 10000.0f,
     OFFLINE, .help = "auto: phase slope below the step"},
    {FIELD(auto_slope_hi_deg), .unit = "deg", .type = CTL_PTYPE_FLOAT,
     .def = 0.0f, .min = -10000.0f, .max = 10000.0f,
     OFFLINE, .help = "auto: phase slope above the step"},
    {FIELD(auto_w_max_per_s), .unit = "1/s", .type = CTL_PTYPE_FLOAT,
     .def = 2000.0f, .min = 0.0f, .max = 1.0e6f, .min_exclusive = true,
     OFFLINE, .help = "auto: |w| limit"},
    {FIELD(auto_lead_s), .unit = "s", .type = CTL_PTYPE_FLOAT,
     .def = 0.0f, .min = 0.0f, .max = 0.02f,
     OFFLINE, .help = "auto: sliding velocity predicted this far ahead"},
    {FIELD(auto_spread_max), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 1.0f, .min = 0.0f, .max = 1.0f, .min_exclusive = true,
     OFFLINE, .help = "auto: period spread (RMS) of a broadband excitation"},
    {FIELD(auto_phi_bb_deg), .unit = "deg", .type = CTL_PTYPE_FLOAT,
     .def = 6.0f, .min = -179.0f, .max = 179.0f,
     ONLINE(CTL_P_AUTO_PHI_BB_DEG), .help = "auto: phase for a broadband excitation"},
    {FIELD(auto_alpha), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 0.3f, .min = 0.0f, .max = 1.0f, .min_exclusive = true,
     OFFLINE, .help = "auto: frequency smoothing"},
    {FIELD(auto_min_amp_m), .unit = "m", .type = CTL_PTYPE_FLOAT,
     .def = 3.0e-6f, .min = 0.0f, .max = 1.0f,
     OFFLINE, .help = "auto: vibration threshold (displacement peak)"},
    {FIELD(auto_timeout_s), .unit = "s", .type = CTL_PTYPE_FLOAT,
     .def = 0.25f, .min = 0.0f, .max = 100.0f, .min_exclusive = true,
     OFFLINE, .help = "auto: no crossing this long: fixed w"},
    {FIELD(auto_adapt), .unit = "", .type = CTL_PTYPE_U8,
     .def = 1.0f, .min = 0.0f, .max = 1.0f,
     OFFLINE, .help = "auto: 1 = identify f_ref, adapt the schedule"},
    {FIELD(auto_lambda), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 0.998f, .min = 0.5f, .max = 1.0f, .min_exclusive = true,
     OFFLINE, .help = "auto: identification forgetting per period"},
    {FIELD(auto_adapt_tol), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 0.005f, .min = 0.0f, .max = 1.0f, .min_exclusive = true,
     OFFLINE, .help = "auto: identified stiffness used when known to this (rel.)"},
    {FIELD(auto_m_kg), .unit = "kg", .type = CTL_PTYPE_FLOAT,
     .def = 950.0f, .min = 0.0f, .max = 1.0e6f, .min_exclusive = true,
     OFFLINE, .help = "auto: primary mass (identification)"},
    {FIELD(auto_ma_kg), .unit = "kg", .type = CTL_PTYPE_FLOAT,
     .def = 28.5f, .min = 0.0f, .max = 1.0e6f,
     OFFLINE, .help = "auto: auxiliary mass (identification)"},
    {FIELD(auto_zeta), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 0.01f, .min = 0.0f, .max = 1.0f,
     OFFLINE, .help = "auto: primary damping ratio (identification)"},
    {FIELD(auto_detune_max), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 0.15f, .min = 0.0f, .max = 0.5f,
     OFFLINE, .help = "auto: limit of |f_ref / f0 - 1|"},
    {FIELD(auto_adapt_dead), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 0.01f, .min = 0.0f, .max = 0.5f,
     OFFLINE, .help = "auto: dead band of |f_ref / f0 - 1|"},
    {FIELD(auto_follow_lo), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 0.0f, .min = 0.0f, .max = 1.0f,
     OFFLINE, .help = "auto: fraction of a lower f_ref followed"},
    {FIELD(auto_g_lo_deg), .unit = "deg", .type = CTL_PTYPE_FLOAT,
     .def = 0.0f, .min = -1000.0f, .max = 1000.0f,
     OFFLINE, .help = "auto: phi_lo per unit off-tuning"},
    {FIELD(auto_g_hi_deg), .unit = "deg", .type = CTL_PTYPE_FLOAT,
     .def = 0.0f, .min = -1000.0f, .max = 1000.0f,
     OFFLINE, .help = "auto: phi_hi per unit off-tuning"},
    {FIELD(auto_g_rc), .unit = "", .type = CTL_PTYPE_FLOAT,
     .def = 0.0f, .min = -10.0f, .max = 10.0f,
     OFFLINE, .help = "auto: r_c per unit off-tuning"},
    /* last, so that the entries before keep their index on the CAN
     * configuration channel. 100 at 500 Hz = 0.2 s: a live channel changes
     * its reading within one period of any vibration above one ADC step peak to
     * peak (5 Hz and up at 100 samples), and with white noise above a step a
     * repeat has a probability of about step / (3.5 sigma) (16 bit over
     * +-50 m/s^2 with 0.005 m/s^2: 0.09, 100 in a row never); a stuck channel
     * is refused 0.2 s after it stopped (firmware/README.md, input checks) */
    {FIELD(stuck_limit), .unit = "", .type = CTL_PTYPE_U32,
     .def = 100.0f, .min = 0.0f, .max = 1.0e6f,
     OFFLINE,
     .help = "accel samples in a row equal to the one before that make a channel stuck (refused); 0 = off"},
};

#define N_PARAMS (sizeof k_table / sizeof k_table[0])

const ctl_param_desc_t *ctl_params_table(void)
{
    return k_table;
}

size_t ctl_params_count(void)
{
    return N_PARAMS;
}

uint32_t ctl_param_index(const ctl_param_desc_t *d)
{
    const size_t n = N_PARAMS;
    const ptrdiff_t at = (d != NULL) ? (d - k_table) : (ptrdiff_t)n;
    return (uint32_t)at;
}

/* name[0 .. len) equals the terminated string s */
static bool name_is(const char *name, size_t len, const char *s)
{
    if (s == NULL) {
        return false;
    }
    size_t i = 0u;
    while (i < len && s[i] != '\0' && s[i] == name[i]) {
        ++i;
    }
    return i == len && s[i] == '\0';
}

const ctl_param_desc_t *ctl_param_find_n(const char *name, size_t len)
{
    if (name == NULL) {
        return NULL;
    }
    for (size_t i = 0u; i < N_PARAMS; ++i) {
        if (name_is(name, len, k_table[i].key) || name_is(name, len, k_table[i].alias)) {
            return &k_table[i];
        }
    }
    return NULL;
}

const ctl_param_desc_t *ctl_param_find(const char *name)
{
    if (name == NULL) {
        return NULL;
    }
    size_t len = 0u;
    while (name[len] != '\0') {
        ++len;
    }
    return ctl_param_find_n(name, len);
}

const ctl_param_desc_t *ctl_param_by_online_id(ctl_param_t id)
{
    for (size_t i = 0u; i < N_PARAMS; ++i) {
        if (k_table[i].online && k_table[i].online_id == id) {
            return &k_table[i];
        }
    }
    return NULL;
}

/* ---- field access --------------------------------------------------------- */

static void copy_bytes(unsigned char *dst, const unsigned char *src, size_t n)
{
    for (size_t i = 0u; i < n; ++i) {
        dst[i] = src[i];
    }
}

/* Integer and enum fields by their size (an enum's size is the compiler's
 * choice). */
static uint32_t get_uint(const unsigned char *p, size_t size)
{
    if (size == sizeof(uint8_t)) {
        return p[0];
    }
    if (size == sizeof(uint16_t)) {
        uint16_t v;
        copy_bytes((unsigned char *)&v, p, sizeof v);
        return v;
    }
    uint32_t v;
    copy_bytes((unsigned char *)&v, p, sizeof v);
    return v;
}

static void put_uint(unsigned char *p, size_t size, uint32_t u)
{
    if (size == sizeof(uint8_t)) {
        p[0] = (unsigned char)u;
    } else if (size == sizeof(uint16_t)) {
        const uint16_t v = (uint16_t)u;
        copy_bytes(p, (const unsigned char *)&v, sizeof v);
    } else {
        copy_bytes(p, (const unsigned char *)&u, sizeof u);
    }
}

/* The field's bytes are addressed by index into the object's bytes. */
float ctl_param_get(const ctl_config_t *cfg, const ctl_param_desc_t *d)
{
    const unsigned char *bytes = (const unsigned char *)cfg;
    const unsigned char *p = &bytes[d->offset];
    if (d->type == CTL_PTYPE_FLOAT) {
        float v;
        copy_bytes((unsigned char *)&v, p, sizeof v);
        return v;
    }
    return (float)get_uint(p, d->size);
}

void ctl_param_put(ctl_config_t *cfg, const ctl_param_desc_t *d, float value)
{
    unsigned char *bytes = (unsigned char *)cfg;
    unsigned char *p = &bytes[d->offset];
    if (d->type == CTL_PTYPE_FLOAT) {
        copy_bytes(p, (const unsigned char *)&value, sizeof value);
    } else {
        put_uint(p, d->size, (uint32_t)value);
    }
}

/* ---- checks ----------------------------------------------------------------- */

/* v is a whole number (v finite); no libm call, the target links none */
static bool is_whole(float v)
{
    if (fabsf(v) >= 8388608.0f) {
        return true; /* from 2^23 on every float is whole */
    }
    return (float)(int32_t)v == v;
}

ctl_status_t ctl_param_check(const ctl_param_desc_t *d, float value, float rate_hz)
{
    bool ok = isfinite(value) && (d->min_exclusive ? value > d->min : value >= d->min) &&
              value <= d->max;
    if (ok && d->max_rate_frac > 0.0f && rate_hz > 0.0f) {
        ok = value < d->max_rate_frac * rate_hz;
    }
    if (ok && d->type != CTL_PTYPE_FLOAT) {
        ok = is_whole(value);
    }
    return ok ? CTL_OK : CTL_E_RANGE;
}

ctl_status_t ctl_params_check_config(const ctl_config_t *cfg, const ctl_param_desc_t **bad)
{
    const ctl_param_desc_t *first_bad = NULL;
    ctl_param_entry_t e = {0u, NULL, 0.0f};
    while ((first_bad == NULL) && ctl_params_visit(cfg, NULL, &e)) {
        first_bad = (ctl_param_check(e.d, e.value, cfg->rate_hz) != CTL_OK) ? e.d : NULL;
        e.index++;
    }
    if (bad != NULL) {
        *bad = first_bad;
    }
    return (first_bad == NULL) ? CTL_OK : CTL_E_CONFIG;
}

/* ---- the core functions driven by the table ----------------------------------- */

void ctl_config_default(ctl_config_t *cfg)
{
    for (size_t i = 0u; i < N_PARAMS; ++i) {
        ctl_param_put(cfg, &k_table[i], k_table[i].def);
    }
}

ctl_status_t ctl_config_check(const ctl_config_t *cfg, const char **field)
{
    const char *bad_name = "cfg";
    ctl_status_t st = CTL_E_CONFIG;
    if (cfg != NULL) {
        const ctl_param_desc_t *bad = NULL;
        st = ctl_params_check_config(cfg, &bad);
        bad_name = (bad != NULL) ? bad->key : NULL;
    }
    if (field != NULL) {
        *field = bad_name;
    }
    return st;
}

ctl_status_t ctl_params_request(ctl_param_delta_t *delta, ctl_param_t id, float value,
                                float rate_hz)
{
    const ctl_param_desc_t *d = ctl_param_by_online_id(id);
    if (d == NULL) {
        return CTL_E_UNKNOWN;
    }
    const ctl_status_t st = ctl_param_check(d, value, rate_hz);
    if (st == CTL_OK) {
        delta->value[id] = value;
        delta->mask |= 1u << (uint32_t)id;
    }
    return st;
}

static bool waiting(const ctl_param_delta_t *delta, const ctl_param_desc_t *d)
{
    return (delta != NULL) && d->online && ((delta->mask & (1u << (uint32_t)d->online_id)) != 0u);
}

void ctl_params_apply(ctl_config_t *cfg, const ctl_param_delta_t *delta)
{
    for (size_t i = 0u; i < N_PARAMS; ++i) {
        const ctl_param_desc_t *d = &k_table[i];
        if (waiting(delta, d)) {
            ctl_param_put(cfg, d, delta->value[d->online_id]);
        }
    }
}

float ctl_params_value(const ctl_config_t *cfg, const ctl_param_delta_t *delta,
                       const ctl_param_desc_t *d)
{
    return waiting(delta, d) ? delta->value[d->online_id] : ctl_param_get(cfg, d);
}
