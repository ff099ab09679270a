/* satmd-ctrl: command line (ctrl_opts.h). */
#define _GNU_SOURCE
#include "ctrl_opts.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "satmd/ctl_params.h"
#include "satmd/ctl_auth.h"
#include "satmd/ctl_product.h"
#include "satmd/param_text.h"
#include "satmd_io/lcm_url.h"

#include "ctrl_config.h"

void ctrl_opts_usage(FILE *f)
{
    const ctl_param_desc_t *rate = ctl_param_find("rate_hz");
    const ctl_param_desc_t *w = ctl_param_find("w_per_s");
    char laws[80];
    satmd_param_enum_list(ctl_param_find("law"), "|", laws, sizeof laws);
    fprintf(f,
            "usage: satmd-ctrl [options]\n"
            "  --mode fixed|lockstep   fixed: timerfd loop at --rate on the newest frame (default);\n"
            "                          lockstep: one step per received frame, answered at once\n"
            "  --rate HZ               loop rate (= --set rate_hz=HZ), default %g\n"
            "  --law NAME              %s (= --set law=NAME)\n"
            "  --w W                   DaVBG weight %s (= --set w_per_s=W)\n"
            "  --set KEY=VALUE         any ctl_config_t field; --print-config lists them\n"
            "  --product               start from the product configuration (what a board runs:\n"
            "                          the automatic law, as the emulator's model fw-auto) instead\n"
            "                          of the parameter table's defaults\n"
            "  --config-file PATH      the stored configuration (read at start: a valid block\n"
            "                          replaces the defaults, --rate/--law/--w/--set apply on top;\n"
            "                          written by `satmd config save`)\n"
            "  --allow-writes ID       take parameter writes (ctrl_params, every ctrl_config_req\n"
            "                          but a read) from sender ID (1..15) only; default: writes\n"
            "                          are off, reads are answered\n"
            "  --print-config          print the resolved configuration as KEY=VALUE and exit\n"
            "  --json                  with --print-config: one JSON object instead, every\n"
            "                          parameter with its unit, type, default, range and value\n"
            "  --lcm-url URL           LCM provider (default: $LCM_DEFAULT_URL or LCM's default)\n"
            "  --status-hz HZ          telemetry rate, 0 = only at exit (default 20)\n"
            "  --rt auto|on|off        SCHED_FIFO + mlockall (auto: fixed mode only; skipped\n"
            "                          when not permitted, noted in telemetry)\n"
            "  --prio N                SCHED_FIFO priority 1..99 (default 80)\n"
            "  --duration S            stop after S seconds of wall time (0 = until signalled)\n"
            "  --exit-on-last          stop after the frame flagged FLAG_LAST\n"
            "  --align-us US           fixed mode: start the timer US after the first frame, so\n"
            "                          each tick samples a fresh frame (the rig's clock is the ADC's)\n"
            "  --quiet                 no messages on stderr except errors\n"
            "  --can IFACE             SocketCAN transport on IFACE (e.g. vcan0) instead of LCM;\n"
            "                          frames of msgs/satmd.dbc (firmware/port/linux/ctrl_can.c)\n",
            (double)rate->def, laws, w->unit);
}

static int bad(const char *msg)
{
    fprintf(stderr, "satmd-ctrl: error: %s\n", msg);
    return 2;
}

static int parse_double(const char *opt, const char *text, double lo, double hi, double *v)
{
    char *end = NULL;
    errno = 0;
    double d = strtod(text, &end);
    if (errno != 0 || end == text || *end != '\0' || !isfinite(d) || d < lo || d > hi) {
        fprintf(stderr, "satmd-ctrl: error: %s '%s': expected a number in %g .. %g\n", opt, text,
                lo, hi);
        return 2;
    }
    *v = d;
    return -1;
}

