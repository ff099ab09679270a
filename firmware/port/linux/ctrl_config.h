/*
 * satmd-ctrl: the controller's configuration as text.
 *
 * A thin wrapper over the host-side text form of the parameter table
 * (satmd/param_text.h): `--set KEY=VALUE` parses and range checks one
 * parameter (key or alias), `--print-config` writes all of them back as
 * key=value lines with enough digits that a float survives the round trip
 * bit for bit, `--print-config --json` writes the table and the values.
 */
#ifndef SATMD_CTRL_CONFIG_H
#define SATMD_CTRL_CONFIG_H

#include <stddef.h>
#include <stdio.h>

#include "satmd/ctl.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Parse "key=value" into *cfg. On error returns -1 and writes a one-line
 * message (naming the key, the value and what is allowed) into err. */
int ctrl_config_set(ctl_config_t *cfg, const char *key_eq_value, char *err, size_t err_len);

/* Write every field as "key=value\n". */
void ctrl_config_print(FILE *f, const ctl_config_t *cfg);

/* The parameter table with the values of cfg as one JSON object. */
void ctrl_config_print_json(FILE *f, const ctl_config_t *cfg);

/* "key=value outside RANGE" for the field named by ctl_config_check(). */
int ctrl_config_describe(const ctl_config_t *cfg, const char *field, char *buf, size_t len);

/* Name of a law ("davbg"; "?" if unknown). */
const char *ctrl_law_name(int law);

/* Parse a law name or number ("davbg", "3"); -1 if unknown. */
int ctrl_law_parse(const char *text);

#ifdef __cplusplus
}
#endif

#endif
