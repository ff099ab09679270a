/*
 * satmd-ctrl: its command line as one struct (ctrl_opts_parse), read by main
 * and by the transport that runs (ctrl_lcm.c, ctrl_can.c).
 */
#ifndef SATMD_CTRL_OPTS_H
#define SATMD_CTRL_OPTS_H

#include <stdbool.h>
#include <stdio.h>

#include "satmd/ctl.h"

typedef enum { CTRL_MODE_FIXED = 0, CTRL_MODE_LOCKSTEP = 1 } ctrl_mode_t;

#define CTRL_MAX_CFG_ARGS 64

typedef struct {
    ctl_config_t cfg;      /* defaults, the stored block (--config-file), then --rate, --law,
                              --w, --set KEY=VALUE in order (not yet checked) */
    struct {
        int opt;
        const char *arg;
    } cfg_args[CTRL_MAX_CFG_ARGS]; /* the command line's settings, re-applied over the block */
    int n_cfg_args;
    const char *config_file; /* --config-file PATH, or NULL */
    bool product;          /* --product: the product configuration as the base */
    int store_boot;        /* ctrl_config_ack.STORE_* of the block read at start */
    ctrl_mode_t mode;      /* --mode fixed|lockstep */
    const char *lcm_url;   /* --lcm-url, else $LCM_DEFAULT_URL, else NULL (LCM's default) */
    const char *can_iface; /* --can IFACE: SocketCAN instead of LCM; NULL: LCM */
    double status_hz;      /* --status-hz, telemetry rate; 0 = only at exit */
    int rt;                /* --rt: -1 auto (fixed mode only), 0 off, 1 on */
    int prio;              /* --prio: SCHED_FIFO priority */
    double duration_s;     /* --duration: stop after this wall time; 0 = until signalled */
    bool exit_on_last;     /* --exit-on-last: stop after the frame / sample flagged last */
    double align_us;       /* --align-us: fixed mode, first tick this long after the first frame */
    bool quiet;            /* --quiet */
    bool print_config;     /* --print-config: print the configuration and exit */
    bool json;             /* --json: --print-config as one JSON object */
    int writer_id;         /* --allow-writes ID: the sender (1..15) allowed to write; 0: off */
} ctrl_opts_t;

/* Parse the command line into *o (defaults first). Returns -1 when the
 * controller is to run (or print its configuration), else the exit code:
 * 0 after --help, 2 after a usage error (message already on stderr). */
int ctrl_opts_parse(ctrl_opts_t *o, int argc, char **argv);

void ctrl_opts_usage(FILE *f);

/* Whether SCHED_FIFO + mlockall is wanted for these options (--rt auto: in
 * fixed mode only). */
bool ctrl_opts_want_rt(const ctrl_opts_t *o);

#endif
