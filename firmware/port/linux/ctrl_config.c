/* satmd-ctrl: ctl_config_t <-> "key=value" text. See ctrl_config.h. */
#include "ctrl_config.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef enum { K_FLOAT, K_U8, K_U32, K_SENSE, K_RELVEL, K_LAW } kind_t;

typedef struct {
    const char *key;
    kind_t kind;
    size_t off;
    const char *unit;
    const char *range; /* as ctl_config_check() enforces it (ctl.h) */
} field_t;

#define F(name, kind, unit, range) { #name, kind, offsetof(ctl_config_t, name), unit, range }
static const field_t k_fields[] = {
    F(rate_hz, K_FLOAT, "Hz", "10 .. 50000 Hz"),
    F(sense, K_SENSE, "", "ideal | accel"),
    F(hp_corner_hz, K_FLOAT, "Hz", "> 0 and < 0.1 rate_hz"),
    F(hp_order, K_U8, "", "2 .. 4"),
    F(relvel_src, K_RELVEL, "", "lvdt | accel"),
    F(relvel_lp_hz, K_FLOAT, "Hz", "0 (none) or < 0.45 rate_hz"),
    F(law, K_LAW, "", "passive | dbg | vbg | davbg"),
    F(w_per_s, K_FLOAT, "1/s", "0 .. 1e6 1/s"),
    F(cmd_on_V, K_FLOAT, "V", "0 .. 10 V"),
    F(cmd_off_V, K_FLOAT, "V", "0 .. 10 V"),
    F(cmd_passive_V, K_FLOAT, "V", "0 .. 10 V"),
    F(cmd_failsafe_V, K_FLOAT, "V", "0 .. 10 V"),
    F(stale_limit, K_U32, "", "1 .. 1000000"),
    F(accel_max_mps2, K_FLOAT, "m/s^2", "> 0 m/s^2"),
    F(disp_max_m, K_FLOAT, "m", "> 0 m"),
    F(vel_max_mps, K_FLOAT, "m/s", "> 0 m/s"),
};
#undef F
#define N_FIELDS (sizeof k_fields / sizeof k_fields[0])

static const char *const k_law_names[CTL_LAW_COUNT] = {"passive", "dbg", "vbg", "davbg"};
static const char *const k_sense_names[CTL_SENSE_COUNT] = {"ideal", "accel"};
static const char *const k_relvel_names[CTL_RELVEL_COUNT] = {"lvdt", "accel"};

const char *ctrl_law_name(int law)
{
    return (law >= 0 && law < CTL_LAW_COUNT) ? k_law_names[law] : "?";
}

static int parse_word(const char *text, const char *const *names, int n)
{
    for (int i = 0; i < n; i++) {
        if (strcmp(text, names[i]) == 0)
            return i;
    }
    char *end = NULL;
    errno = 0;
    long v = strtol(text, &end, 10);
    if (errno == 0 && end != text && *end == '\0' && v >= 0 && v < n)
        return (int)v;
    return -1;
}

int ctrl_law_parse(const char *text) { return parse_word(text, k_law_names, CTL_LAW_COUNT); }

static void join_names(char *buf, size_t len, const char *const *names, int n)
{
    buf[0] = '\0';
    for (int i = 0; i < n; i++) {
        strncat(buf, names[i], len - strlen(buf) - 1);
        if (i + 1 < n)
            strncat(buf, " | ", len - strlen(buf) - 1);
    }
}

static void list_keys(char *buf, size_t len)
{
    buf[0] = '\0';
    for (size_t i = 0; i < N_FIELDS; i++) {
        strncat(buf, k_fields[i].key, len - strlen(buf) - 1);
        if (i + 1 < N_FIELDS)
            strncat(buf, ", ", len - strlen(buf) - 1);
    }
}

