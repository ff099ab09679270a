/* satmd: raw SocketCAN socket (see can_socket.h). */
#define _GNU_SOURCE
#include "satmd_io/can_socket.h"

#include <errno.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#ifndef SO_RXQ_OVFL
#define SO_RXQ_OVFL 40
#endif

#define MAX_FILTERS 16

int cansock_open(cansock_t *s, const char *iface, const cansock_filter_t *filters,
                 size_t n_filters, char *err, size_t err_len)
{
    memset(s, 0, sizeof *s);
    s->replay_hold_id = CANSOCK_NO_ID;
    s->replay_release_id = CANSOCK_NO_ID;
    s->fd = -1;
    s->tx_attempts = 20;
    s->tx_wait_us = 100;
    if (iface != NULL && strncmp(iface, "replay:", 7) == 0)
        return canreplay_open(s, iface + 7, filters, n_filters, err, err_len);
    if (iface == NULL || strlen(iface) == 0 || strlen(iface) >= sizeof s->iface || strlen(iface) >= IFNAMSIZ) {
        snprintf(err, err_len, "CAN interface name '%s' is empty or longer than %d characters",
                 iface ? iface : "", IFNAMSIZ - 1);
        return -1;
    }
    snprintf(s->iface, sizeof s->iface, "%s", iface);
    if (n_filters > MAX_FILTERS) {
        snprintf(err, err_len, "%zu CAN filters requested, at most %d", n_filters, MAX_FILTERS);
        return -1;
    }
    int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        snprintf(err, err_len,
                 "socket(PF_CAN, CAN_RAW): %s (this kernel has no CAN support: modprobe can-raw, "
                 "or run in the test VM: make test-vcan)",
                 strerror(errno));
        return -1;
    }
    unsigned ifindex = if_nametoindex(iface);
    if (ifindex == 0) {
        snprintf(err, err_len,
                 "%s: no such interface (create it: ip link add dev %s type vcan && "
                 "ip link set %s up)",
                 iface, iface, iface);
        close(fd);
        return -1;
    }
    struct can_filter kf[MAX_FILTERS];
    for (size_t i = 0; i < n_filters; ++i) {
        /* standard frames only: EFF bit in the mask and clear in the id; RTR too */
        kf[i].can_id = filters[i].id & CAN_SFF_MASK;
        kf[i].can_mask = (filters[i].mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    if (n_filters > 0 &&
        setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, kf, (socklen_t)(n_filters * sizeof kf[0])) != 0) {
        snprintf(err, err_len, "CAN_RAW_FILTER: %s", strerror(errno));
        close(fd);
        return -1;
    }
    can_err_mask_t em = CAN_ERR_MASK;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em) != 0) {
        snprintf(err, err_len, "CAN_RAW_ERR_FILTER: %s", strerror(errno));
        close(fd);
        return -1;
    }
    int one = 1;
    if (setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0 ||
        setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0) {
        snprintf(err, err_len, "SO_RXQ_OVFL/SO_TIMESTAMPNS: %s", strerror(errno));
        close(fd);
        return -1;
    }
    /* a deeper receive queue than the default: a sweep is bursty under TCG */
    int rcvbuf = 1 << 20;
    (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        snprintf(err, err_len, "bind %s: %s", iface, strerror(errno));
        close(fd);
        return -1;
    }
    s->fd = fd;
    return 0;
}