/* --allow-writes: a whole sender id 1 .. CTL_AUTH_SENDER_MAX */
static int parse_writer(const char *text, int *id)
{
    char *end = NULL;
    errno = 0;
    const long v = strtol(text, &end, 10);
    if (errno != 0 || end == text || *end != '\0' || v < 1 || v > (long)CTL_AUTH_SENDER_MAX) {
        fprintf(stderr, "satmd-ctrl: error: --allow-writes '%s': expected a sender id, a whole "
                        "number in 1 .. %u\n", text, (unsigned)CTL_AUTH_SENDER_MAX);
        return 2;
    }
    *id = (int)v;
    return -1;
}

/* one of a fixed set of words; *out = its index */
static int parse_word(const char *opt, const char *text, const char *const *words, int n,
                      const char *allowed, int *out)
{
    for (int i = 0; i < n; ++i) {
        if (strcmp(text, words[i]) == 0) {
            *out = i;
            return -1;
        }
    }
    char err[200];
    snprintf(err, sizeof err, "%s '%s': allowed: %s", opt, text, allowed);
    return bad(err);
}

enum { O_MODE = 1, O_RATE, O_LAW, O_W, O_SET, O_PRINT, O_URL, O_STATUS, O_RT, O_PRIO,
       O_DUR, O_LAST, O_QUIET, O_HELP, O_CAN, O_ALIGN, O_JSON, O_CFGFILE, O_PRODUCT, O_WRITER };

static const struct option k_opts[] = {
    {"mode", required_argument, 0, O_MODE},     {"rate", required_argument, 0, O_RATE},
    {"law", required_argument, 0, O_LAW},       {"w", required_argument, 0, O_W},
    {"set", required_argument, 0, O_SET},       {"print-config", no_argument, 0, O_PRINT},
    {"lcm-url", required_argument, 0, O_URL},   {"status-hz", required_argument, 0, O_STATUS},
    {"rt", required_argument, 0, O_RT},         {"prio", required_argument, 0, O_PRIO},
    {"duration", required_argument, 0, O_DUR},  {"exit-on-last", no_argument, 0, O_LAST},
    {"quiet", no_argument, 0, O_QUIET},         {"help", no_argument, 0, O_HELP},
    {"align-us", required_argument, 0, O_ALIGN},
    {"can", required_argument, 0, O_CAN},       {"json", no_argument, 0, O_JSON},
    {"config-file", required_argument, 0, O_CFGFILE}, {"product", no_argument, 0, O_PRODUCT},
    {"allow-writes", required_argument, 0, O_WRITER},
    {0, 0, 0, 0}};

/* --rate, --law, --w and --set all go through the configuration's text form */
static int set_config(ctrl_opts_t *o, int opt, const char *arg)
{
    char kv[160], why[400], err[768];
    int n;
    if (opt == O_SET)
        n = snprintf(kv, sizeof kv, "%s", arg);
    else
        n = snprintf(kv, sizeof kv, "%s=%s",
                     opt == O_RATE ? "rate_hz" : opt == O_LAW ? "law" : "w_per_s", arg);
    if (n < 0 || (size_t)n >= sizeof kv) {
        snprintf(err, sizeof err, "--set '%.40s...': %d characters, at most %zu allowed", kv, n,
                 sizeof kv - 1u);
        return bad(err);
    }
    if (satmd_param_set(&o->cfg, kv, why, sizeof why) != 0) {
        snprintf(err, sizeof err, "--set %s", why);
        return bad(err);
    }
    return -1;
}

