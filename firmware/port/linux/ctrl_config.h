/*
 * satmd-ctrl: the controller's configuration as text.
 *
 * Every field of ctl_config_t has a key (its C name) so that a launcher can
 * configure the Linux controller exactly like the emulator's in-process
 * runner configures the core: `--set key=value` parses and range checks one
 * field, `--print-config` writes all of them back in the same form with
 * enough digits that a float survives the round trip bit for bit.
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

/* "key=value outside its range (allowed: ...)" for the field named by
 * ctl_config_check(). */
int ctrl_config_describe(const ctl_config_t *cfg, const char *field, char *buf, size_t len);

/* Names of the enumerations, for messages and telemetry. */
const char *ctrl_law_name(int law);

/* Parse a law name or number ("davbg", "3"); -1 if unknown. */
int ctrl_law_parse(const char *text);

#ifdef __cplusplus
}
#endif

#endif
