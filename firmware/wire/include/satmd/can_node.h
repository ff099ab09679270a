/*
 * satmd CAN node: the controller's side of msgs/satmd.dbc over the codec
 * (satmd/can_codec.h), for every port that has a CAN bus (the Linux process
 * on SocketCAN, the STM32 board on bxCAN). The port keeps only its driver:
 * it hands received frames to canode_receive() and supplies
 * canode_port_send(); everything the bus means lives here.
 *
 *   receive    E2E check and alive counters (canc_rx_accept, counted by
 *              reason), the sensor frames RIG_ACCEL/LVDT/EXC/SYNC grouped
 *              into one sample, its seq through the sequence window
 *              (satmd/seq_window.h: a jump beyond 1000 samples or an older
 *              seq ignored unless 4 consecutive samples continue from it),
 *              RIG_TIME kept, OP_PARAM queued;
 *   parameters canode_poll_param() hands the queued requests to the loop
 *              (port_poll_param -> ctl_set_param), canode_param_result()
 *              acknowledges each with CTRL_PARAM_ACK and counts it;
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

typedef struct {
    uint8_t max_delta;      /* E2E Profile 2 MaxDeltaCounter, 1 .. 15 (else CANC_MAX_DELTA) */
    uint8_t mode;           /* CANC_MODE_* sent in CTRL_CMD and CTRL_STATUS */
    bool advance_on_drop;   /* a frame the driver did not send still uses up its
                               alive counter (the receiver then counts it lost);
                               false: the next frame reuses the counter */
} canode_cfg_t;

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
} canode_port_counters_t;

typedef enum {
    CANODE_RX_REJECTED = 0, /* failed the codec's checks (counted in rx.counters) */
    CANODE_RX_SAMPLE,       /* a RIG_SYNC completed a sample: *sample is it */
    CANODE_RX_PART,         /* one of RIG_ACCEL / RIG_LVDT / RIG_EXC, kept */
    CANODE_RX_TIME,         /* RIG_TIME: rig_time_us updated */
    CANODE_RX_PARAM,        /* OP_PARAM queued (or rejected when the queue is full) */
    CANODE_RX_IGNORED,      /* a valid frame of the database this node does not take */
    CANODE_RX_SEQ_REFUSED   /* a RIG_SYNC completed a sample whose seq the sequence
                               window refused (counted in seq); do not step on it */
} canode_rx_t;

typedef struct {
    canode_cfg_t cfg;
    canc_rx_t rx;               /* E2E receiver and its counters */
    canc_sample_rx_t srx;       /* sample assembly */
    seqw_t seq;                 /* sample seq window and its counters */
    uint8_t tx_counter[CANC_MSG_COUNT];
    ctl_param_queue_t params;   /* OP_PARAM requests (CTL_PARAM_QUEUE_LEN) and their
                                   outcomes: accepted, rejected, dropped on a full queue */
    uint32_t rx_ignored;        /* valid frames this node does not take */
    uint64_t rig_time_us;       /* newest RIG_TIME */
    bool have_rig_time;
    uint8_t counter_next;       /* next index of canode_send_counter_next() */
} canode_t;

void canode_init(canode_t *n, const canode_cfg_t *cfg);

/* Accept one received frame (see canode_rx_t). */
canode_rx_t canode_receive(canode_t *n, const canc_frame_t *f, canc_sample_t *sample);

/* The controller's input of one received sample (canode_receive gave
 * CANODE_RX_SAMPLE): its seq, valid only when all three data frames came
 * (have == 0x7); a CAN rig carries the measured channels only, so the
 * ideal-sensor fields stay 0. Every port that steps on CAN samples (the
 * Linux process, a board in hardware-in-the-loop) maps them through this. */
void canode_sample_input(const canc_sample_t *sample, ctl_in_t *in);

/* A frame the driver took but the database cannot hold (extended, RTR):
 * counted as an unknown identifier. */
void canode_count_foreign(canode_t *n);

/* Oldest queued parameter request; false when none is left. */
bool canode_poll_param(canode_t *n, ctl_param_t *id, float *value);

/* Parameter requests queued and not yet polled. */
uint32_t canode_param_pending(const canode_t *n);

/* CTRL_PARAM_ACK for a request the loop handed to ctl_set_param, counted as
 * accepted (CTL_OK) or rejected. */
void canode_param_result(canode_t *n, ctl_param_t id, float value, ctl_status_t status);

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
