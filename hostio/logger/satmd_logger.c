/*
 * satmd-logger: record every LCM channel to a log file in the lcm-logger
 * format (liblcm's eventlog writer), without dropping under load.
 *
 * lcm-logger dispatches through a subscription queue of LCM's default depth
 * (30 messages); on a busy 2-core machine a logger descheduled for about a
 * millisecond of lockstep traffic loses messages (measured: 0.1-0.7 % of
 * 20000 small messages). Here the queue is unbounded and events are written
 * from the handler; the file is flushed every --flush-ms and on exit.
 *
 * On a udpm URL the logger reads the group's socket itself, every --pace-ms, and
 * never sleeps on it: a receiver blocked on the socket is woken by every datagram,
 * and in a lockstep run those wake-ups were inter-processor interrupts raised on
 * the rig's and controller's CPU, about 7 us of each 30 us frame (measured: 65x
 * real time with the logger listening, 80-88x with it on another port). The
 * kernel keeps the datagrams meanwhile (recv_buf_size of the URL) and stamps
 * each on arrival (SO_TIMESTAMP), so the log's times are the receive times as
 * before. Fragmented messages (udpm "LC03") are reassembled here.
 * SATMD_LCM_DIRECT=0, or a URL that is not udpm: liblcm's receive path.
 *
 *   satmd-logger [--lcm-url URL] [--flush-ms MS] [--pace-ms MS] FILE   (SIGINT/SIGTERM: stop)
 */
#define _GNU_SOURCE
#include <errno.h>
#include <inttypes.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "satmd_io/stop_signals.h"
#include "satmd_io/lcm_url.h"
#include "satmd_io/rt_util.h"
#include "satmd_io/udpm_direct.h"

typedef struct {
    lcm_eventlog_t *log;
    const char *path;
    int64_t events;
    int64_t write_errors;
    int first_errno;    /* errno of the first write error (0: none) */
    int64_t bad;        /* direct: datagrams that are not udpm LCM packets */
    int64_t incomplete; /* direct: fragmented messages given up before complete */
} logger_t;

/* a write that failed: counted, the first one said at once (the log is incomplete) */
static void write_failed(logger_t *l)
{
    if (l->write_errors++ == 0) {
        l->first_errno = errno;
        fprintf(stderr, "satmd-logger: error: %s: write failed: %s (the log is incomplete)\n",
                l->path, strerror(errno));
    }
}

static void write_event(logger_t *l, int64_t utime, const char *channel, void *data, uint32_t size)
{
    lcm_eventlog_event_t ev;
    ev.eventnum = l->events;
    ev.timestamp = utime;
    ev.channellen = (int32_t)strlen(channel);
    ev.datalen = (int32_t)size;
    ev.channel = (char *)channel;
    ev.data = data;
    if (lcm_eventlog_write_event(l->log, &ev) != 0)
        write_failed(l);
    else
        l->events++;
}

/* the buffered events to the file; a failure (disk full ...) is a write error */
static void log_flush(logger_t *l)
{
    if (fflush(l->log->f) != 0)
        write_failed(l);
}

/* ---- direct receive on udpm ----------------------------------------------------- */
#define CHANNEL_MAX 63          /* liblcm's LCM_MAX_CHANNEL_NAME_LENGTH */
#define FRAG_SLOTS 16           /* fragmented messages being put together at once */
#define MSG_MAX (64u << 20)     /* largest fragmented message taken [bytes] */

typedef struct {
    bool used;
    struct sockaddr_in from;
    uint32_t seqno, size, remaining;
    uint64_t age;
    int64_t utime;
    char channel[CHANNEL_MAX + 1];
    uint8_t *data;
} frag_slot_t;

static frag_slot_t g_frag[FRAG_SLOTS];
static uint64_t g_frag_clock;

static uint32_t be32(const uint8_t *p)
{
    uint32_t v;
    memcpy(&v, p, 4);
    return ntohl(v);
}

static uint16_t be16(const uint8_t *p)
{
    uint16_t v;
    memcpy(&v, p, 2);
    return ntohs(v);
}

static void frag_free(frag_slot_t *s)
{
    free(s->data);
    memset(s, 0, sizeof *s);
}

