/* satmd-ctrl: the configuration server and its file store (ctrl_cfgfile.h). */
#define _POSIX_C_SOURCE 200809L /* fileno, fsync */
#include "ctrl_cfgfile.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "satmd/ctl_params.h"
#include "satmd/ctl_product.h"
#include "satmd/ctl_store.h"
#include "satmd/param_text.h"

/* Bytes of the file (at most cap), or -1 (errno). Opened without blocking and
 * read only when it is a regular file: a FIFO (or a device) at the path would
 * otherwise hold the caller, the loop or the start-up, until someone writes
 * to it (EINVAL: not a regular file). */
static long read_file(const char *path, uint8_t *buf, size_t cap)
{
    const int fd = open(path, O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        const int err = S_ISDIR(st.st_mode) ? EISDIR : EINVAL;
        close(fd);
        errno = err;
        return -1;
    }
    size_t n = 0;
    while (n < cap) {
        const ssize_t k = read(fd, buf + n, cap - n);
        if (k < 0 && errno == EINTR)
            continue;
        if (k < 0) {
            const int err = errno;
            close(fd);
            errno = err;
            return -1;
        }
        if (k == 0)
            break;
        n += (size_t)k;
    }
    close(fd);
    return (long)n;
}

/* why read_file refused a path, in words */
static const char *read_error(int err)
{
    return err == EINVAL ? "not a regular file (a FIFO, a device or a socket is never read)"
           : err == EISDIR ? "is a directory"
                           : strerror(err);
}

int ctrl_config_boot(const char *path, ctl_config_t *cfg, bool quiet)
{
    if (path == NULL)
        return CTRL_STORE_NONE;
    static uint8_t buf[CTRL_CONFIG_BLOCK_MAX];
    const long n = read_file(path, buf, sizeof buf);
    if (n < 0 && errno != ENOENT) {
        fprintf(stderr, "satmd-ctrl: error: --config-file %s: %s\n", path, read_error(errno));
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

void ctrl_config_init(ctrl_config_t *c, const ctrl_opts_t *o, const ctl_config_t *running)
{
    memset(c, 0, sizeof *c);
    c->path = o->config_file;
    c->boot_code = o->store_boot;
    c->quiet = o->quiet;
    ctl_cfgsrv_init(&c->srv, running, o->store_boot == CTRL_STORE_NONE ? CTL_STORE_EMPTY
                                                                       : (ctl_store_status_t)o->store_boot);
    if (o->product) {
        ctl_config_product(&c->product);
        ctl_cfgsrv_set_defaults(&c->srv, &c->product);
    }
    ctl_cfgsrv_allow_writes(&c->srv, (uint32_t)o->writer_id); /* 0: off */
}

/* the block in c->block to PATH via PATH.tmp + rename; 0 or -1 with errno.
 * PATH.tmp is opened without blocking (a FIFO there fails with ENXIO instead
 * of waiting for a reader) and must be a regular file. */
static int write_block(const ctrl_config_t *c, const uint8_t *block, size_t n)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", c->path);
    const int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_NONBLOCK | O_NOCTTY | O_CLOEXEC, 0644);
    if (fd < 0)
        return -1;
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        close(fd);
        errno = EINVAL;
        return -1;
    }
    const int ok = write(fd, block, n) == (ssize_t)n;
    const int err = errno;
    const int flushed = ok && fsync(fd) == 0;
    const int err2 = errno;
    if (close(fd) != 0 || !ok || !flushed) {
        errno = !ok ? err : !flushed ? err2 : errno;
        unlink(tmp);
        return -1;
    }
    return rename(tmp, c->path);
}

/* ---- the writer thread (c->async) ---------------------------------------------- */
static void *writer_main(void *arg)
{
    ctrl_config_t *c = arg;
    c->write_rc = write_block(c, c->write_copy, c->write_n);
    c->write_errno = c->write_rc != 0 ? errno : 0;
    __atomic_store_n(&c->write_state, 2, __ATOMIC_RELEASE);
    return NULL;
}

/* start the write of c->block on a thread at normal priority (the loop's is
 * SCHED_FIFO: a thread inherits it unless told otherwise) with a small stack
 * (under mlockall every page of it is locked); -1 when none can be started */
static int writer_start(ctrl_config_t *c, size_t n)
{
    memcpy(c->write_copy, c->block, n);
    c->write_n = n;
    __atomic_store_n(&c->write_state, 1, __ATOMIC_RELEASE);
    pthread_attr_t at;
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    pthread_t th;
    int rc = pthread_attr_init(&at);
    if (rc == 0) {
        (void)pthread_attr_setstacksize(&at, 64u * 1024u);
        (void)pthread_attr_setinheritsched(&at, PTHREAD_EXPLICIT_SCHED);
        (void)pthread_attr_setschedpolicy(&at, SCHED_OTHER);
        (void)pthread_attr_setschedparam(&at, &sp);
        rc = pthread_create(&th, &at, writer_main, c);
        pthread_attr_destroy(&at);
    }
    if (rc != 0) {
        __atomic_store_n(&c->write_state, 0, __ATOMIC_RELEASE);
        return -1;
    }
    c->writer = th;
    return 0;
}

bool ctrl_config_saving(const ctrl_config_t *c)
{
    /* 1 running, 2 ended and not yet answered; only the loop sets it back to 0 */
    return __atomic_load_n(&c->write_state, __ATOMIC_ACQUIRE) != 0;
}

