/* Reading an LCM udpm group's socket directly: see udpm_direct.h. */
#define _GNU_SOURCE
#include "satmd_io/udpm_direct.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

int udpm_direct_open(const char *url, bool timestamps)
{
    const char *e = getenv("SATMD_LCM_DIRECT");
    if (e != NULL && strcmp(e, "0") == 0)
        return -1;
    char addr[64] = "239.255.76.67";
    unsigned long port = 7667;
    long rcvbuf = 0;
    if (url != NULL && *url != '\0') {
        if (strncmp(url, "udpm://", 7) != 0)
            return -1;
        const char *h = url + 7, *colon = strchr(h, ':'), *q = strchr(h, '?');
        if (colon != NULL && q != NULL && colon > q)
            colon = NULL; /* a ':' in the options is not the port */
        const char *hend = colon ? colon : q ? q : h + strlen(h);
        if (hend > h) {
            if ((size_t)(hend - h) >= sizeof addr)
                return -1;
            memcpy(addr, h, (size_t)(hend - h));
            addr[hend - h] = '\0';
        }
        if (colon != NULL)
            port = strtoul(colon + 1, NULL, 10);
        for (const char *o = q; o != NULL; o = strchr(o + 1, '&'))
            if (strncmp(o + 1, "recv_buf_size=", 14) == 0)
                rcvbuf = strtol(o + 15, NULL, 10);
    }
    struct in_addr group;
    if (port == 0 || port > 65535 || inet_aton(addr, &group) == 0)
        return -1;
    int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd < 0)
        return -1;
    int one = 1, zero = 0;
    struct sockaddr_in sa;
    memset(&sa, 0, sizeof sa);
    sa.sin_family = AF_INET;
    sa.sin_addr.s_addr = htonl(INADDR_ANY);
    sa.sin_port = htons((uint16_t)port);
    struct ip_mreq mr;
    mr.imr_multiaddr = group;
    mr.imr_interface.s_addr = htonl(INADDR_ANY);
    if (setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0 ||
        bind(fd, (struct sockaddr *)&sa, sizeof sa) != 0 ||
        setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mr, sizeof mr) != 0) {
        close(fd);
        return -1;
    }
    (void)setsockopt(fd, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero); /* this group only */
    if (timestamps)
        (void)setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof one);
    if (rcvbuf > 0) {
        int v = (int)rcvbuf;
        /* root may exceed net.core.rmem_max; otherwise the kernel caps it */
        if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &v, sizeof v) != 0)
            (void)setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &v, sizeof v);
    }
    return fd;
}

bool udpm_parse_short(const uint8_t *buf, size_t n, const char **channel, const uint8_t **payload,
                      uint32_t *payload_size, bool *is_fragment)
{
    *is_fragment = false;
    if (n < 9)
        return false;
    uint32_t magic;
    memcpy(&magic, buf, sizeof magic);
    magic = ntohl(magic);
    if (magic != UDPM_MAGIC_SHORT) {
        *is_fragment = magic == UDPM_MAGIC_LONG;
        return false;
    }
    const char *ch = (const char *)buf + 8;
    const size_t cl = strnlen(ch, n - 8);
    if (cl == n - 8)
        return false; /* no NUL after the channel name */
    *channel = ch;
    *payload = buf + 8 + cl + 1;
    *payload_size = (uint32_t)(n - 8 - cl - 1);
    return true;
}