int ctrl_config_set(ctl_config_t *cfg, const char *kv, char *err, size_t err_len)
{
    const char *eq = strchr(kv, '=');
    if (eq == NULL || eq == kv) {
        snprintf(err, err_len, "--set '%s': expected KEY=VALUE", kv);
        return -1;
    }
    char key[64];
    size_t klen = (size_t)(eq - kv);
    if (klen >= sizeof key)
        klen = sizeof key - 1;
    memcpy(key, kv, klen);
    key[klen] = '\0';
    const char *val = eq + 1;

    const field_t *f = NULL;
    for (size_t i = 0; i < N_FIELDS; i++) {
        if (strcmp(k_fields[i].key, key) == 0)
            f = &k_fields[i];
    }
    if (f == NULL) {
        char keys[512];
        list_keys(keys, sizeof keys);
        snprintf(err, err_len, "--set %s: unknown key '%s'; allowed: %s", kv, key, keys);
        return -1;
    }
    char *p = (char *)cfg + f->off;
    char *end = NULL;
    char names[128];
    int w;
    switch (f->kind) {
    case K_FLOAT: {
        errno = 0;
        float v = strtof(val, &end);
        if (errno != 0 || end == val || *end != '\0' || !isfinite(v)) {
            snprintf(err, err_len, "--set %s: '%s' is not a finite number [%s]", kv, val, f->unit);
            return -1;
        }
        memcpy(p, &v, sizeof v);
        break;
    }
    case K_U8:
    case K_U32: {
        errno = 0;
        unsigned long v = strtoul(val, &end, 10);
        unsigned long vmax = f->kind == K_U8 ? 255ul : 4294967295ul;
        if (errno != 0 || end == val || *end != '\0' || val[0] == '-' || v > vmax) {
            snprintf(err, err_len, "--set %s: '%s' is not an integer in 0 .. %lu", kv, val, vmax);
            return -1;
        }
        if (f->kind == K_U8) {
            uint8_t u = (uint8_t)v;
            memcpy(p, &u, sizeof u);
        } else {
            uint32_t u = (uint32_t)v;
            memcpy(p, &u, sizeof u);
        }
        break;
    }
    case K_SENSE:
    case K_RELVEL:
    case K_LAW: {
        const char *const *tab = f->kind == K_SENSE ? k_sense_names
                                 : f->kind == K_RELVEL ? k_relvel_names : k_law_names;
        int n = f->kind == K_SENSE ? CTL_SENSE_COUNT
                : f->kind == K_RELVEL ? CTL_RELVEL_COUNT : CTL_LAW_COUNT;
        w = parse_word(val, tab, n);
        if (w < 0) {
            join_names(names, sizeof names, tab, n);
            snprintf(err, err_len, "--set %s: unknown value '%s'; allowed: %s", kv, val, names);
            return -1;
        }
        if (f->kind == K_SENSE) {
            ctl_sense_t e = (ctl_sense_t)w;
            memcpy(p, &e, sizeof e);
        } else if (f->kind == K_RELVEL) {
            ctl_relvel_src_t e = (ctl_relvel_src_t)w;
            memcpy(p, &e, sizeof e);
        } else {
            ctl_law_t e = (ctl_law_t)w;
            memcpy(p, &e, sizeof e);
        }
        break;
    }
    }
    return 0;
}

void ctrl_config_print(FILE *out, const ctl_config_t *cfg)
{
    for (size_t i = 0; i < N_FIELDS; i++) {
        const field_t *f = &k_fields[i];
        const char *p = (const char *)cfg + f->off;
        switch (f->kind) {
        case K_FLOAT: {
            float v;
            memcpy(&v, p, sizeof v);
            fprintf(out, "%s=%.9g\n", f->key, (double)v);
            break;
        }
        case K_U8: {
            uint8_t v;
            memcpy(&v, p, sizeof v);
            fprintf(out, "%s=%u\n", f->key, (unsigned)v);
            break;
        }
        case K_U32: {
            uint32_t v;
            memcpy(&v, p, sizeof v);
            fprintf(out, "%s=%lu\n", f->key, (unsigned long)v);
            break;
        }
        case K_SENSE:
            fprintf(out, "%s=%s\n", f->key, k_sense_names[cfg->sense]);
            break;
        case K_RELVEL:
            fprintf(out, "%s=%s\n", f->key, k_relvel_names[cfg->relvel_src]);
            break;
        case K_LAW:
            fprintf(out, "%s=%s\n", f->key, k_law_names[cfg->law]);
            break;
        }
    }
}

int ctrl_config_describe(const ctl_config_t *cfg, const char *field, char *buf, size_t len)
{
    for (size_t i = 0; i < N_FIELDS; i++) {
        const field_t *f = &k_fields[i];
        if (field == NULL || strcmp(f->key, field) != 0)
            continue;
        char val[64] = "?";
        const char *p = (const char *)cfg + f->off;
        if (f->kind == K_FLOAT) {
            float v;
            memcpy(&v, p, sizeof v);
            snprintf(val, sizeof val, "%.9g", (double)v);
        } else if (f->kind == K_U8) {
            snprintf(val, sizeof val, "%u", (unsigned)*(const uint8_t *)p);
        } else if (f->kind == K_U32) {
            uint32_t v;
            memcpy(&v, p, sizeof v);
            snprintf(val, sizeof val, "%lu", (unsigned long)v);
        } else {
            int v;
            memcpy(&v, p, sizeof v);
            snprintf(val, sizeof val, "%d", v);
        }
        snprintf(buf, len, "%s=%s outside its range (allowed: %s)", f->key, val, f->range);
        return 0;
    }
    snprintf(buf, len, "field '%s' out of its range", field ? field : "?");
    return -1;
}
