/*
 * libFuzzer: the controller's LCM receive path. The input is a stream of datagrams
 * (2 bytes length, then that many bytes), each split by satmd-ctrl's own datagram parser
 * (udpm_parse_short: magic, sequence number, channel, payload); a SATMD_SENSOR payload
 * decoded as sensor_frame, passed through the sequence check (satmd/seq_window.h) and stepped
 * through the controller, a SATMD_PARAMS payload
 * through the parameter path (the write guard with writes allowed for FUZZ_WRITER,
 * lcm_params_take -> the queue -> ctl_set_param -> lcm_params_result, the answers and
 * changes counted
 * without an LCM instance).
 * Checks: no memory error or undefined behaviour, a command always in [0, 10] V, every
 * parameter field counted as accepted or rejected.
 */
#include <stddef.h>

#include "ctrl_frame.h"
#include "ctrl_lcm_params.h"
#include "satmd/seq_window.h"
#include "fuzz_common.h"
#include "lcmtypes/satmd_sensor_frame.h"
#include "satmd_io/udpm_direct.h"

static void on_sensor(ctl_t *ctl, seqw_t *seq, const uint8_t *p, uint32_t n)
{
    satmd_sensor_frame f;
    if (satmd_sensor_frame_decode(p, 0, (int)n, &f) < 0)
        return;
    const bool take = seqw_accept(seq, f.seq);
    if (seq->lost < 0 || seq->out_of_order < 0 || seq->jumps_refused < 0)
        abort(); /* counters only grow */
    if (!take)
        return;
    ctl_in_t in;
    ctrl_frame_input(&f, &in);
    in.period_s = 0.002f;
    ctl_out_t out;
    ctl_step(ctl, &in, &out);
    fuzz_check_out(&out);
}

static lcm_params_t lp;
static ctl_param_queue_t pq; /* the application's parameter queue */

void port_param_result(const ctl_param_req_t *req, float old, ctl_status_t status)
{
    lcm_params_result(&lp, req, old, status);
}

static void on_params(ctl_t *ctl, const uint8_t *p, uint32_t n)
{
    lcm_params_take(&lp, p, n);
    (void)ctl_pq_take(&pq, ctl, UINT32_MAX);
    if (ctl_pq_pending(&pq) != 0u)
        abort(); /* every queued field taken */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static ctl_t ctl;
    static seqw_t seq;
    static ctl_auth_t auth;
    static ctrl_notify_t nt;
    fuzz_ctl_init(&ctl);
    seqw_init(&seq, SEQW_WINDOW, SEQW_RESYNC_AFTER);
    ctl_auth_init(&auth, FUZZ_WRITER);
    ctrl_notify_init(&nt, NULL, NULL);
    ctl_pq_init(&pq);
    lcm_params_init(&lp, &pq, &auth, &nt, &ctl, true);
    size_t i = 0;
    while (i + 2u <= size) {
        const size_t len = (size_t)data[i] | ((size_t)data[i + 1] << 8);
        i += 2u;
        const size_t n = len < size - i ? len : size - i;
        const char *channel;
        const uint8_t *payload;
        uint32_t psize;
        bool frag;
        if (udpm_parse_short(data + i, n, &channel, &payload, &psize, &frag)) {
            if (strcmp(channel, "SATMD_SENSOR") == 0)
                on_sensor(&ctl, &seq, payload, psize);
            else if (strcmp(channel, "SATMD_PARAMS") == 0)
                on_params(&ctl, payload, psize);
        }
        i += n;
    }
    return 0;
}
