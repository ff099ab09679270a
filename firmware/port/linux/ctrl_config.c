/* satmd-ctrl: configuration over LCM and its file store (ctrl_config.h). */
#define _POSIX_C_SOURCE 200809L /* fileno, fsync */
#include "ctrl_config.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "lcmtypes/satmd_ctrl_config_ack.h"
#include "lcmtypes/satmd_ctrl_config_req.h"
#include "lcmtypes/satmd_ctrl_param_change.h"
#include "satmd/ctl_params.h"
#include "satmd/ctl_store.h"
#include "satmd/param_text.h"

/* bytes of the file (at most cap), or -1 (errno) */
static long read_file(const char *path, uint8_t *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return -1;
    const size_t n = fread(buf, 1, cap, f);
    const int err = ferror(f) ? errno : 0;
    fclose(f);
    if (err != 0) {
        errno = err;
        return -1;
    }
    return (long)n;
}

int ctrl_config_boot(const char *path, ctl_config_t *cfg, bool quiet)
{
    if (path == NULL)
        return CTRL_STORE_NONE;
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
        fprintf(stderr, "satmd-ctrl: error: --config-file %s: is a directory\n", path);
        return -1;
    }
    static uint8_t buf[CTRL_CONFIG_BLOCK_MAX];
    const long n = read_file(path, buf, sizeof buf);
    if (n < 0 && errno != ENOENT) {
        fprintf(stderr, "satmd-ctrl: error: --config-file %s: %s\n", path, strerror(errno));
        return -1;
    }
    const ctl_param_desc_t *bad = NULL;
    const ctl_store_status_t s = n < 0 ? CTL_STORE_EMPTY : ctl_store_decode(buf, (size_t)n, cfg, &bad);
    if (s == CTL_STORE_OK) {
        if (!quiet)
            fprintf(stderr, "satmd-ctrl: configuration from %s (stored block)\n", path);
    } else if (n < 0) {
        fprintf(stderr, "satmd-ctrl: %s: no stored configuration yet; the compiled-in "
                        "defaults apply\n", path);
    } else {
        fprintf(stderr, "satmd-ctrl: %s: stored configuration refused (%s%s%s); the compiled-in "
                        "defaults apply\n", path, ctl_store_status_name(s),
                bad != NULL ? ", first refused entry " : "", bad != NULL ? bad->key : "");
    }
    return (int)s;
}

void ctrl_config_init(ctrl_config_t *c, const char *path, int boot_code,
                      const ctl_config_t *running, uint32_t writer, bool quiet)
{
    memset(c, 0, sizeof *c);
    c->path = path;
    c->boot_code = boot_code;
    c->quiet = quiet;
    ctl_cfgsrv_init(&c->srv, running,
                    boot_code == CTRL_STORE_NONE ? CTL_STORE_EMPTY : (ctl_store_status_t)boot_code);
    ctl_cfgsrv_allow_writes(&c->srv, writer);
}

/* the block in c->block to PATH via PATH.tmp + rename; 0 or -1 with errno */
static int write_block(const ctrl_config_t *c, size_t n)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", c->path);
    FILE *f = fopen(tmp, "wb");
    if (f == NULL)
        return -1;
    const int ok = fwrite(c->block, 1, n, f) == n;
    const int flushed = fflush(f) == 0 && fsync(fileno(f)) == 0;
    const int err = errno;
    if (fclose(f) != 0 || !ok || !flushed) {
        errno = (ok && flushed) ? errno : err;
        unlink(tmp);
        return -1;
    }
    return rename(tmp, c->path);
}

/* the reason text of a refusal (empty when accepted) */
static void reason(const ctrl_config_t *c, ctl_cfg_result_t r, const satmd_ctrl_config_req *q,
                   char *buf, size_t len)
{
    char range[160];
    buf[0] = '\0';
    switch (r) {
    case CTL_CFG_UNKNOWN:
        snprintf(buf, len, "unknown key '%.60s' (satmd-ctrl --print-config lists them)", q->key);
        break;
    case CTL_CFG_RANGE:
        if (q->op == SATMD_CTRL_CONFIG_REQ_OP_REARM) {
            snprintf(buf, len, "nothing to re-arm: the fail-safe is not latched");
        } else if (c->srv.bad != NULL) {
            satmd_param_range_text(c->srv.bad, range, sizeof range);
            if (q->op == SATMD_CTRL_CONFIG_REQ_OP_SET)
                snprintf(buf, len, "%s=%g outside %s", c->srv.bad->key, q->value, range);
            else
                snprintf(buf, len, "the staged configuration's %s is outside %s (now %g)",
                         c->srv.bad->key, range, (double)ctl_param_get(&c->srv.staged, c->srv.bad));
        }
        break;
    case CTL_CFG_STORE:
        if (c->path == NULL)
            snprintf(buf, len, "no store: satmd-ctrl runs without --config-file");
        else
            snprintf(buf, len, "%s: %s", c->path,
                     q->op == SATMD_CTRL_CONFIG_REQ_OP_SAVE ? strerror(errno)
                                                            : ctl_store_status_name(c->srv.last_load));
        break;
    case CTL_CFG_BAD_OP:
        snprintf(buf, len, "op %d unknown (0 get, 1 set, 2 save, 3 load, 4 defaults, 5 reinit, "
                           "6 rearm)", q->op);
        break;
    case CTL_CFG_INIT:
        snprintf(buf, len, "the controller refused to re-initialise");
        break;
    case CTL_CFG_DENIED:
    case CTL_CFG_SENDER:
        ctrl_notify_auth_reason(c->srv.auth.writer, q->sender_id, buf, len);
        break;
    default:
        break;
    }
}

