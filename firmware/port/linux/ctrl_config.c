/* satmd-ctrl: configuration over LCM (ctrl_config.h). */
#include "ctrl_config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcmtypes/satmd_ctrl_config_ack.h"
#include "lcmtypes/satmd_ctrl_config_req.h"
#include "lcmtypes/satmd_ctrl_param_change.h"
#include "satmd/ctl_params.h"
#include "satmd/param_text.h"

#include "ctrl_loop.h"

/* A SET's value (a double on the wire) through the same check as --set KEY=VALUE
 * (satmd_param_parse_value): a nonzero magnitude below the smallest float, or
 * one beyond any float, is refused instead of being rounded to 0 or infinity.
 * Only for an authorised SET of a number entry; false with the reason in why. */
static bool value_refused(const ctrl_config_t *c, const satmd_ctrl_config_req *q,
                          const ctl_param_desc_t *d, uint32_t sender, char *why, size_t len)
{
    if (q->op != SATMD_CTRL_CONFIG_REQ_OP_SET || d == NULL || d->type != CTL_PTYPE_FLOAT ||
        ctl_auth_check(&c->srv.auth, sender) != CTL_AUTH_OK)
        return false;
    char text[40];
    float v = 0.0f;
    /* the shortest text that reads back as the same double: strtof then rounds it
     * exactly as (float) would */
    for (int prec = 6; prec <= 17; ++prec) {
        snprintf(text, sizeof text, "%.*g", prec, q->value);
        if (strtod(text, NULL) == q->value)
            break;
    }
    return satmd_param_parse_value(d, text, &v, why, len) != 0;
}

static ctl_cfg_result_t serve(ctrl_config_t *c, ctl_t *ctl, const satmd_ctrl_config_req *q,
                              const ctl_param_desc_t **d, float *value, char *why, size_t len)
{
    const bool entry = q->op == SATMD_CTRL_CONFIG_REQ_OP_GET || q->op == SATMD_CTRL_CONFIG_REQ_OP_SET;
    *d = entry ? ctl_param_find(q->key) : NULL;
    /* an unknown key is an index past the table: the server refuses and counts it */
    const uint32_t index = ctl_param_index(*d);
    const uint32_t sender = q->sender_id > 0 ? (uint32_t)q->sender_id : 0u;
    why[0] = '\0';
    if (value_refused(c, q, *d, sender, why, len)) {
        /* counted as the server counts a refused SET, and authorised (counted) as it would be */
        (void)ctl_auth_write(&c->srv.auth, sender);
        c->srv.requests++;
        c->srv.refused++;
        *value = ctl_cfgsrv_in_force(ctl, *d);
        c->sender_raw = q->sender_id;
        return CTL_CFG_RANGE;
    }
    const ctl_cfg_result_t r =
        ctrl_config_serve(c, ctl, sender, (ctl_cfg_op_t)q->op, index, (float)q->value, value);
    c->sender_raw = q->sender_id; /* -1 is told as -1, not as the 0 it is authorised as */
    return r;
}

/* announce what an accepted request changed in force */
static void announce(const ctrl_config_t *c, ctrl_notify_t *nt, const satmd_ctrl_config_req *q,
                     ctl_cfg_result_t r, const ctl_param_desc_t *d, float value, const ctl_t *ctl)
{
    const ctrl_requester_t who = {q->request_id, q->sender_id};
    if (q->op == SATMD_CTRL_CONFIG_REQ_OP_SET && r == CTL_CFG_OK && d != NULL) {
        ctrl_notify_change(nt, d, (double)c->srv.old, (double)value,
                           SATMD_CTRL_PARAM_CHANGE_SOURCE_SET, &who);
    } else if (q->op == SATMD_CTRL_CONFIG_REQ_OP_REINIT && r == CTL_CFG_OK) {
        ctrl_notify_changes(nt, &c->srv, ctl, SATMD_CTRL_PARAM_CHANGE_SOURCE_REINIT, &who);
    }
}

/* the answer (ctrl_config_ack), the announcement and the log line of request q served
 * with result r; why: a reason found while serving (else ctrl_config_reason's) */
