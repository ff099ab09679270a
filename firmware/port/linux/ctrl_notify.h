/*
 * satmd-ctrl over LCM: what the controller tells the bus about parameter
 * requests.
 *
 *   answers  one ctrl_config_ack on SATMD_CONFIG_ACK per configuration request
 *            and per field of a ctrl_params (op OP_PARAMS), echoing the
 *            request's request_id and sender_id, so that a tool knows its own
 *            answer (ctrl_config.c, ctrl_lcm_params.c fill them);
 *   changes  one ctrl_param_change on SATMD_PARAM_CHANGE per accepted change of
 *            a parameter in force, with old and new value, the step it was
 *            taken at and who asked (a running count lets a reader see a
 *            missing one).
 *
 * Without an LCM instance (lc NULL: the fuzz harness) nothing is published,
 * the changes are still counted.
 */
#ifndef SATMD_CTRL_NOTIFY_H
#define SATMD_CTRL_NOTIFY_H

#include <stddef.h>
#include <stdint.h>

#include <lcm/lcm.h>

#include "lcmtypes/satmd_ctrl_config_ack.h"
#include "lcmtypes/satmd_ctrl_param_change.h"
#include "satmd/ctl.h"
#include "satmd/ctl_cfgsrv.h"
#include "satmd/ctl_params.h"

#define CTRL_CH_CONFIG_ACK "SATMD_CONFIG_ACK"
#define CTRL_CH_PARAM_CHANGE "SATMD_PARAM_CHANGE"

typedef struct {
    lcm_t *lc;            /* NULL: publish nothing */
    const uint32_t *step; /* the loop's completed steps (ctl_loop_stats_t.ticks), or NULL */
    int64_t changes;      /* changes announced */
    int64_t acks;         /* answers sent */
} ctrl_notify_t;

/* Who asked, for the answers and the changes. */
typedef struct {
    int64_t request_id;
    int8_t sender_id;
} ctrl_requester_t;

void ctrl_notify_init(ctrl_notify_t *n, lcm_t *lc, const uint32_t *step);

/* Publish *a (utime set here; every other field the caller's). */
void ctrl_notify_ack(ctrl_notify_t *n, satmd_ctrl_config_ack *a);

/* One accepted change of entry d. source: SATMD_CTRL_PARAM_CHANGE_SOURCE_*. */
void ctrl_notify_change(ctrl_notify_t *n, const ctl_param_desc_t *d, double old_value,
                        double new_value, int source, const ctrl_requester_t *who);

/* Every entry the newest request of srv changed in force (a re-initialise:
 * ctl_cfgsrv_next_change). */
void ctrl_notify_changes(ctrl_notify_t *n, const ctl_cfgsrv_t *srv, const ctl_t *ctl, int source,
                         const ctrl_requester_t *who);

#endif
