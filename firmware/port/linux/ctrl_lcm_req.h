/*
 * satmd-ctrl over LCM: the operator requests (SATMD_PARAMS, SATMD_CONFIG) waiting
 * to be served, in the order they arrived.
 *
 * They are served between steps within a budget: at most REQ_PER_STEP per nominal
 * period of wall time (in fixed-rate mode: per step). A request that finds the queue
 * full is dropped and counted, one over its sender's rate is counted and dropped
 * (every request but the authorised writer's: reads and writes the guard would
 * refuse anyway), neither is answered, so that a flood costs a receive and a decode
 * each, never a step. The authorised writer's ctrl_params are outside the budget
 * (taking one only queues it for the next step: a burst of them is answered at
 * once, the newest in force), but keep their place in the order.
 */
#ifndef SATMD_CTRL_LCM_REQ_H
#define SATMD_CTRL_LCM_REQ_H

#include <stdbool.h>
#include <stdint.h>

#include "satmd/ctl_auth.h"

#define REQ_QUEUE 256
#define REQ_BYTES 512 /* larger than any ctrl_params / ctrl_config_req a tool sends */

enum { REQ_PARAMS = 1, REQ_CONFIG = 2 };

typedef struct {
    uint8_t kind;  /* REQ_PARAMS, REQ_CONFIG */
    bool free;     /* the authorised writer's ctrl_params: outside the budget */
    bool deferred; /* counted as waiting for a later step */
    uint16_t size;
    uint8_t data[REQ_BYTES];
} lcm_req_t;

typedef struct {
    double tokens, t_us;
} req_bucket_t;

typedef struct {
    const ctl_auth_t *auth; /* the configuration server's guard: who is the writer */
    double period_us;       /* nominal period */
    lcm_req_t req[REQ_QUEUE];
    unsigned head, n;
    double budget, budget_t_us;
    req_bucket_t bucket[128]; /* per sender id (0: every id <= 0) */
    int64_t deferred, dropped, limited, served, oversize;
} lcm_reqq_t;

void lcm_reqq_init(lcm_reqq_t *q, const ctl_auth_t *auth, double period_us);

/* One received request of this kind into the queue (or counted as dropped / over its
 * sender's rate); an undecodable one is queued as it is, for its handler to count. */
void lcm_reqq_push(lcm_reqq_t *q, int kind, const void *data, uint32_t size);

/* Serving: lcm_reqq_refill() adds the budget of the wall time since the last call,
 * lcm_reqq_next() takes the oldest request if the budget allows (NULL: none, or
 * wait), lcm_reqq_defer() counts the ones left, each once. */
void lcm_reqq_refill(lcm_reqq_t *q);
const lcm_req_t *lcm_reqq_next(lcm_reqq_t *q);
void lcm_reqq_defer(lcm_reqq_t *q);

#endif