/* one LC03 fragment: [magic seqno size offset no(16) count(16)] (channel NUL) data */
static void take_fragment(logger_t *l, const uint8_t *p, size_t n, const struct sockaddr_in *from,
                          int64_t utime)
{
    if (n < 20) {
        l->bad++;
        return;
    }
    uint32_t seqno = be32(p + 4), size = be32(p + 8), off = be32(p + 12);
    uint16_t no = be16(p + 16), count = be16(p + 18);
    const uint8_t *data = p + 20;
    size_t len = n - 20;
    const char *channel = NULL;
    if (no == 0) {
        channel = (const char *)data;
        size_t cl = strnlen(channel, len);
        if (cl == len || cl > CHANNEL_MAX) {
            l->bad++;
            return;
        }
        data += cl + 1;
        len -= cl + 1;
    }
    if (count == 0 || no >= count || size > MSG_MAX || (uint64_t)off + len > size) {
        l->bad++;
        return;
    }
    frag_slot_t *s = NULL, *oldest = &g_frag[0];
    for (int i = 0; i < FRAG_SLOTS && s == NULL; i++) {
        frag_slot_t *c = &g_frag[i];
        if (c->used && c->seqno == seqno && c->from.sin_addr.s_addr == from->sin_addr.s_addr &&
            c->from.sin_port == from->sin_port)
            s = c;
        else if (!c->used || (oldest->used && c->age < oldest->age))
            oldest = c;
    }
    if (s == NULL) {
        if (oldest->used) {
            l->incomplete++;
            frag_free(oldest);
        }
        s = oldest;
        s->data = malloc(size ? size : 1);
        if (s->data == NULL) {
            l->incomplete++;
            return;
        }
        s->used = true;
        s->from = *from;
        s->seqno = seqno;
        s->size = size;
        s->remaining = count;
    } else if (s->size != size) {
        l->bad++;
        return;
    }
    s->age = ++g_frag_clock;
    if (channel != NULL)
        memcpy(s->channel, channel, strlen(channel) + 1); /* checked <= CHANNEL_MAX above */
    memcpy(s->data + off, data, len);
    s->utime = utime;
    if (--s->remaining == 0) {
        write_event(l, s->utime, s->channel, s->data, s->size);
        frag_free(s);
    }
}

/* Take every datagram queued on the socket; returns how many. */
static int direct_drain(logger_t *l, int fd)
{
    static uint8_t buf[65536];
    int got = 0;
    for (;;) {
        struct sockaddr_in from;
        struct iovec iov = {buf, sizeof buf - 1};
        char ctrl[64];
        struct msghdr msg;
        memset(&msg, 0, sizeof msg);
        msg.msg_name = &from;
        msg.msg_namelen = sizeof from;
        msg.msg_iov = &iov;
        msg.msg_iovlen = 1;
        msg.msg_control = ctrl;
        msg.msg_controllen = sizeof ctrl;
        ssize_t n = recvmsg(fd, &msg, 0);
        if (n < 0)
            return got;
        got++;
        int64_t utime = 0;
        for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c != NULL; c = CMSG_NXTHDR(&msg, c))
            if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP) {
                struct timeval tv;
                memcpy(&tv, CMSG_DATA(c), sizeof tv);
                utime = (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
            }
        if (utime == 0)
            utime = rt_wall_utime();
        const char *channel;
        const uint8_t *payload;
        uint32_t size;
        bool fragment;
        if (udpm_parse_short(buf, (size_t)n, &channel, &payload, &size, &fragment)) {
            if (strlen(channel) > CHANNEL_MAX)
                l->bad++;
            else
                write_event(l, utime, channel, (void *)payload, size);
        } else if (fragment) {
            take_fragment(l, buf, (size_t)n, &from, utime);
        } else {
            l->bad++;
        }
    }
}

static void on_any(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    write_event(user, rbuf->recv_utime, channel, rbuf->data, rbuf->data_size);
}

/* the liblcm receive path: a subscription to every channel, queue unbounded */
static void run_liblcm(logger_t *l, lcm_t *lcm, int sfd, long flush_ms)
{
    lcm_subscription_t *sub = lcm_subscribe(lcm, ".*", on_any, l);
    lcm_subscription_set_queue_capacity(sub, 0); /* unbounded: never drop */
    struct pollfd pf[2] = {{sfd, POLLIN, 0}, {lcm_get_fileno(lcm), POLLIN, 0}};
    for (;;) {
        int r = poll(pf, 2, (int)flush_ms);
        if (r < 0 && errno != EINTR)
            break;
        if (r > 0 && (pf[0].revents & POLLIN))
            break;
        if (r > 0 && (pf[1].revents & POLLIN))
            lcm_handle(lcm);
        else
            log_flush(l);
    }
    /* take what is still queued, then close */
    while (lcm_handle_timeout(lcm, 50) > 0) {
    }
    lcm_unsubscribe(lcm, sub);
}

