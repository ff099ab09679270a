/*
 * satmd application layer: the online parameter requests the port's drivers
 * have received and the loop has not yet taken (ctl_app_t.params: pushed
 * upward by the driver, ctl_pq_take -> ctl_set_param -> port_param_result),
 * with the one count of their outcomes (CTRL_COUNTERS and ctrl_status
 * params_*; the core counts none).
 *
 * One queue per controller, the application's, whatever the transport (the
 * CAN node, satmd-ctrl over LCM). Pure C99: no heap. Not re-entrant: push,
 * take and count from the loop's context only (port_param_result may push).
 *
 * At most one request per parameter waits: a newer request for a parameter
 * still queued replaces it in place (its value and tag; counted superseded,
 * and the port answers the replaced request as superseded), so between two
 * ticks the newest value of each parameter wins and, with
 * CTL_PARAM_QUEUE_LEN >= CTL_P_COUNT, requests naming known parameters never
 * find the queue full. Each request carries the port's tag (who asked: the
 * requester's sender id and token), handed back with the request and with a
 * replaced request, so that the answer can echo it.
 *
 * Counts: every request pushed ends as exactly one of accepted, rejected
 * (ctl_set_param refused it, the queue was full: dropped, or the driver
 * refused it: ctl_pq_refuse) or superseded, or is still pending.
 */
#ifndef SATMD_CTL_PARAM_QUEUE_H
#define SATMD_CTL_PARAM_QUEUE_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl.h"

#ifdef __cplusplus
extern "C" {
#endif

/* requests waiting for the loop; more are refused and counted */
#ifndef CTL_PARAM_QUEUE_LEN
#define CTL_PARAM_QUEUE_LEN 64u
#endif

typedef struct {
    ctl_param_t id;
    float value;
    uint32_t tag; /* the port's requester, echoed in its answer */
} ctl_param_req_t;

typedef enum {
    CTL_PQ_QUEUED = 0,   /* queued at the end */
    CTL_PQ_REPLACED = 1, /* replaced the queued request of the same parameter
                            (*replaced_tag: whose; counted superseded) */
    CTL_PQ_FULL = 2      /* refused: the queue is full (counted dropped and rejected) */
} ctl_pq_push_t;

typedef struct {
    ctl_param_req_t q[CTL_PARAM_QUEUE_LEN];
    uint32_t head;
    uint32_t n;
    uint32_t accepted; /* taken by ctl_set_param */
    uint32_t rejected; /* refused by ctl_set_param, by a full queue or by the port */
    uint32_t dropped;  /* of those: the queue was full */
    uint32_t superseded; /* replaced by a newer request for the same parameter */
} ctl_param_queue_t;

void ctl_pq_init(ctl_param_queue_t *q);

/* Queue one request of requester tag, or replace the queued request for the
 * same parameter (its tag into *replaced_tag when not NULL). */
ctl_pq_push_t ctl_pq_push(ctl_param_queue_t *q, ctl_param_t id, float value, uint32_t tag,
                          uint32_t *replaced_tag);

/* The oldest request; false when none is left. */
bool ctl_pq_pop(ctl_param_queue_t *q, ctl_param_req_t *req);

/* Hand up to max queued requests to ctl_set_param on ctl, oldest first, each
 * counted and its outcome to port_param_result (satmd/port.h) with the value
 * in force before it; the number taken. */
uint32_t ctl_pq_take(ctl_param_queue_t *q, ctl_t *ctl, uint32_t max);

/* Requests waiting. */
uint32_t ctl_pq_pending(const ctl_param_queue_t *q);

/* Count a request the driver refused before queueing it (sender, undecodable). */
void ctl_pq_refuse(ctl_param_queue_t *q);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_PARAM_QUEUE_H */
