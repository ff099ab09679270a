/*
 * satmd CAN node: the controller's side of msgs/satmd.dbc over the codec
 * (satmd/can_codec.h), for every port that has a CAN bus (the Linux process
 * on SocketCAN, the boards on bxCAN / FlexCAN). The port keeps only its
 * driver: it hands received frames to canode_receive(), a completed sample on
 * into the application's FIFO (canode_sample_slot), and supplies
 * canode_port_send() and canode_port_config(); everything the bus means lives
 * here.
 *
 *   receive    E2E check and alive counters (canc_rx_accept, counted by
 *              reason), the sensor frames RIG_ACCEL/LVDT/EXC/SYNC grouped
 *              into one sample, its seq through the sequence window
 *              (satmd/seq_window.h: a jump beyond 1000 samples or an older
 *              seq ignored unless 4 consecutive samples continue from it),
 *              the sample into the application's FIFO (satmd/ctl_app.h),
 *              RIG_TIME kept, OP_PARAM authorised by the controller's one
 *              write guard (cfg.auth, the configuration server's; a refusal
 *              is answered at once) and pushed up into the application's
 *              parameter queue (cfg.params), OP_CONFIG queued;
 *   parameters canode_param_result() acknowledges each request the loop
 *              took (port_param_result) with CTRL_PARAM_ACK, after the
 *              change pair CTRL_PARAM_CHANGE (old, new) when accepted; a
 *              request replaced in the queue by a newer one for the same
 *              parameter is answered SUPERSEDED, one the queue had no room
 *              for FULL; every answer echoes the requester (sender, token);
 *              the outcomes are counted by the queue;
 *   configuration canode_serve_config() serves the oldest queued OP_CONFIG
 *              on the port's server and store (canode_port_config) after the
 *              OP_PARAMs that came before it, and answers: the change pairs
 *              of every entry in force that changed, then CTRL_CONFIG_ACK;
 *   transmit   CTRL_CMD, CTRL_STATUS and CTRL_COUNTERS, each message with
 *              its own alive counter.
 *
 * Pure C99 like the core: no heap, no OS, the caller owns the canode_t
 * (static storage on a microcontroller). Not re-entrant: call it from the
 * loop's context only.
 */
#ifndef SATMD_CAN_NODE_H
#define SATMD_CAN_NODE_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/can_codec.h"
#include "satmd/ctl.h"
#include "satmd/ctl_app.h"
#include "satmd/ctl_auth.h"
#include "satmd/ctl_cfgsrv.h"
#include "satmd/ctl_param_queue.h"
#include "satmd/seq_window.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Supplied by the port (resolved at link time, like satmd/port.h, so that the
 * static stack analysis sees the call): put one frame on the bus; false when
 * it was not sent (no free mailbox, queue full after the driver's retries,
 * bus down). Never blocks. */
bool canode_port_send(const canc_frame_t *f);

struct canode_config_req;

/* Supplied by the port, like canode_port_send: serve one OP_CONFIG request on
 * the port's configuration server and store (its result; *value_out as
 * ctl_cfgsrv_handle gives it) and name that server (*srv: for the answer's
 * fields). Called from canode_serve_config only (a port that answers later,
 * after canode_take_config, calls its own server). */
ctl_cfg_result_t canode_port_config(const struct canode_config_req *req, float *value_out,
                                    const ctl_cfgsrv_t **srv);

typedef struct {
    uint8_t max_delta;      /* E2E Profile 2 MaxDeltaCounter, 1 .. 15 (else CANC_MAX_DELTA) */
    uint8_t mode;           /* CANC_MODE_* sent in CTRL_CMD and CTRL_STATUS */
    bool advance_on_drop;   /* a frame the driver did not send still uses up its
                               alive counter (the receiver then counts it lost);
                               false: the next frame reuses the counter */
    ctl_auth_t *auth;       /* the controller's one write guard, which OP_PARAM is
                               checked (and counted) against: the configuration
                               server's (ctl_cfgsrv_t.auth), kept by the caller */
    ctl_param_queue_t *params; /* the application's parameter queue (ctl_app_t.params):
                               OP_PARAM goes up into it, and it counts the outcomes;
                               tag = the requester byte */
} canode_cfg_t;