/* the direct path: wake every pace_ms (never on the socket), take what is queued */
static void run_direct(logger_t *l, int fd, int sfd, long flush_ms, long pace_ms)
{
    struct pollfd ps = {sfd, POLLIN, 0};
    double next_flush_us = rt_mono_us() + 1e3 * (double)flush_ms;
    for (;;) {
        int r = poll(&ps, 1, (int)pace_ms);
        if (r < 0 && errno != EINTR)
            break;
        if (r > 0 && (ps.revents & POLLIN))
            break;
        direct_drain(l, fd);
        if (rt_mono_us() >= next_flush_us) {
            log_flush(l);
            next_flush_us = rt_mono_us() + 1e3 * (double)flush_ms;
        }
    }
    /* take what is still queued and what comes within 50 ms, then close */
    struct pollfd pd = {fd, POLLIN, 0};
    do
        direct_drain(l, fd);
    while (poll(&pd, 1, 50) > 0);
    for (int i = 0; i < FRAG_SLOTS; i++)
        if (g_frag[i].used) {
            l->incomplete++;
            frag_free(&g_frag[i]);
        }
}

/* flush, sync (a device or pipe that cannot be synced counts as written) and close */
static void close_log(logger_t *l)
{
    log_flush(l);
    if (ferror(l->log->f) && l->write_errors == 0)
        write_failed(l);
    if (fsync(fileno(l->log->f)) != 0 && errno != EINVAL && errno != EROFS)
        write_failed(l);
    lcm_eventlog_destroy(l->log);
}

int main(int argc, char **argv)
{
    const char *url = getenv("LCM_DEFAULT_URL");
    const char *path = NULL;
    long flush_ms = 100, pace_ms = 1;
    const char *use = "usage: satmd-logger [--lcm-url URL] [--flush-ms MS >= 1] [--pace-ms 1..1000] FILE\n";
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--lcm-url") == 0 && i + 1 < argc)
            url = argv[++i];
        else if (strncmp(argv[i], "--lcm-url=", 10) == 0)
            url = argv[i] + 10;
        else if (strcmp(argv[i], "--flush-ms") == 0 && i + 1 < argc)
            flush_ms = strtol(argv[++i], NULL, 10);
        else if (strcmp(argv[i], "--pace-ms") == 0 && i + 1 < argc)
            pace_ms = strtol(argv[++i], NULL, 10);
        else if (argv[i][0] == '-') {
            fprintf(stderr, "satmd-logger: error: unknown option '%s'\n%s", argv[i], use);
            return 2;
        } else
            path = argv[i];
    }
    if (path == NULL || flush_ms < 1 || pace_ms < 1 || pace_ms > 1000) {
        fprintf(stderr, "%s", use);
        return 2;
    }
    char url_err[300];
    if (lcm_url_check(url, url_err, sizeof url_err) != 0) {
        fprintf(stderr, "satmd-logger: error: %s\n", url_err);
        return 2;
    }
    int sfd = stop_signals_open();

    logger_t l = {0};
    l.path = path;
    l.log = lcm_eventlog_create(path, "w");
    if (l.log == NULL) {
        fprintf(stderr, "satmd-logger: error: cannot write '%s': %s\n", path, strerror(errno));
        return 1;
    }
    int fd = udpm_direct_open(url, true);
    if (fd >= 0) {
        run_direct(&l, fd, sfd, flush_ms, pace_ms);
        close(fd);
    } else {
        lcm_t *lcm = lcm_create(url);
        if (lcm == NULL) {
            fprintf(stderr, "satmd-logger: error: cannot create LCM on '%s'\n", url ? url : "(default)");
            return 1;
        }
        run_liblcm(&l, lcm, sfd, flush_ms);
        lcm_destroy(lcm);
    }
    close_log(&l);
    fprintf(stderr, "satmd-logger: %" PRId64 " events written to %s, %" PRId64 " write errors",
            l.events, path, l.write_errors);
    if (fd >= 0)
        fprintf(stderr, "; read from the udpm socket every %ld ms: %" PRId64 " datagrams not LCM, %" PRId64
                        " fragmented messages incomplete", pace_ms, l.bad, l.incomplete);
    fprintf(stderr, "\n");
    if (l.write_errors)
        fprintf(stderr, "satmd-logger: error: %s: %" PRId64 " write errors, the first: %s; "
                        "the log is incomplete\n", path, l.write_errors, strerror(l.first_errno));
    return l.write_errors ? 1 : 0;
}
