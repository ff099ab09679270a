/*
 * satmd firmware core: the controller's configuration served over a bus.
 *
 * Every entry of the parameter table can be read and written by its table
 * index (ctl_params_table()), whatever the transport (LCM, CAN). A write is
 * range checked by the table; an online entry takes effect at the next step
 * (ctl_set_param), any other entry is staged and applies on an explicit
 * re-initialise (CTL_CFG_REINIT), which checks the whole staged configuration
 * first and re-initialises the controller from it, which then holds the
 * damper at the fail-safe level for CTL_CFG_REINIT_HOLD_S while the signal
 * chain settles (ctl_hold_failsafe). The non-volatile block (satmd/ctl_store.h)
 * is written from the running configuration (SAVE) and read into the staged
 * one (LOAD, then REINIT); DEFAULTS stages the compiled-in defaults (the
 * table's, or the port's own: ctl_cfgsrv_set_defaults).
 *
 * The port owns the bytes of non-volatile memory: it passes a buffer of at
 * least ctl_store_size() bytes (NULL: no store, SAVE and LOAD are refused),
 * and after a SAVE writes it out (the result says so: CTL_CFG_WRITE; a failed
 * write is reported back with ctl_cfgsrv_write_failed). C99, no heap; one
 * server per controller.
 *
 * Every request names its sender (satmd/ctl_auth.h). GET needs no
 * authorisation; every other operation is refused unless the port enabled
 * writes for that sender (ctl_cfgsrv_allow_writes): CTL_CFG_DENIED while
 * writes are off (the state after ctl_cfgsrv_init), CTL_CFG_SENDER from
 * another sender. The server says what a request changed in force
 * (ctl_cfgsrv_next_change: the entry of an online SET, every entry a REINIT
 * replaced, with old and new value), so that a port announces the changes
 * without a copy of the configuration; after a SET, old holds the entry's
 * value before it.
 *
 * The server stages into one structure, staged: SETs write their entry into
 * it, LOAD and DEFAULTS the whole of it. Its entries that are not online equal
 * the running ones while nothing is staged (the server initialised with the
 * running configuration, and only a REINIT from staged changes them), so no
 * request copies the configuration. A REINIT exchanges staged with the
 * configuration in force (the controller runs staged, staged keeps what it
 * replaced until the next request, for ctl_cfgsrv_next_change, which then
 * takes the running configuration into it again). Online entries may also change outside
 * the server (a port's parameter queue, ctl_set_param): a REINIT after SETs
 * of staged entries (or with nothing staged) takes the online entries in
 * force; only after LOAD or DEFAULTS does a REINIT apply the staged online
 * entries (the whole block or the defaults).
 */
#ifndef SATMD_CTL_CFGSRV_H
#define SATMD_CTL_CFGSRV_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl.h"
#include "satmd/ctl_auth.h"
#include "satmd/ctl_params.h"
#include "satmd/ctl_store.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CTL_CFG_REINIT_HOLD_S 1.0f /* fail-safe hold after a re-initialise [s] */

typedef enum {
    CTL_CFG_GET = 0,      /* value of entry index in force (staged value when pending) */
    CTL_CFG_SET = 1,      /* write entry index */
    CTL_CFG_SAVE = 2,     /* running configuration -> block */
    CTL_CFG_LOAD = 3,     /* block -> staged configuration (apply with REINIT) */
    CTL_CFG_DEFAULTS = 4, /* compiled-in defaults -> staged configuration */
    CTL_CFG_REINIT = 5,   /* staged configuration -> controller */
    CTL_CFG_REARM = 6,    /* release a latched fail-safe (ctl_rearm); CTL_CFG_RANGE if none */
    CTL_CFG_OP_COUNT
} ctl_cfg_op_t;

typedef enum {
    CTL_CFG_OK = 0,      /* done (SET of an online entry: applies at the next step) */
    CTL_CFG_PENDING = 1, /* staged: applies with CTL_CFG_REINIT */
    CTL_CFG_WRITE = 2,   /* SAVE: the block is in the buffer, the port must write it */
    CTL_CFG_UNKNOWN = 3, /* no entry with this index */
    CTL_CFG_RANGE = 4,   /* the table refuses the value (or the staged configuration) */
    CTL_CFG_STORE = 5,   /* LOAD: the block is missing or invalid (see store status) */
    CTL_CFG_BAD_OP = 6,  /* unknown operation */
    CTL_CFG_INIT = 7,    /* REINIT: the controller refused the configuration */
    CTL_CFG_DENIED = 8,  /* writes are disabled on this controller */
    CTL_CFG_SENDER = 9   /* the sender is not the authorised writer */
} ctl_cfg_result_t;

