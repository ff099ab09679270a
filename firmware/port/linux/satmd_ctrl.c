/*
 * satmd-ctrl: the satmd firmware core as a Linux process, on LCM (ctrl_lcm.c,
 * the default) or SocketCAN (--can IFACE, ctrl_can.c).
 *
 * Modes (either transport)
 *   fixed     a timerfd wakes the loop at --rate (500 Hz default); each step
 *             takes the newest sensor frame received since the previous step
 *             (none: the core holds its output and counts a missing sample).
 *             SCHED_FIFO and mlockall are tried (--rt auto) and skipped when not
 *             permitted; the outcome is in the telemetry's rt note.
 *   lockstep  one step per received sensor frame, answered at once with that
 *             frame's sequence number; the period passed to the core is the
 *             nominal 1/rate, so the run is deterministic and bit-identical to
 *             the emulator's in-process runner of the same configuration.
 *
 * SIGINT/SIGTERM end the loop cleanly: a last status is sent and the counters
 * are printed on stderr.
 *
 * Files: ctrl_opts.c (command line), ctrl_config.c (configuration as text),
 * ctrl_loop.c (waiting between ticks, the transport table), ctrl_port.c
 * (port.h through that table), ctrl_lcm.c and ctrl_can.c (the transports).
 */
#include <stdio.h>

#include "satmd/ctl.h"
#include "satmd/ctl_app.h"

#include "ctrl_config.h"
#include "ctrl_loop.h"
#include "ctrl_opts.h"

static ctl_app_t g_app;

int main(int argc, char **argv)
{
    static ctrl_opts_t o;
    int rc = ctrl_opts_parse(&o, argc, argv);
    if (rc >= 0)
        return rc;
    const char *field = NULL;
    if (ctl_config_check(&o.cfg, &field) != CTL_OK) {
        char what[256];
        ctrl_config_describe(&o.cfg, field, what, sizeof what);
        fprintf(stderr, "satmd-ctrl: error: configuration rejected by the core: %s\n", what);
        return 2;
    }
    if (o.print_config) {
        if (o.json)
            ctrl_config_print_json(stdout, &o.cfg);
        else
            ctrl_config_print(stdout, &o.cfg);
        return 0;
    }
    if (ctl_app_init(&g_app, &o.cfg) != CTL_OK) {
        fprintf(stderr, "satmd-ctrl: error: ctl_app_init failed on a checked configuration\n");
        return 2;
    }
    /* the transport is chosen once: port.h goes through its table from here on */
    const ctrl_transport_t *t = o.can_iface != NULL ? &ctrl_can_transport : &ctrl_lcm_transport;
    ctrl_port_use(&t->port);
    return t->run(&g_app, &o);
}
