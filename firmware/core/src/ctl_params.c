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
#include "satmd/ctl_params.h"
#include "satmd/ctl_shape.h"

static const char *const k_sense_names[CTL_SENSE_COUNT] = {"ideal", "accel"};
static const char *const k_relvel_names[CTL_RELVEL_COUNT] = {"lvdt", "accel"};
static const char *const k_law_names[CTL_LAW_COUNT] = {"passive", "dbg", "vbg", "davbg"};

/* a field's offset and size; the compound literal is only the operand of sizeof */
#define FIELD(name) offsetof(ctl_config_t, name), sizeof(((ctl_config_t){0}).name)
#define OFFLINE false, CTL_P_COUNT
#define ONLINE(id) true, (id)

/* key, alias, unit, type, n_values, values, default, min, max, max_rate_frac,
 * min_exclusive, online, online id, help, field (the order of ctl_param_desc_t) */
static const ctl_param_desc_t k_table[] = {
    {"rate_hz", NULL, "Hz", CTL_PTYPE_FLOAT, 0u, NULL, 500.0f, 10.0f, 50000.0f, 0.0f, false,
     OFFLINE, "controller loop rate", FIELD(rate_hz)},
    {"sense", "sensing", "", CTL_PTYPE_ENUM, CTL_SENSE_COUNT, k_sense_names, (float)CTL_SENSE_ACCEL,
     0.0f, (float)CTL_SENSE_COUNT - 1.0f, 0.0f, false, OFFLINE,
     "ideal: x, x', x'-xa' given directly; accel: integrated from accelerometers / LVDT",
     FIELD(sense)},
    /* 3rd-order Butterworth at 1.5 Hz: HP_3/s^2 has a zero at DC, so a
     * constant accelerometer bias leaves no steady-state displacement error;
     * the phase lead it adds is ~2 fc/f rad (15.6 deg at 11 Hz, 7.5 deg at
     * 23 Hz, 4.9 deg at 35 Hz), the same on x and x' so DaVBG's signal keeps
     * its shape. See firmware/README.md for the trade-off. */
    {"hp_corner_hz", "hp_hz", "Hz", CTL_PTYPE_FLOAT, 0u, NULL, 1.5f, 0.0f, INFINITY, 0.1f, true,
     OFFLINE, "integrator high-pass corner (accel sensing)", FIELD(hp_corner_hz)},
    {"hp_order", NULL, "", CTL_PTYPE_U8, 0u, NULL, 3.0f, 2.0f, 4.0f, 0.0f, false, OFFLINE,
     "integrator Butterworth high-pass order", FIELD(hp_order)},
    {"relvel_src", "relvel", "", CTL_PTYPE_ENUM, CTL_RELVEL_COUNT, k_relvel_names,
     (float)CTL_RELVEL_LVDT, 0.0f, (float)CTL_RELVEL_COUNT - 1.0f, 0.0f, false, OFFLINE,
     "relative velocity source (accel sensing): LVDT derivative or integrated accel difference",
     FIELD(relvel_src)},
    {"relvel_lp_hz", NULL, "Hz", CTL_PTYPE_FLOAT, 0u, NULL, 100.0f, 0.0f, INFINITY, 0.45f, false,
     OFFLINE, "low-pass after the LVDT derivative; 0 = none", FIELD(relvel_lp_hz)},
    {"law", "algorithm", "", CTL_PTYPE_ENUM, CTL_LAW_COUNT, k_law_names, (float)CTL_LAW_DAVBG, 0.0f,
     (float)CTL_LAW_COUNT - 1.0f, 0.0f, false, ONLINE(CTL_P_LAW),
     "control law: constant command, displacement/velocity/displacement-and-velocity groundhook",
     FIELD(law)},
    {"w_per_s", "w", "1/s", CTL_PTYPE_FLOAT, 0u, NULL, 115.0f, 0.0f, 1.0e6f, 0.0f, false,
     ONLINE(CTL_P_W_PER_S), "DaVBG displacement weight: s = w x + x'", FIELD(w_per_s)},
    {"cmd_on_V", "cmd_on", "V", CTL_PTYPE_FLOAT, 0u, NULL, 10.0f, CTL_CMD_MIN_V, CTL_CMD_MAX_V,
     0.0f, false, ONLINE(CTL_P_CMD_ON_V), "command when ON", FIELD(cmd_on_V)},
    {"cmd_off_V", "cmd_off", "V", CTL_PTYPE_FLOAT, 0u, NULL, 0.0f, CTL_CMD_MIN_V, CTL_CMD_MAX_V,
     0.0f, false, ONLINE(CTL_P_CMD_OFF_V), "command when OFF", FIELD(cmd_off_V)},
    {"cmd_passive_V", "cmd_passive", "V", CTL_PTYPE_FLOAT, 0u, NULL, 5.0f, CTL_CMD_MIN_V,
     CTL_CMD_MAX_V, 0.0f, false, ONLINE(CTL_P_CMD_PASSIVE_V), "command of the passive law",
     FIELD(cmd_passive_V)},
    {"cmd_failsafe_V", "cmd_failsafe", "V", CTL_PTYPE_FLOAT, 0u, NULL, 5.0f, CTL_CMD_MIN_V,
     CTL_CMD_MAX_V, 0.0f, false, ONLINE(CTL_P_CMD_FAILSAFE_V), "command while inputs are stale",
     FIELD(cmd_failsafe_V)},
    {"stale_limit", NULL, "", CTL_PTYPE_U32, 0u, NULL, 5.0f, 1.0f, 1.0e6f, 0.0f, false, OFFLINE,
     "consecutive bad or missing samples before fail-safe", FIELD(stale_limit)},
    /* sensor classes of the rig (docs/physics.md, Sensors) with margin:
     * accelerometers +-50 m/s^2 (~5 g), LVDTs +-5 mm, velocities 1 m/s */
    {"accel_max_mps2", NULL, "m/s^2", CTL_PTYPE_FLOAT, 0u, NULL, 50.0f, 0.0f, INFINITY, 0.0f, true,
     OFFLINE, "|accel| above this is rejected", FIELD(accel_max_mps2)},
    {"disp_max_m", NULL, "m", CTL_PTYPE_FLOAT, 0u, NULL, 0.005f, 0.0f, INFINITY, 0.0f, true,
     OFFLINE, "|lvdt|, |disp| above this is rejected", FIELD(disp_max_m)},
    {"vel_max_mps", NULL, "m/s", CTL_PTYPE_FLOAT, 0u, NULL, 1.0f, 0.0f, INFINITY, 0.0f, true,
     OFFLINE, "|vel|, |relvel| above this is rejected (ideal sensing)", FIELD(vel_max_mps)},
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
    for (size_t i = 0u; i < N_PARAMS && first_bad == NULL; ++i) {
        const ctl_param_desc_t *d = &k_table[i];
        if (ctl_param_check(d, ctl_param_get(cfg, d), cfg->rate_hz) != CTL_OK) {
            first_bad = d;
        }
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

ctl_status_t ctl_params_request(ctl_config_t *pending, ctl_param_t id, float value, float rate_hz)
{
    const ctl_param_desc_t *d = ctl_param_by_online_id(id);
    if (d == NULL) {
        return CTL_E_UNKNOWN;
    }
    const ctl_status_t st = ctl_param_check(d, value, rate_hz);
    if (st == CTL_OK) {
        ctl_param_put(pending, d, value);
    }
    return st;
}

void ctl_params_apply_online(ctl_config_t *cfg, const ctl_config_t *pending)
{
    unsigned char *to = (unsigned char *)cfg;
    const unsigned char *from = (const unsigned char *)pending;
    for (size_t i = 0u; i < N_PARAMS; ++i) {
        const ctl_param_desc_t *d = &k_table[i];
        if (d->online) {
            copy_bytes(&to[d->offset], &from[d->offset], d->size);
        }
    }
}