/* OP_CONFIG requests waiting for the port; more are answered FULL */
#ifndef CANODE_CONFIG_QUEUE_LEN
#define CANODE_CONFIG_QUEUE_LEN 4u
#endif

/* One OP_CONFIG request as received. */
typedef struct canode_config_req {
    uint8_t op;     /* ctl_cfg_op_t (anything else: the server answers bad op) */
    uint8_t index;  /* table index */
    uint8_t sender; /* 0 .. 15 */
    uint8_t token;  /* 0 .. 15 */
    float value;
} canode_config_req_t;

/* What only the driver and the port know, for CTRL_COUNTERS. Each is added
 * to the node's own count of the same index (0 when the port has none). */
typedef struct {
    uint32_t rx_kernel_drops;    /* frames lost before the node saw them */
    uint32_t rx_error_frames;
    uint32_t tx_retries;
    uint32_t tx_dropped;
    uint32_t samples_incomplete; /* e.g. ADC results overwritten */
    uint32_t steps_missing;      /* e.g. ticks lost to an overrun */
    uint32_t bus_off;            /* bus-off error frames (or controller events) */
    /* the port's configuration server and store (0 when it has none); the
     * writes refused are the one guard's (canode_cfg_t.auth), counted there */
    uint32_t config_requests;        /* ctl_cfgsrv_t.requests */
    uint32_t config_refused;         /* ctl_cfgsrv_t.refused */
    uint32_t config_saves;           /* blocks written */
    uint32_t store_boot;             /* ctl_store_status_t at boot; 7: no store */
    uint32_t store_fallbacks;        /* boots on the compiled-in defaults */
    uint32_t store_write_failures;   /* block writes that failed */
} canode_port_counters_t;

/* store_boot of a port without non-volatile memory */
#define CANODE_STORE_NONE 7u

typedef enum {
    CANODE_RX_REJECTED = 0, /* failed the codec's checks (counted in rx.counters) */
    CANODE_RX_SAMPLE,       /* a RIG_SYNC completed a sample: *sample is it */
    CANODE_RX_PART,         /* one of RIG_ACCEL / RIG_LVDT / RIG_EXC, kept */
    CANODE_RX_TIME,         /* RIG_TIME: rig_time_us updated */
    CANODE_RX_PARAM,        /* OP_PARAM queued, or refused and answered at once */
    CANODE_RX_IGNORED,      /* a valid frame of the database this node does not take */
    CANODE_RX_SEQ_REFUSED,  /* a RIG_SYNC completed a sample whose seq the sequence
                               window refused (counted in seq); do not step on it */
    CANODE_RX_CONFIG        /* OP_CONFIG queued (or answered FULL) */
} canode_rx_t;

typedef struct {
    canode_cfg_t cfg;
    canc_rx_t rx;               /* E2E receiver and its counters */
    canc_sample_rx_t srx;       /* sample assembly */
    seqw_t seq;                 /* sample seq window and its counters */
    uint8_t tx_counter[CANC_MSG_COUNT];
    canode_config_req_t cfgq[CANODE_CONFIG_QUEUE_LEN]; /* OP_CONFIG waiting */
    uint32_t cfgq_head;
    uint32_t cfgq_n;
    uint32_t config_dropped;    /* OP_CONFIG answered FULL */
    uint32_t params_early;      /* OP_PARAMs applied before an OP_CONFIG that came after them */
    uint32_t rx_ignored;        /* valid frames this node does not take */
    uint64_t rig_time_us;       /* newest RIG_TIME */
    bool have_rig_time;
    uint8_t counter_next;       /* next index of canode_send_counter_next() */
} canode_t;

void canode_init(canode_t *n, const canode_cfg_t *cfg);