typedef struct {
    ctl_config_t staged;          /* what CTL_CFG_REINIT applies (its online entries
                                     only after LOAD or DEFAULTS: whole); after a
                                     REINIT (replaced) the configuration it replaced */
    bool replaced;                /* staged holds what the newest REINIT replaced */
    const ctl_param_desc_t *set;  /* the online entry the newest request SET, or NULL */
    bool pending;                 /* staged differs from the running configuration */
    ctl_store_status_t boot;      /* status of the block found at boot */
    ctl_store_status_t last_load; /* status of the newest LOAD */
    const ctl_param_desc_t *bad;  /* entry named by the newest CTL_CFG_RANGE, or NULL */
    uint32_t requests;            /* requests handled */
    uint32_t refused;             /* requests answered with an error */
    uint32_t saves;               /* blocks written (SAVE) */
    uint32_t loads;               /* LOAD requests */
    uint32_t reinits;             /* re-initialisations done */
    bool whole;                   /* staged holds a whole configuration (LOAD, DEFAULTS):
                                     REINIT applies its online entries too; otherwise
                                     they follow the running ones */
    ctl_auth_t auth;              /* who may write (off after ctl_cfgsrv_init) */
    float old;                    /* value of the entry before the newest SET */
    const ctl_config_t *defaults; /* what DEFAULTS stages (NULL: ctl_config_default) */
} ctl_cfgsrv_t;

/* The server of a controller running cfg, whose block at boot had status boot.
 * Writes are off. */
void ctl_cfgsrv_init(ctl_cfgsrv_t *s, const ctl_config_t *running, ctl_store_status_t boot);

/* DEFAULTS stages *defaults (kept by the caller, e.g. the product
 * configuration a board runs without a block) instead of the table's
 * defaults; NULL restores those. */
void ctl_cfgsrv_set_defaults(ctl_cfgsrv_t *s, const ctl_config_t *defaults);

/* Allow writes from sender id writer (1 .. CTL_AUTH_SENDER_MAX) only; 0
 * switches writes off. The counts of s->auth are kept. */
void ctl_cfgsrv_allow_writes(ctl_cfgsrv_t *s, uint32_t writer);

/* One request of sender (0 anonymous, 1 .. CTL_AUTH_SENDER_MAX). index is
 * the table index (GET, SET), value the value to write (SET). *value_out
 * (when not NULL) receives the entry's value after the request (GET, SET,
 * also when refused). store is the non-volatile block's bytes (SAVE writes
 * ctl_store_size() bytes into it, LOAD reads store_len bytes). */
ctl_cfg_result_t ctl_cfgsrv_handle(ctl_cfgsrv_t *s, ctl_t *ctl, uint32_t sender,
                                   ctl_cfg_op_t op, uint32_t index, float value,
                                   float *value_out, uint8_t *store, size_t store_len);

/* The value in force of entry d: the running configuration's, with an
 * accepted online change that the next step applies. */
float ctl_cfgsrv_in_force(const ctl_t *ctl, const ctl_param_desc_t *d);

/* The first table index >= from whose entry's value in force the newest
 * request of s changed, with its value before (*old) and now (*now);
 * ctl_params_count() when none is left. A SET of an online entry changes that
 * entry, a REINIT every entry whose value it replaced (also one that failed
 * in ctl_init); no other request changes one. */
uint32_t ctl_cfgsrv_next_change(const ctl_cfgsrv_t *s, const ctl_t *ctl, uint32_t from,
                                float *old, float *now);

/* The port could not write the block of a CTL_CFG_WRITE: the save is counted
 * as refused instead; returns CTL_CFG_STORE. */
ctl_cfg_result_t ctl_cfgsrv_write_failed(ctl_cfgsrv_t *s);

/* "ok", "pending", "write", "unknown", "range", "store", "bad-op", "init",
 * "denied", "sender". */
const char *ctl_cfg_result_name(ctl_cfg_result_t r);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_CFGSRV_H */
