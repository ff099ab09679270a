/*
 * satmd-ctrl: the configuration over LCM. Requests (ctrl_config_req on
 * SATMD_CONFIG) are served by ctrl_config_serve (ctrl_cfgfile.h: the core's
 * configuration server and the file store) and answered with ctrl_config_ack
 * on SATMD_CONFIG_ACK.
 */
#ifndef SATMD_CTRL_CONFIG_H
#define SATMD_CTRL_CONFIG_H

#include <stdint.h>

#include <lcm/lcm.h>

#include "ctrl_cfgfile.h"

/* One encoded ctrl_config_req: served on ctl, answered on lc. */
void ctrl_config_take(ctrl_config_t *c, ctl_t *ctl, lcm_t *lc, const void *data, uint32_t size);

#endif
