/*
 * satmd host side: the controller parameters as text, derived from the
 * core's table (satmd/ctl_params.h).
 *
 * Used by satmd-ctrl (--set, --print-config, --print-config --json) and by
 * the emulator (controller.<key>). Plain C99 with stdio; nothing here
 * depends on a port.
 *
 *   KEY=VALUE   KEY is a table key or its alias; enums take a value name or
 *               its index; u8/u32 take decimal digits only; floats must be
 *               finite. The value is range checked against the table, except
 *               the bounds relative to rate_hz (the whole configuration is
 *               checked by ctl_config_check once every KEY=VALUE is in).
 *   key=value   one line per parameter, floats with enough digits (%.9g) to
 *               survive the round trip bit for bit.
 *   JSON        {"params":[{"key":..,"alias":..,"unit":..,"type":..,
 *               "values":..,"default":..,"value":..,"min":..,"max":..,
 *               "min_exclusive":..,"max_rate_frac":..,"online":..,
 *               "online_id":..,"help":..}, ...]}
 */
#ifndef SATMD_PARAM_TEXT_H
#define SATMD_PARAM_TEXT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "satmd/ctl.h"
#include "satmd/ctl_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Parse "KEY=VALUE" into *cfg. 0 on success; -1 and a one-line message in
 * err (naming the key, the value and what is allowed, e.g.
 * "w_per_s=2e6 outside 0 .. 1e+06 1/s") otherwise, *cfg unchanged. */
int satmd_param_set(ctl_config_t *cfg, const char *key_eq_value, char *err, size_t err_len);

/* The same with KEY and VALUE apart. */
int satmd_param_set_kv(ctl_config_t *cfg, const char *key, const char *value, char *err,
                       size_t err_len);

/* Parse VALUE for entry d into *out (the float ctl_param_put takes). 0 or
 * -1 with a message as satmd_param_set. */
int satmd_param_parse_value(const ctl_param_desc_t *d, const char *text, float *out, char *err,
                            size_t err_len);

/* Every parameter as "key=value\n", in table order. */
void satmd_param_print(FILE *f, const ctl_config_t *cfg);

/* The table and the values of cfg as one JSON object (see above). */
void satmd_param_print_json(FILE *f, const ctl_config_t *cfg);

/* The value of d in cfg as it appears after "key=" (enum: its name). */
void satmd_param_format(const ctl_param_desc_t *d, const ctl_config_t *cfg, char *buf, size_t len);

/* What d allows, e.g. "0 .. 1e+06 1/s", "> 0 Hz and < 0.1 rate_hz",
 * "passive, dbg, vbg, davbg (or 0 .. 3)". */
void satmd_param_range_text(const ctl_param_desc_t *d, char *buf, size_t len);

/* "KEY=VALUE outside RANGE" for the field ctl_config_check() named. 0, or -1
 * (and a generic message) if field is not a key. */
int satmd_param_describe(const ctl_config_t *cfg, const char *field, char *buf, size_t len);

/* Name of enum value index of d ("?" if out of range or d is no enum). */
const char *satmd_param_enum_name(const ctl_param_desc_t *d, uint32_t index);

/* Index of an enum value given by name or by decimal index; -1 if none. */
int satmd_param_enum_index(const ctl_param_desc_t *d, const char *text);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_PARAM_TEXT_H */