static void reply(ctrl_config_t *c, ctl_t *ctl, ctrl_notify_t *nt, const satmd_ctrl_config_req *q,
                  ctl_cfg_result_t r, const ctl_param_desc_t *d, float value, char *why,
                  size_t len)
{
    char key[64], unknown[80];
    snprintf(unknown, sizeof unknown, "key '%.60s'", q->key);
    if (why[0] == '\0')
        ctrl_config_reason(c, r, q->op, q->value, unknown, why, len);
    snprintf(key, sizeof key, "%s", d != NULL ? d->key : "");
    satmd_ctrl_config_ack a;
    memset(&a, 0, sizeof a);
    a.request_id = q->request_id;
    a.sender_id = q->sender_id;
    a.op = q->op;
    a.key = key;
    a.value = d != NULL ? (double)value : NAN;
    a.unit = (char *)(d != NULL ? d->unit : "");
    a.result = (int8_t)(r == CTL_CFG_WRITE ? SATMD_CTRL_CONFIG_ACK_RESULT_WRITTEN : (int)r);
    a.reason = why;
    a.pending = c->srv.pending;
    a.store_boot = (int8_t)c->boot_code;
    a.store_last = (int8_t)ctrl_config_store_last(c);
    a.requests = (int32_t)c->srv.requests;
    a.refused = (int32_t)c->srv.refused;
    a.saves = (int32_t)c->srv.saves;
    a.reinits = (int32_t)c->srv.reinits;
    ctrl_notify_ack(nt, &a);
    announce(c, nt, q, r, d, value, ctl);
    if (!c->quiet) /* --quiet: no line per request, refusals included (counted, answered) */
        ctrl_log("satmd-ctrl: config %s%s%s (sender %d): %s%s%s",
                ctrl_config_op_name(q->op), key[0] ? " " : "", key, q->sender_id,
                ctl_cfg_result_name(r), why[0] ? ": " : "", why);
}

/* the SAVE whose write is in flight (ctrl_config_saving): what its answer echoes */
static struct {
    int64_t request_id;
    int8_t sender_id;
    int sender_raw;
} g_save;

void ctrl_config_take(ctrl_config_t *c, ctl_t *ctl, ctrl_notify_t *nt, const void *data,
                      uint32_t size)
{
    satmd_ctrl_config_req q;
    if (satmd_ctrl_config_req_decode(data, 0, (int)size, &q) < 0) {
        c->srv.requests++;
        c->srv.refused++;
        if (!c->quiet)
            ctrl_log("satmd-ctrl: config: a ctrl_config_req of %u bytes failed to decode",
                     (unsigned)size);
        return;
    }
    const ctl_param_desc_t *d = NULL;
    float value = NAN;
    char why[400];
    const ctl_cfg_result_t r = serve(c, ctl, &q, &d, &value, why, sizeof why);
    if (ctrl_config_saving(c)) { /* answered when the write ended (ctrl_config_poll) */
        g_save.request_id = q.request_id;
        g_save.sender_id = q.sender_id;
        g_save.sender_raw = c->sender_raw;
    } else {
        reply(c, ctl, nt, &q, r, d, value, why, sizeof why);
    }
    satmd_ctrl_config_req_decode_cleanup(&q);
}

bool ctrl_config_poll(ctrl_config_t *c, ctl_t *ctl, ctrl_notify_t *nt, double wait)
{
    ctl_cfg_result_t r;
    if (!ctrl_config_saving(c))
        return true;
    if (!ctrl_config_save_done(c, &r, wait))
        return false;
    satmd_ctrl_config_req q;
    memset(&q, 0, sizeof q);
    q.request_id = g_save.request_id;
    q.sender_id = g_save.sender_id;
    q.op = SATMD_CTRL_CONFIG_REQ_OP_SAVE;
    q.key = (char *)"";
    q.value = NAN;
    c->sender_raw = g_save.sender_raw;
    char why[400];
    why[0] = '\0';
    reply(c, ctl, nt, &q, r, NULL, NAN, why, sizeof why);
    return true;
}
