/* satmd host side: controller parameters <-> text. See satmd/param_text.h. */
#include "satmd/param_text.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

/* ---- small helpers ----------------------------------------------------------- */

/* text is one or more decimal digits and nothing else */
static bool all_digits(const char *text)
{
    if (text[0] == '\0') {
        return false;
    }
    for (const char *p = text; *p != '\0'; ++p) {
        if (*p < '0' || *p > '9') {
            return false;
        }
    }
    return true;
}

/* strict unsigned decimal that fits 32 bits */
static bool parse_u32(const char *text, uint32_t *out)
{
    if (!all_digits(text)) {
        return false;
    }
    errno = 0;
    const unsigned long long v = strtoull(text, NULL, 10);
    if (errno != 0 || v > 4294967295ull) {
        return false;
    }
    *out = (uint32_t)v;
    return true;
}

/* JSON numbers: whole numbers in full, others with the fewest %g digits
 * that read back as the same float */
static void shortest_float(float v, char *buf, size_t len)
{
    if (fabsf(v) < 1.0e9f && floorf(v) == v) {
        snprintf(buf, len, "%.0f", (double)v);
        return;
    }
    for (int prec = 1; prec <= 9; ++prec) {
        snprintf(buf, len, "%.*g", prec, (double)v);
        if (strtof(buf, NULL) == v) {
            return;
        }
    }
}

static void append(char *buf, size_t len, const char *s)
{
    const size_t used = strlen(buf);
    if (used + 1u < len) {
        strncat(buf, s, len - used - 1u);
    }
}

static void with_unit(char *buf, size_t len, const char *text, const char *unit)
{
    append(buf, len, text);
    if (unit[0] != '\0') {
        append(buf, len, " ");
        append(buf, len, unit);
    }
}

/* ---- enums ---------------------------------------------------------------------- */

const char *satmd_param_enum_name(const ctl_param_desc_t *d, uint32_t index)
{
    if (d == NULL || d->type != CTL_PTYPE_ENUM || index >= d->n_values) {
        return "?";
    }
    return d->values[index];
}

int satmd_param_enum_index(const ctl_param_desc_t *d, const char *text)
{
    if (d == NULL || d->type != CTL_PTYPE_ENUM) {
        return -1;
    }
    for (uint32_t i = 0u; i < d->n_values; ++i) {
        if (strcmp(text, d->values[i]) == 0) {
            return (int)i;
        }
    }
    uint32_t v = 0u;
    if (parse_u32(text, &v) && v < d->n_values) {
        return (int)v;
    }
    return -1;
}

/* ---- range text ----------------------------------------------------------------- */

void satmd_param_enum_list(const ctl_param_desc_t *d, const char *sep, char *buf, size_t len)
{
    buf[0] = '\0';
    if (d->type != CTL_PTYPE_ENUM) {
        return;
    }
    for (uint32_t i = 0u; i < d->n_values; ++i) {
        append(buf, len, d->values[i]);
        append(buf, len, (i + 1u < d->n_values) ? sep : "");
    }
}

void satmd_param_range_text(const ctl_param_desc_t *d, char *buf, size_t len)
{
    char num[64];
    buf[0] = '\0';
    if (d->type == CTL_PTYPE_ENUM) {
        satmd_param_enum_list(d, ", ", buf, len);
        snprintf(num, sizeof num, " (or 0 .. %lu)", (unsigned long)(d->n_values - 1u));
        append(buf, len, num);
    } else if (isfinite(d->max)) {
        snprintf(num, sizeof num, "%s%g .. %g", d->min_exclusive ? "> " : "", (double)d->min,
                 (double)d->max);
        with_unit(buf, len, num, d->unit);
    } else {
        snprintf(num, sizeof num, "%s %g", d->min_exclusive ? ">" : ">=", (double)d->min);
        with_unit(buf, len, num, d->unit);
        if (d->max_rate_frac > 0.0f) {
            snprintf(num, sizeof num, " and < %g rate_hz", (double)d->max_rate_frac);
            append(buf, len, num);
        } else {
            append(buf, len, ", finite");
        }
    }
}

void satmd_param_number_range_text(const ctl_param_desc_t *d, char *buf, size_t len)
{
    if (d->type != CTL_PTYPE_ENUM) {
        satmd_param_range_text(d, buf, len);
        return;
    }
    char names[160];
    satmd_param_enum_list(d, ", ", names, sizeof names);
    snprintf(buf, len, "0 .. %lu (%s)", (unsigned long)(d->n_values - 1u), names);
}

/* ---- parsing -------------------------------------------------------------------- */