bool ctrl_config_save_done(ctrl_config_t *c, ctl_cfg_result_t *r, double wait)
{
    if (!ctrl_config_saving(c))
        return false;
    const struct timespec nap = {0, 1000000L}; /* 1 ms */
    while (__atomic_load_n(&c->write_state, __ATOMIC_ACQUIRE) != 2) {
        if (wait <= 0.0)
            return false;
        nanosleep(&nap, NULL);
        wait -= 1e-3;
    }
    pthread_join(c->writer, NULL);
    __atomic_store_n(&c->write_state, 0, __ATOMIC_RELEASE);
    *r = CTL_CFG_WRITE;
    if (c->write_rc != 0) {
        c->save_errno = c->write_errno;
        c->write_failures++;
        *r = ctl_cfgsrv_write_failed(&c->srv);
    }
    return true;
}

int ctrl_config_store_last(const ctrl_config_t *c)
{
    return c->path == NULL ? CTRL_STORE_NONE : (int)c->srv.last_load;
}

uint32_t ctrl_config_fallbacks(const ctrl_config_t *c)
{
    return (c->boot_code != CTRL_STORE_NONE && c->boot_code != (int)CTL_STORE_OK) ? 1u : 0u;
}

const char *ctrl_config_op_name(int op)
{
    static const char *const ops[] = {"get", "set", "save", "load", "defaults", "reinit", "rearm"};
    return op >= 0 && op < (int)CTL_CFG_OP_COUNT ? ops[op] : "?";
}

static void range_reason(const ctrl_config_t *c, int op, double value, char *buf, size_t len)
{
    char range[160];
    if (op == (int)CTL_CFG_REARM) {
        snprintf(buf, len, "nothing to re-arm: the fail-safe is not latched");
    } else if (c->srv.bad != NULL) {
        satmd_param_range_text(c->srv.bad, range, sizeof range);
        if (op == (int)CTL_CFG_SET)
            snprintf(buf, len, "%s=%g outside %s", c->srv.bad->key, value, range);
        else
            snprintf(buf, len, "the staged configuration's %s is outside %s (now %g)",
                     c->srv.bad->key, range, (double)ctl_param_get(&c->srv.staged, c->srv.bad));
    }
}

void ctrl_config_reason(const ctrl_config_t *c, ctl_cfg_result_t r, int op, double value,
                        const char *unknown, char *buf, size_t len)
{
    buf[0] = '\0';
    switch (r) {
    case CTL_CFG_UNKNOWN:
        snprintf(buf, len, "unknown %s (satmd-ctrl --print-config lists them)", unknown);
        break;
    case CTL_CFG_RANGE:
        range_reason(c, op, value, buf, len);
        break;
    case CTL_CFG_STORE:
        if (c->path == NULL)
            snprintf(buf, len, "no store: satmd-ctrl runs without --config-file");
        else
            snprintf(buf, len, "%s: %s", c->path,
                     op == (int)CTL_CFG_SAVE ? read_error(c->save_errno)
                     : (c->load_errno != 0 && c->load_errno != ENOENT) ? read_error(c->load_errno)
                                                                       : ctl_store_status_name(c->srv.last_load));
        break;
    case CTL_CFG_BAD_OP:
        snprintf(buf, len, "op %d unknown (0 get, 1 set, 2 save, 3 load, 4 defaults, 5 reinit, "
                           "6 rearm)", op);
        break;
    case CTL_CFG_INIT:
        snprintf(buf, len, "the controller refused to re-initialise");
        break;
    case CTL_CFG_DENIED:
    case CTL_CFG_SENDER:
        ctrl_config_auth_reason(c->srv.auth.writer, c->sender_raw, buf, len);
        break;
    default:
        break;
    }
}

ctl_cfg_result_t ctrl_config_serve(ctrl_config_t *c, ctl_t *ctl, uint32_t sender, ctl_cfg_op_t op,
                                   uint32_t index, float value, float *value_out)
{
    c->last_sender = sender; /* the core's authorisation takes it */
    c->sender_raw = (int)sender; /* the reason names it (the LCM port puts the wire's id here) */
    /* without --config-file there is no store: the server refuses SAVE and LOAD */
    uint8_t *store = c->path != NULL ? c->block : NULL;
    long n = (long)sizeof c->block;
    /* the file is touched only for the authorised writer: the server refuses
     * (and counts) every other LOAD without it (ctl_auth_check counts nothing) */
    if (op == CTL_CFG_LOAD && store != NULL &&
        ctl_auth_check(&c->srv.auth, sender) == CTL_AUTH_OK) {
        n = read_file(c->path, c->block, sizeof c->block);
        c->load_errno = n < 0 ? errno : 0;
    }
    ctl_cfg_result_t r = ctl_cfgsrv_handle(&c->srv, ctl, sender, op, index, value, value_out, store,
                                           n < 0 ? 0u : (size_t)n);
    if (r == CTL_CFG_WRITE && c->async && writer_start(c, ctl_store_size()) == 0)
        return r; /* in flight (ctrl_config_saving): answered by ctrl_config_save_done */
    if (r == CTL_CFG_WRITE && write_block(c, c->block, ctl_store_size()) != 0) {
        c->save_errno = errno;
        c->write_failures++;
        r = ctl_cfgsrv_write_failed(&c->srv);
    }
    return r;
}

void ctrl_config_auth_reason(uint32_t writer, int sender, char *buf, size_t len)
{
    if (writer == 0u)
        snprintf(buf, len, "writes are disabled on this controller (start satmd-ctrl with "
                           "--allow-writes ID)");
    else if (sender <= 0)
        snprintf(buf, len, "anonymous request (sender %d: ids 0 and below are anonymous) refused: "
                 "the authorised writer is %u", sender, (unsigned)writer);
    else
        snprintf(buf, len, "sender %d is not the authorised writer (%u)", sender, (unsigned)writer);
}