/* -1: go on; else the exit code */
static int apply(ctrl_opts_t *o, int opt, const char *arg)
{
    static const char *const modes[] = {"fixed", "lockstep"};
    static const char *const rts[] = {"off", "on", "auto"};
    int i = 0, r;
    double d;
    switch (opt) {
    case O_MODE:
        r = parse_word("--mode", arg, modes, 2, "fixed, lockstep", &i);
        o->mode = (ctrl_mode_t)i;
        return r;
    case O_RATE:
    case O_LAW:
    case O_W:
    case O_SET:
        if (o->n_cfg_args < CTRL_MAX_CFG_ARGS) {
            o->cfg_args[o->n_cfg_args].opt = opt;
            o->cfg_args[o->n_cfg_args++].arg = arg;
        }
        return set_config(o, opt, arg);
    case O_CFGFILE: o->config_file = arg; return -1;
    case O_PRODUCT: return -1; /* taken before the other options (ctrl_opts_parse) */
    case O_PRINT: o->print_config = true; return -1;
    case O_JSON: o->json = true; return -1;
    case O_URL: o->lcm_url = arg; return -1;
    case O_STATUS: return parse_double("--status-hz", arg, 0.0, 10000.0, &o->status_hz);
    case O_RT:
        r = parse_word("--rt", arg, rts, 3, "auto, on, off", &i);
        o->rt = i == 2 ? -1 : i;
        return r;
    case O_PRIO:
        r = parse_double("--prio", arg, 1.0, 99.0, &d);
        if (r < 0)
            o->prio = (int)d;
        return r;
    case O_DUR: return parse_double("--duration", arg, 0.0, 1e7, &o->duration_s);
    case O_WRITER: return parse_writer(arg, &o->writer_id);
    case O_LAST: o->exit_on_last = true; return -1;
    case O_ALIGN: return parse_double("--align-us", arg, 0.0, 1e6, &o->align_us);
    case O_QUIET: o->quiet = true; return -1;
    case O_HELP: ctrl_opts_usage(stdout); return 0;
    case O_CAN: o->can_iface = arg; return -1;
    default: ctrl_opts_usage(stderr); return 2;
    }
}

int ctrl_opts_parse(ctrl_opts_t *o, int argc, char **argv)
{
    memset(o, 0, sizeof *o);
    /* the base every setting applies to: the table's defaults, or the product */
    for (int i = 1; i < argc; ++i)
        o->product = o->product || strcmp(argv[i], "--product") == 0;
    if (o->product)
        ctl_config_product(&o->cfg);
    else
        ctl_config_default(&o->cfg);
    o->mode = CTRL_MODE_FIXED;
    o->lcm_url = getenv("LCM_DEFAULT_URL");
    o->status_hz = 20.0;
    o->rt = -1;
    o->prio = 80;
    int opt;
    while ((opt = getopt_long(argc, argv, "", k_opts, NULL)) != -1) {
        int r = apply(o, opt, optarg);
        if (r >= 0)
            return r;
    }
    if (optind < argc) {
        char err[300];
        snprintf(err, sizeof err, "unexpected argument '%s' (see --help)", argv[optind]);
        return bad(err);
    }
    if (o->json && !o->print_config)
        return bad("--json goes with --print-config");
    if (o->n_cfg_args >= CTRL_MAX_CFG_ARGS)
        return bad("more than 64 --rate/--law/--w/--set options");
    /* defaults, then the stored block, then the command line's settings again */
    ctl_config_t stored;
    ctl_config_default(&stored);
    o->store_boot = ctrl_config_boot(o->config_file, &stored, o->quiet || o->print_config);
    if (o->store_boot < 0)
        return 2;
    if (o->store_boot == (int)CTL_STORE_OK) {
        o->cfg = stored;
        for (int i = 0; i < o->n_cfg_args; ++i) {
            const int r = set_config(o, o->cfg_args[i].opt, o->cfg_args[i].arg);
            if (r >= 0)
                return r;
        }
    }
    char url_err[300];
    if (o->can_iface == NULL && !o->print_config &&
        lcm_url_check(o->lcm_url, url_err, sizeof url_err) != 0)
        return bad(url_err);
    return -1;
}

bool ctrl_opts_want_rt(const ctrl_opts_t *o)
{
    return !(o->rt == 0 || (o->rt < 0 && o->mode != CTRL_MODE_FIXED));
}