int satmd_param_parse_value(const ctl_param_desc_t *d, const char *text, float *out, char *err,
                            size_t err_len)
{
    char range[160];
    satmd_param_range_text(d, range, sizeof range);
    float v = 0.0f;
    if (d->type == CTL_PTYPE_ENUM) {
        const int i = satmd_param_enum_index(d, text);
        if (i < 0) {
            snprintf(err, err_len, "%s=%s: unknown value '%s'; allowed: %s", d->key, text, text,
                     range);
            return -1;
        }
        v = (float)i;
    } else if (d->type == CTL_PTYPE_FLOAT) {
        char *end = NULL;
        errno = 0;
        v = strtof(text, &end);
        if (end == text || *end != '\0' || (errno != ERANGE && !isfinite(v))) {
            snprintf(err, err_len, "%s=%s: '%s' is not a finite number; allowed: %s", d->key, text,
                     text, range);
            return -1;
        }
        if (errno == ERANGE && fabsf(v) < FLT_MIN) { /* underflow: a number, but no float */
            snprintf(err, err_len, "%s=%s: '%s' is too small for a float (nonzero magnitude "
                     "below %g; write 0); allowed: %s", d->key, text, text, (double)FLT_MIN,
                     range);
            return -1;
        }
        if (errno == ERANGE) { /* overflow: beyond any range */
            snprintf(err, err_len, "%s=%s outside %s", d->key, text, range);
            return -1;
        }
    } else {
        uint32_t u = 0u;
        if (!parse_u32(text, &u)) {
            snprintf(err, err_len, "%s=%s: '%s' is not a whole number; allowed: %s", d->key, text,
                     text, range);
            return -1;
        }
        /* above 2^24 a float no longer holds every integer: outside any range */
        v = (u <= 16777216u) ? (float)u : INFINITY;
    }
    if (ctl_param_check(d, v, 0.0f) != CTL_OK) {
        snprintf(err, err_len, "%s=%s outside %s", d->key, text, range);
        return -1;
    }
    *out = v;
    return 0;
}

static void list_keys(char *buf, size_t len)
{
    buf[0] = '\0';
    for (ctl_param_entry_t e = {0u, NULL, 0.0f}; ctl_params_visit(NULL, NULL, &e); e.index++) {
        append(buf, len, (e.index > 0u) ? ", " : "");
        append(buf, len, e.d->key);
    }
}

int satmd_param_set_kv(ctl_config_t *cfg, const char *key, const char *value, char *err,
                       size_t err_len)
{
    const ctl_param_desc_t *d = ctl_param_find(key);
    if (d == NULL) {
        char keys[512];
        list_keys(keys, sizeof keys);
        snprintf(err, err_len, "%s=%s: unknown key '%s'; allowed: %s", key, value, key, keys);
        return -1;
    }
    float v = 0.0f;
    if (satmd_param_parse_value(d, value, &v, err, err_len) != 0) {
        return -1;
    }
    ctl_param_put(cfg, d, v);
    return 0;
}

int satmd_param_set(ctl_config_t *cfg, const char *kv, char *err, size_t err_len)
{
    const char *eq = strchr(kv, '=');
    if (eq == NULL || eq == kv) {
        snprintf(err, err_len, "'%s': expected KEY=VALUE", kv);
        return -1;
    }
    char key[64];
    const size_t klen = (size_t)(eq - kv);
    if (klen >= sizeof key) {
        snprintf(err, err_len, "'%s': key too long", kv);
        return -1;
    }
    memcpy(key, kv, klen);
    key[klen] = '\0';
    return satmd_param_set_kv(cfg, key, eq + 1, err, err_len);
}

/* ---- printing ------------------------------------------------------------------- */

void satmd_param_format(const ctl_param_desc_t *d, const ctl_config_t *cfg, char *buf, size_t len)
{
    const float v = ctl_param_get(cfg, d);
    switch (d->type) {
    case CTL_PTYPE_FLOAT: snprintf(buf, len, "%.9g", (double)v); break;
    case CTL_PTYPE_ENUM:
        if (v < (float)d->n_values) {
            snprintf(buf, len, "%s", satmd_param_enum_name(d, (uint32_t)v));
        } else {
            snprintf(buf, len, "%.0f", (double)v);
        }
        break;
    default: snprintf(buf, len, "%lu", (unsigned long)(uint32_t)v); break;
    }
}

void satmd_param_print(FILE *f, const ctl_config_t *cfg)
{
    for (ctl_param_entry_t e = {0u, NULL, 0.0f}; ctl_params_visit(cfg, NULL, &e); e.index++) {
        char val[64];
        satmd_param_format(e.d, cfg, val, sizeof val);
        fprintf(f, "%s=%s\n", e.d->key, val);
    }
}

