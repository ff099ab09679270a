/*
 * satmd: a raw SocketCAN socket, the way both Linux ends use it
 * (satmd-ctrl --can IFACE and rig-emu --can IFACE).
 *
 *   - CAN_RAW bound to one interface, non-blocking;
 *   - kernel receive filters (id/mask pairs: coarse identifier blocks, so
 *     that unknown identifiers inside a block still reach the codec and are
 *     counted, while the node's own traffic is filtered in the kernel);
 *   - error frames enabled (CAN_RAW_ERR_FILTER = all classes) and counted;
 *   - SO_RXQ_OVFL: the kernel's count of frames dropped on this socket's
 *     receive queue, read from every recvmsg();
 *   - SO_TIMESTAMPNS: the kernel's receive time stamp of every frame;
 *   - bounded retry on ENOBUFS/EAGAIN when sending (the vcan/qdisc queue
 *     full), then the frame is dropped and counted, never a blocked loop.
 */
#ifndef SATMD_CAN_SOCKET_H
#define SATMD_CAN_SOCKET_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* A classic CAN data frame as the socket carries it. hostio knows no wire: the
 * codec (satmd/can_codec.h) has its own frame type, and its users copy. */
typedef struct {
    uint32_t id;  /* 11-bit identifier */
    uint8_t dlc;  /* 0..8 */
    uint8_t data[8];
} cansock_frame_t;

/* matches no frame (cansock_replay_lockstep) */
#define CANSOCK_NO_ID 0xFFFFFFFFu

typedef struct {
    uint32_t id;   /* standard identifier to match */
    uint32_t mask; /* bits of the identifier that must match (0x7FF: exactly id) */
} cansock_filter_t;

typedef struct {
    int fd;
    char iface[32];
    int tx_attempts;            /* sends tried per frame before it is dropped (>= 1) */
    int tx_wait_us;             /* wait between attempts [us] */
    /* the send call (NULL: write(2) on fd); a test puts its own here to make the
     * kernel's ENOBUFS / EAGAIN happen on demand */
    long (*tx_write)(int fd, const void *buf, unsigned long len);
    /* counters, cumulative since open */
    uint64_t rx_frames;         /* data frames delivered (standard id, DLC <= 8) */
    uint64_t rx_error_frames;   /* error frames (CAN_ERR_FLAG) */
    uint64_t rx_other;          /* extended / RTR / oversize frames (not in the database) */
    uint32_t rx_kernel_drops;   /* SO_RXQ_OVFL drops since open */
    uint32_t last_err_class;    /* CAN_ERR_* class bits of the newest error frame */
    uint64_t tx_frames;         /* frames sent */
    uint64_t tx_retries;        /* extra attempts after ENOBUFS/EAGAIN */
    uint64_t tx_dropped;        /* frames given up after tx_attempts */
    uint64_t tx_errors;         /* other send errors */
    /* internal */
    bool have_ovfl_base;
    uint32_t ovfl_base;
    /* replay (iface "replay:IN,OUT", can_replay.c): no socket */
    bool replay;
    bool replay_gated;          /* the hold frame was delivered: hold until the release is sent */
    uint32_t replay_hold_id;    /* cansock_replay_lockstep; CANSOCK_NO_ID: never hold */
    uint32_t replay_release_id;
    void *replay_in, *replay_out; /* FILE * */
} cansock_t;

typedef enum {
    CANSOCK_NONE = 0,  /* nothing to read now */
    CANSOCK_DATA = 1,  /* *f is a classic data frame (standard id, DLC <= 8) */
    CANSOCK_ERROR = 2, /* an error frame (counted; class in last_err_class) */
    CANSOCK_OTHER = 3, /* extended/RTR frame: not ours (caller counts it as unknown id) */
    CANSOCK_FAIL = -1  /* socket error (errno) */
} cansock_rx_kind_t;

/* Open and bind. On failure returns -1 with a one-line reason in err
 * (e.g. "vcan0: no such interface (create it: ip link add dev vcan0 type vcan)").
 *
 * iface "replay:IN,OUT" opens no socket: the frames come from the candump -l
 * log IN ("(time) iface ID#DATA" per line, filters applied), delivered like a
 * rig in lockstep when the caller names the frames (cansock_replay_lockstep:
 * after the hold frame nothing more until the release frame has been sent),
 * and every sent frame is appended to OUT as "ID#DATA". For running a
 * controller on recorded frames without a CAN kernel (make test-target).
 */
int cansock_open(cansock_t *s, const char *iface, const cansock_filter_t *filters,
                 size_t n_filters, char *err, size_t err_len);

/* One frame if available (never blocks). t_ns: kernel receive time stamp
 * (CLOCK_REALTIME, ns), or 0 if the kernel gave none. */
cansock_rx_kind_t cansock_recv(cansock_t *s, cansock_frame_t *f, uint64_t *t_ns);

/* Send with the bounded retry. Returns 0 when sent, -1 when dropped. */
int cansock_send(cansock_t *s, const cansock_frame_t *f);

/* A replay (iface "replay:...") delivered in lockstep: after a frame with
 * identifier hold_id nothing more until a frame with release_id has been sent
 * (the controller: RIG_SYNC, CTRL_CMD). No effect on a socket. */
void cansock_replay_lockstep(cansock_t *s, uint32_t hold_id, uint32_t release_id);


void cansock_close(cansock_t *s);

/* can_replay.c, behind the same calls */
int canreplay_open(cansock_t *s, const char *spec, const cansock_filter_t *filters,
                   size_t n_filters, char *err, size_t err_len);
cansock_rx_kind_t canreplay_recv(cansock_t *s, cansock_frame_t *f, uint64_t *t_ns);
int canreplay_send(cansock_t *s, const cansock_frame_t *f);
void canreplay_close(cansock_t *s);

/* Name of an error-frame class bit set, e.g. "bus-off,ack" (static buffer). */
const char *cansock_err_class_name(uint32_t cls);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CAN_SOCKET_H */