cansock_rx_kind_t cansock_recv(cansock_t *s, cansock_frame_t *f, uint64_t *t_ns)
{
    if (s->replay)
        return canreplay_recv(s, f, t_ns);
    struct can_frame cf;
    struct iovec iov = {&cf, sizeof cf};
    char ctrl[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t)) + 64];
    struct msghdr mh;
    memset(&mh, 0, sizeof mh);
    mh.msg_iov = &iov;
    mh.msg_iovlen = 1;
    mh.msg_control = ctrl;
    mh.msg_controllen = sizeof ctrl;
    ssize_t n = recvmsg(s->fd, &mh, MSG_DONTWAIT);
    if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)
            return CANSOCK_NONE;
        return CANSOCK_FAIL;
    }
    *t_ns = 0;
    for (struct cmsghdr *c = CMSG_FIRSTHDR(&mh); c != NULL; c = CMSG_NXTHDR(&mh, c)) {
        if (c->cmsg_level != SOL_SOCKET)
            continue;
        if (c->cmsg_type == SO_TIMESTAMPNS) {
            struct timespec ts;
            memcpy(&ts, CMSG_DATA(c), sizeof ts);
            *t_ns = (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
        } else if (c->cmsg_type == SO_RXQ_OVFL) {
            uint32_t drops;
            memcpy(&drops, CMSG_DATA(c), sizeof drops);
            /* the count is per socket since creation; the first value is our base */
            if (!s->have_ovfl_base) {
                s->have_ovfl_base = true;
                s->ovfl_base = 0;
            }
            s->rx_kernel_drops = drops - s->ovfl_base;
        }
    }
    if ((size_t)n != sizeof cf) {
        s->rx_other++;
        return CANSOCK_OTHER;
    }
    if (cf.can_id & CAN_ERR_FLAG) {
        s->rx_error_frames++;
        s->last_err_class = cf.can_id & CAN_ERR_MASK;
        return CANSOCK_ERROR;
    }
    if (cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) {
        s->rx_other++;
        return CANSOCK_OTHER;
    }
    f->id = cf.can_id & CAN_SFF_MASK;
    f->dlc = cf.can_dlc > 8 ? 8 : cf.can_dlc;
    memset(f->data, 0, sizeof f->data);
    memcpy(f->data, cf.data, f->dlc);
    f->dlc = cf.can_dlc; /* keep what came: the codec rejects DLC != 8 */
    s->rx_frames++;
    return CANSOCK_DATA;
}

int cansock_send(cansock_t *s, const cansock_frame_t *f)
{
    if (s->replay)
        return canreplay_send(s, f);
    struct can_frame cf;
    memset(&cf, 0, sizeof cf);
    cf.can_id = f->id & CAN_SFF_MASK;
    cf.can_dlc = f->dlc > 8 ? 8 : f->dlc;
    memcpy(cf.data, f->data, cf.can_dlc);
    for (int attempt = 0; attempt < s->tx_attempts; ++attempt) {
        ssize_t n = s->tx_write ? (ssize_t)s->tx_write(s->fd, &cf, sizeof cf) : write(s->fd, &cf, sizeof cf);
        if (n == (ssize_t)sizeof cf) {
            s->tx_frames++;
            return 0;
        }
        if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
            if (attempt + 1 < s->tx_attempts) {
                s->tx_retries++;
                struct pollfd pf = {s->fd, POLLOUT, 0};
                (void)poll(&pf, 1, 0);
                struct timespec ts = {0, (long)s->tx_wait_us * 1000L};
                nanosleep(&ts, NULL);
            }
            continue;
        }
        s->tx_errors++;
        s->tx_dropped++;
        return -1;
    }
    s->tx_dropped++;
    return -1;
}

void cansock_close(cansock_t *s)
{
    if (s->replay) {
        canreplay_close(s);
        return;
    }
    if (s->fd >= 0)
        close(s->fd);
    s->fd = -1;
}

const char *cansock_err_class_name(uint32_t cls)
{
    static char buf[160];
    static const struct {
        uint32_t bit;
        const char *name;
    } names[] = {{CAN_ERR_TX_TIMEOUT, "tx-timeout"}, {CAN_ERR_LOSTARB, "lost-arbitration"},
                 {CAN_ERR_CRTL, "controller"},       {CAN_ERR_PROT, "protocol"},
                 {CAN_ERR_TRX, "transceiver"},       {CAN_ERR_ACK, "no-ack"},
                 {CAN_ERR_BUSOFF, "bus-off"},        {CAN_ERR_BUSERROR, "bus-error"},
                 {CAN_ERR_RESTARTED, "restarted"}};
    buf[0] = '\0';
    for (size_t i = 0; i < sizeof names / sizeof names[0]; ++i) {
        if (cls & names[i].bit) {
            if (buf[0])
                strncat(buf, ",", sizeof buf - strlen(buf) - 1);
            strncat(buf, names[i].name, sizeof buf - strlen(buf) - 1);
        }
    }
    if (!buf[0])
        snprintf(buf, sizeof buf, "none");
    return buf;
}