int satmd_param_describe(const ctl_config_t *cfg, const char *field, char *buf, size_t len)
{
    const ctl_param_desc_t *d = (field != NULL) ? ctl_param_find(field) : NULL;
    if (d == NULL) {
        snprintf(buf, len, "field '%s' out of its range", field ? field : "?");
        return -1;
    }
    char val[64];
    char range[160];
    satmd_param_format(d, cfg, val, sizeof val);
    satmd_param_range_text(d, range, sizeof range);
    if (d->max_rate_frac > 0.0f) {
        snprintf(buf, len, "%s=%s outside %s (rate_hz=%.9g)", d->key, val, range,
                 (double)cfg->rate_hz);
    } else {
        snprintf(buf, len, "%s=%s outside %s", d->key, val, range);
    }
    return 0;
}

/* ---- JSON ------------------------------------------------------------------------- */

static void json_string(FILE *f, const char *s)
{
    if (s == NULL) {
        fputs("null", f);
        return;
    }
    fputc('"', f);
    for (const char *p = s; *p != '\0'; ++p) {
        const unsigned char c = (unsigned char)*p;
        if (c == '"' || c == '\\') {
            fprintf(f, "\\%c", c);
        } else if (c < 0x20u) {
            fprintf(f, "\\u%04x", (unsigned)c);
        } else {
            fputc(c, f);
        }
    }
    fputc('"', f);
}

static void json_number(FILE *f, float v)
{
    char buf[32];
    if (!isfinite(v)) {
        fputs("null", f);
        return;
    }
    shortest_float(v, buf, sizeof buf);
    fputs(buf, f);
}

/* a value of d (default or current): enums by name, integers as integers */
static void json_value(FILE *f, const ctl_param_desc_t *d, float v)
{
    if (d->type == CTL_PTYPE_ENUM && isfinite(v) && v >= 0.0f && v < (float)d->n_values) {
        json_string(f, satmd_param_enum_name(d, (uint32_t)v));
    } else if (d->type != CTL_PTYPE_FLOAT && isfinite(v) && v >= 0.0f) {
        fprintf(f, "%.0f", (double)v);
    } else {
        json_number(f, v);
    }
}

static const char *type_name(ctl_ptype_t t)
{
    switch (t) {
    case CTL_PTYPE_U8: return "u8";
    case CTL_PTYPE_U32: return "u32";
    case CTL_PTYPE_ENUM: return "enum";
    default: return "float";
    }
}

static void json_entry(FILE *f, const ctl_param_desc_t *d, const ctl_config_t *cfg)
{
    fputs("{\"key\":", f);
    json_string(f, d->key);
    fputs(",\"alias\":", f);
    json_string(f, d->alias);
    fputs(",\"unit\":", f);
    json_string(f, d->unit);
    fprintf(f, ",\"type\":\"%s\",\"values\":", type_name(d->type));
    if (d->type == CTL_PTYPE_ENUM) {
        for (uint32_t i = 0u; i < d->n_values; ++i) {
            fputs(i == 0u ? "[" : ",", f);
            json_string(f, d->values[i]);
        }
        fputs("]", f);
    } else {
        fputs("null", f);
    }
    fputs(",\"default\":", f);
    json_value(f, d, d->def);
    fputs(",\"value\":", f);
    json_value(f, d, ctl_param_get(cfg, d));
    fputs(",\"min\":", f);
    json_number(f, d->min);
    fputs(",\"max\":", f);
    json_number(f, d->max);
    fprintf(f, ",\"min_exclusive\":%s,\"max_rate_frac\":", d->min_exclusive ? "true" : "false");
    if (d->max_rate_frac > 0.0f) {
        json_number(f, d->max_rate_frac);
    } else {
        fputs("null", f);
    }
    fprintf(f, ",\"online\":%s,\"online_id\":", d->online ? "true" : "false");
    if (d->online) {
        fprintf(f, "%d", (int)d->online_id);
    } else {
        fputs("null", f);
    }
    fputs(",\"help\":", f);
    json_string(f, d->help);
    fputs("}", f);
}

void satmd_param_print_json(FILE *f, const ctl_config_t *cfg)
{
    fputs("{\"params\":[", f);
    for (ctl_param_entry_t e = {0u, NULL, 0.0f}; ctl_params_visit(cfg, NULL, &e); e.index++) {
        fputs((e.index > 0u) ? ",\n " : "\n ", f);
        json_entry(f, e.d, cfg);
    }
    fputs("\n]}\n", f);
}