/* Accept one received frame (see canode_rx_t). */
canode_rx_t canode_receive(canode_t *n, const canc_frame_t *f, canc_sample_t *sample);

/* A completed sample (canode_receive gave CANODE_RX_SAMPLE) into slot, the
 * application's FIFO slot (ctl_app_push_sample), by every port that steps on
 * CAN samples: the controller's input (valid only when all three data frames
 * came, have == 0x7; a CAN rig carries the measured channels only, so the
 * ideal-sensor fields stay 0), seq, the driver's receive time stamp, the
 * rig's last-sample flag. */
void canode_sample_slot(const canc_sample_t *sample, uint64_t stamp, ctl_app_sample_t *slot);

/* A frame the driver took but the database cannot hold (extended, RTR):
 * counted as an unknown identifier. */
void canode_count_foreign(canode_t *n);

/* CTRL_PARAM_ACK for a request the loop handed to ctl_set_param
 * (port_param_result: old is the value in force before it), after its
 * CTRL_PARAM_CHANGE pair when accepted (CTL_OK). */
void canode_param_result(canode_t *n, const ctl_param_req_t *req, float old, ctl_status_t status);

/* Oldest queued OP_CONFIG request; false when none is left. */
bool canode_poll_config(canode_t *n, canode_config_req_t *req);

/* Serve the oldest queued OP_CONFIG: the parameter requests queued before it
 * first (ctl_pq_take of cfg.params, counted params_early: so that requests on
 * both take effect in the order they arrived; a parameter queued for the next
 * step would otherwise overwrite a SET of the same entry that came after it),
 * then canode_port_config on ctl,
 * then canode_config_done with what the server says it changed. *req
 * and *r are the request and its result (for the port's log); false when
 * none was queued. */
bool canode_serve_config(canode_t *n, ctl_t *ctl, canode_config_req_t *req, ctl_cfg_result_t *r);

/* canode_serve_config's first half, for a port that answers later (a SAVE whose
 * write runs off the loop: the Linux port at a fixed rate): take the oldest
 * queued OP_CONFIG into *req after the parameter requests queued before it;
 * false when none was queued. The port serves it and, once it has the result,
 * answers with canode_config_done. */
bool canode_take_config(canode_t *n, ctl_t *ctl, canode_config_req_t *req);

/* Answer req, which the port served on srv with result r (*value_out of
 * ctl_cfgsrv_handle in value): a CTRL_PARAM_CHANGE pair for every entry in
 * force of ctl the request changed (canode_send_changes), then
 * CTRL_CONFIG_ACK. */
void canode_config_done(canode_t *n, const canode_config_req_t *req, ctl_cfg_result_t r,
                        float value, const ctl_cfgsrv_t *srv, const ctl_t *ctl);

/* CTRL_PARAM_CHANGE pairs (old, new) of every entry the newest request of srv
 * changed in force (ctl_cfgsrv_next_change), from sender/token; how many. */
uint32_t canode_send_changes(canode_t *n, const ctl_cfgsrv_t *srv, const ctl_t *ctl,
                             uint8_t sender, uint8_t token);

/* CTRL_CMD: the step's command, answering sample seq (mod 2^24). */
void canode_send_cmd(canode_t *n, const ctl_out_t *out, uint32_t seq);

/* CTRL_STATUS: mode, active law, the step's flags, the DaVBG weight. */
void canode_send_status(canode_t *n, const ctl_t *ctl, const ctl_out_t *out);

/* CTRL_COUNTERS: every index at once, or the next one in turn. */
void canode_send_counters(canode_t *n, const ctl_t *ctl, const canode_port_counters_t *pc);
void canode_send_counter_next(canode_t *n, const ctl_t *ctl, const canode_port_counters_t *pc);

/* The value CTRL_COUNTERS carries for idx (0 for an unknown index). */
uint32_t canode_counter_value(const canode_t *n, const ctl_t *ctl,
                              const canode_port_counters_t *pc, canc_counter_idx_t idx);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CAN_NODE_H */
