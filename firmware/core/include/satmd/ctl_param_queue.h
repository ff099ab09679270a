/*
 * satmd firmware core: the online parameter requests a port has received and
 * the loop has not yet taken (port_poll_param -> ctl_set_param ->
 * port_param_result), with the count of their outcomes.
 *
 * Shared by every transport that receives requests between ticks (the CAN
 * node, satmd-ctrl over LCM). Pure C99: no heap, the caller owns the queue.
 * Not re-entrant: push, pop and count from the loop's context only.
 */
#ifndef SATMD_CTL_PARAM_QUEUE_H
#define SATMD_CTL_PARAM_QUEUE_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl_types.h"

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
} ctl_param_req_t;

typedef struct {
    ctl_param_req_t q[CTL_PARAM_QUEUE_LEN];
    uint32_t head;
    uint32_t n;
    uint32_t accepted; /* taken by ctl_set_param */
    uint32_t rejected; /* refused by ctl_set_param, by a full queue or by the port */
    uint32_t dropped;  /* of those: the queue was full */
} ctl_param_queue_t;

void ctl_pq_init(ctl_param_queue_t *q);

/* Queue one request; false (counted as dropped and rejected) when full. */
bool ctl_pq_push(ctl_param_queue_t *q, ctl_param_t id, float value);

/* The oldest request; false when none is left. */
bool ctl_pq_pop(ctl_param_queue_t *q, ctl_param_t *id, float *value);

/* Requests waiting. */
uint32_t ctl_pq_pending(const ctl_param_queue_t *q);

/* Count the loop's answer to a request: accepted (CTL_OK) or rejected. */
void ctl_pq_count(ctl_param_queue_t *q, ctl_status_t status);

/* Count a request the port refused before queueing it (e.g. undecodable). */
void ctl_pq_refuse(ctl_param_queue_t *q);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_CTL_PARAM_QUEUE_H */
