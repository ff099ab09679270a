/*
 * satmd-ctrl: the configuration over the bus and its non-volatile store.
 *
 * The store is a file (--config-file PATH) holding the core's configuration
 * block (satmd/ctl_store.h): read at start (ctrl_config_boot: a valid block
 * replaces the compiled-in defaults, then --rate/--law/--w/--set apply on top;
 * a missing, short, foreign or corrupt block leaves the defaults and is
 * reported) and written atomically (temporary file + rename) on OP_SAVE.
 * Requests (ctrl_config_req on SATMD_CONFIG) are served between steps by the
 * core's configuration server (satmd/ctl_cfgsrv.h) and answered with
 * ctrl_config_ack on SATMD_CONFIG_ACK (ctrl_notify.h), echoing request_id and
 * sender_id. Reading is free; every other request only from the writer id
 * of --allow-writes (none: writes off). An accepted online SET and every entry
 * a re-initialise changed are announced as ctrl_param_change.
 */
#ifndef SATMD_CTRL_CONFIG_H
#define SATMD_CTRL_CONFIG_H

#include <stdbool.h>
#include <stdint.h>

#include <lcm/lcm.h>

#include "satmd/ctl.h"
#include "satmd/ctl_cfgsrv.h"

#include "ctrl_notify.h"

#define CTRL_CONFIG_BLOCK_MAX 4096u

/* STORE_NONE of ctrl_config_ack: no --config-file */
#define CTRL_STORE_NONE 7

typedef struct {
    ctl_cfgsrv_t srv;
    const char *path;          /* --config-file, or NULL */
    int boot_code;             /* ctrl_config_ack.STORE_*: the block at start */
    uint8_t block[CTRL_CONFIG_BLOCK_MAX];
    bool quiet;
} ctrl_config_t;

/* Read PATH's block into *cfg when it is valid. Returns the STORE_* code
 * (CTRL_STORE_NONE without a path); -1 with a message on stderr when the
 * path exists but cannot be read (a directory, no permission). */
int ctrl_config_boot(const char *path, ctl_config_t *cfg, bool quiet);

/* writer: the sender id allowed to write (--allow-writes), 0: writes off. */
void ctrl_config_init(ctrl_config_t *c, const char *path, int boot_code,
                      const ctl_config_t *running, uint32_t writer, bool quiet);

/* One encoded ctrl_config_req: served on ctl, answered and its changes
 * announced through nt. */
void ctrl_config_take(ctrl_config_t *c, ctl_t *ctl, ctrl_notify_t *nt, const void *data,
                      uint32_t size);

/* The store and configuration fields of an answer (pending, store_*, saves, reinits). */
void ctrl_config_ack_fill(const ctrl_config_t *c, satmd_ctrl_config_ack *a);

#endif
