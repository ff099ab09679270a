/*
 * satmd-ctrl: the configuration over LCM. Requests (ctrl_config_req on
 * SATMD_CONFIG) are served by ctrl_config_serve (ctrl_cfgfile.h: the core's
 * configuration server and the file store) and answered with ctrl_config_ack
 * on SATMD_CONFIG_ACK (ctrl_notify.h), echoing request_id and sender_id.
 * Reading is free; every other request only from the writer id of
 * --allow-writes (none: writes off). An accepted online SET and every entry
 * a re-initialise changed are announced as ctrl_param_change.
 */
#ifndef SATMD_CTRL_CONFIG_H
#define SATMD_CTRL_CONFIG_H

#include <stdbool.h>
#include <stdint.h>

#include <lcm/lcm.h>

#include "ctrl_cfgfile.h"
#include "ctrl_notify.h"

/* One encoded ctrl_config_req: served on ctl, answered and its changes
 * announced through nt. */
void ctrl_config_take(ctrl_config_t *c, ctl_t *ctl, ctrl_notify_t *nt, const void *data,
                      uint32_t size);

/* A SAVE whose write runs on the writer thread (ctrl_cfgfile.h, c->async) is
 * answered here once the write ended: true when no SAVE is in flight (any more);
 * false while it runs (wait: seconds to wait for it, 0 from the loop). */
bool ctrl_config_poll(ctrl_config_t *c, ctl_t *ctl, ctrl_notify_t *nt, double wait);

#endif