static ctl_cfg_result_t serve(ctrl_config_t *c, ctl_t *ctl, const satmd_ctrl_config_req *q,
                              const ctl_param_desc_t **d, float *value)
{
    const bool entry = q->op == SATMD_CTRL_CONFIG_REQ_OP_GET || q->op == SATMD_CTRL_CONFIG_REQ_OP_SET;
    *d = entry ? ctl_param_find(q->key) : NULL;
    /* an unknown key is an index past the table: the server refuses and counts it */
    const uint32_t index = (uint32_t)(*d != NULL ? (size_t)(*d - ctl_params_table()) : ctl_params_count());
    /* without --config-file there is no store: the server refuses SAVE and LOAD */
    uint8_t *store = c->path != NULL ? c->block : NULL;
    long n = (long)sizeof c->block;
    if (q->op == SATMD_CTRL_CONFIG_REQ_OP_LOAD && store != NULL)
        n = read_file(c->path, c->block, sizeof c->block);
    const uint32_t sender = q->sender_id > 0 ? (uint32_t)q->sender_id : 0u;
    ctl_cfg_result_t r = ctl_cfgsrv_handle(&c->srv, ctl, sender, (ctl_cfg_op_t)q->op, index,
                                           (float)q->value, value, store, n < 0 ? 0u : (size_t)n);
    if (r == CTL_CFG_WRITE && write_block(c, ctl_store_size()) != 0)
        r = ctl_cfgsrv_write_failed(&c->srv);
    return r;
}

/* announce what an accepted request changed in force */
static void announce(ctrl_config_t *c, ctrl_notify_t *nt, const satmd_ctrl_config_req *q,
                     ctl_cfg_result_t r, const ctl_param_desc_t *d, float value,
                     const ctl_config_t *before, const ctl_t *ctl)
{
    const ctrl_requester_t who = {q->request_id, q->sender_id};
    if (q->op == SATMD_CTRL_CONFIG_REQ_OP_SET && r == CTL_CFG_OK && d != NULL) {
        ctrl_notify_change(nt, d, (double)c->srv.old, (double)value,
                           SATMD_CTRL_PARAM_CHANGE_SOURCE_SET, &who);
    } else if (q->op == SATMD_CTRL_CONFIG_REQ_OP_REINIT && r == CTL_CFG_OK) {
        ctl_config_t after;
        ctl_cfgsrv_running(ctl, &after);
        ctrl_notify_diff(nt, before, &after, SATMD_CTRL_PARAM_CHANGE_SOURCE_REINIT, &who);
    }
}

void ctrl_config_take(ctrl_config_t *c, ctl_t *ctl, ctrl_notify_t *nt, const void *data,
                      uint32_t size)
{
    satmd_ctrl_config_req q;
    if (satmd_ctrl_config_req_decode(data, 0, (int)size, &q) < 0) {
        c->srv.requests++;
        c->srv.refused++;
        if (!c->quiet)
            fprintf(stderr, "satmd-ctrl: config: a ctrl_config_req of %u bytes failed to decode\n",
                    (unsigned)size);
        return;
    }
    const ctl_param_desc_t *d = NULL;
    float value = NAN;
    ctl_config_t before;
    ctl_cfgsrv_running(ctl, &before);
    const ctl_cfg_result_t r = serve(c, ctl, &q, &d, &value);
    char why[400], key[64];
    reason(c, r, &q, why, sizeof why);
    snprintf(key, sizeof key, "%s", d != NULL ? d->key : "");
    satmd_ctrl_config_ack a;
    memset(&a, 0, sizeof a);
    a.request_id = q.request_id;
    a.sender_id = q.sender_id;
    a.op = q.op;
    a.key = key;
    a.value = d != NULL ? (double)value : NAN;
    a.unit = (char *)(d != NULL ? d->unit : "");
    a.result = (int8_t)(r == CTL_CFG_WRITE ? SATMD_CTRL_CONFIG_ACK_RESULT_WRITTEN : (int)r);
    a.reason = why;
    ctrl_config_ack_fill(c, &a);
    a.requests = (int32_t)c->srv.requests;
    a.refused = (int32_t)c->srv.refused;
    ctrl_notify_ack(nt, &a);
    announce(c, nt, &q, r, d, value, &before, ctl);
    static const char *const ops[] = {"get", "set", "save", "load", "defaults", "reinit", "rearm"};
    if (!c->quiet || r == CTL_CFG_DENIED || r == CTL_CFG_SENDER)
        fprintf(stderr, "satmd-ctrl: config %s%s%s (sender %d): %s%s%s\n",
                q.op >= 0 && q.op <= 6 ? ops[q.op] : "?", key[0] ? " " : "", key, q.sender_id,
                ctl_cfg_result_name(r), why[0] ? ": " : "", why);
    satmd_ctrl_config_req_decode_cleanup(&q);
}

void ctrl_config_ack_fill(const ctrl_config_t *c, satmd_ctrl_config_ack *a)
{
    a->pending = c->srv.pending;
    a->store_boot = (int8_t)c->boot_code;
    a->store_last = (int8_t)(c->path == NULL ? CTRL_STORE_NONE : (int)c->srv.last_load);
    a->saves = (int32_t)c->srv.saves;
    a->reinits = (int32_t)c->srv.reinits;
}
