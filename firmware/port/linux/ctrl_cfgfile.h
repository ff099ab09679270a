/*
 * satmd-ctrl: the configuration server and its file store, whatever the bus.
 *
 * The store is a file (--config-file PATH) holding the core's configuration
 * block (satmd/ctl_store.h): read at start (ctrl_config_boot: a valid block
 * replaces the compiled-in defaults, then --rate/--law/--w/--set apply on top;
 * a missing, short, foreign or corrupt block leaves the defaults and is
 * reported) and written atomically (temporary file + rename) on a SAVE.
 * Requests are served between steps by the core's configuration server
 * (satmd/ctl_cfgsrv.h) through ctrl_config_serve; the transports (LCM:
 * ctrl_config.c, CAN: ctrl_can.c) decode the request and answer it.
 *
 * With c->async (LCM; CAN at a fixed rate) a SAVE's write runs on a writer thread at normal
 * priority, not on the loop: open, write, fsync and rename wait on the disk,
 * and on a machine whose disk is busy (a build beside) one fsync took longer
 * than the 50 controller periods (100 ms) after which a real-time rig declares
 * the controller lost and stops. The loop goes on stepping; the SAVE is answered
 * once the write ended (ctrl_config_save_done), and no other request is served
 * meanwhile (their order is kept: a LOAD after a SAVE reads what it stored).
 */
#ifndef SATMD_CTRL_CFGFILE_H
#define SATMD_CTRL_CFGFILE_H

#include <pthread.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_cfgsrv.h"

#include "ctrl_opts.h"

#define CTRL_CONFIG_BLOCK_MAX 4096u

/* STORE_NONE of ctrl_config_ack: no --config-file */
#define CTRL_STORE_NONE 7

typedef struct {
    ctl_cfgsrv_t srv;
    const char *path;          /* --config-file, or NULL */
    int boot_code;             /* ctrl_config_ack.STORE_*: the block at start */
    int save_errno;            /* errno of the newest failed block write */
    int load_errno;            /* errno of the newest LOAD's read (0: read) */
    uint32_t write_failures;   /* block writes that failed */
    uint32_t last_sender;      /* sender of the newest request, as authorised (0: anonymous) */
    int sender_raw;            /* the same as the request said (LCM: -128 .. 127), for the reason */
    uint8_t block[CTRL_CONFIG_BLOCK_MAX];
    bool quiet;
    ctl_config_t product;      /* DEFAULTS' configuration under --product */
    bool async;                /* a SAVE's write on the writer thread (header comment) */
    int write_state;           /* a SAVE's write: 0 none, 1 running, 2 ended and to be
                                * answered (atomic: loop and writer) */
    int write_rc, write_errno; /* the writer's outcome (write_block) */
    size_t write_n;
    uint8_t write_copy[CTRL_CONFIG_BLOCK_MAX]; /* what the writer writes */
    pthread_t writer;
} ctrl_config_t;

/* Read PATH's block into *cfg when it is valid. Returns the STORE_* code
 * (CTRL_STORE_NONE without a path); -1 with a message on stderr when the
 * path exists but cannot be read (a directory, no permission). */
int ctrl_config_boot(const char *path, ctl_config_t *cfg, bool quiet);

/* The server on running with the store of satmd-ctrl's options o (--config-file,
 * --quiet, the boot's store code): writes only from the sender of --allow-writes (0:
 * none, the server's guard); DEFAULTS stages the product configuration with --product
 * (the defaults of the board it stands in for), else the table's. */
void ctrl_config_init(ctrl_config_t *c, const ctrl_opts_t *o, const ctl_config_t *running);

/* One request on ctl: op, table index (GET, SET; ctl_params_count() or more
 * is unknown), value (SET). LOAD reads the file, SAVE writes it; *value_out
 * receives the entry's value (GET, SET). CTL_CFG_WRITE means written. */
ctl_cfg_result_t ctrl_config_serve(ctrl_config_t *c, ctl_t *ctl, uint32_t sender, ctl_cfg_op_t op,
                                   uint32_t index, float value, float *value_out);

/* With c->async: true while a SAVE's write is in flight (ctrl_config_serve
 * returned CTL_CFG_WRITE and started it). */
bool ctrl_config_saving(const ctrl_config_t *c);

/* With a SAVE in flight: false while its write runs (wait > 0: wait for it at most
 * wait seconds, for the end of the run); true once it ended, with *r the SAVE's
 * result (CTL_CFG_WRITE, or what ctl_cfgsrv_write_failed makes of a failed write). */
bool ctrl_config_save_done(ctrl_config_t *c, ctl_cfg_result_t *r, double wait);

/* The reason of a refusal r of (op, value) in words (empty when accepted);
 * unknown names what was asked for (a key, "index 40"). */
void ctrl_config_reason(const ctrl_config_t *c, ctl_cfg_result_t r, int op, double value,
                        const char *unknown, char *buf, size_t len);

/* Why the guard of writer (0: writes off) refused a write of sender. */
void ctrl_config_auth_reason(uint32_t writer, int sender, char *buf, size_t len);

/* STORE_* of the newest LOAD (CTRL_STORE_NONE without a store) */
int ctrl_config_store_last(const ctrl_config_t *c);

/* the store's telemetry for CTRL_COUNTERS (store_boot: STORE_* at start;
 * fallbacks: 1 when a --config-file held no valid block at start) */
uint32_t ctrl_config_fallbacks(const ctrl_config_t *c);

/* "get", "set", ... "rearm", or "?" */
const char *ctrl_config_op_name(int op);

#endif
