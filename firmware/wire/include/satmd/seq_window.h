/*
 * satmd sequence window: whether a received sample's sequence number is taken,
 * so that no single frame can poison the sequence. Shared by every transport
 * that carries a sample seq: satmd-ctrl over LCM (sensor_frame.seq, 64 bit)
 * and the CAN node (RIG_SYNC seq, 32 bit) on Linux and on a board.
 *
 * seqw_accept() says whether a frame with this seq is taken: a repeat or an
 * older frame is not (out of order); a new run (seq 0 after a later one) restarts
 * the sequence; a forward jump is taken only within `window` frames (the gap is
 * counted as lost). A jump beyond the window, or an older frame, is refused and
 * its seq becomes a candidate: after `resync_after` consecutive frames continuing
 * from it the sequence resynchronises there (so a hostile first frame cannot hold
 * the real sequence off either). No single frame can move the sequence out of
 * reach of the real one, and every case is counted.
 *
 * Pure C99 like the core: no heap, no I/O; the caller owns the seqw_t.
 */
#ifndef SATMD_SEQ_WINDOW_H
#define SATMD_SEQ_WINDOW_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SEQW_WINDOW 1000        /* forward jump taken at once: 2 s at 500 Hz */
#define SEQW_RESYNC_AFTER 4u    /* consecutive frames that move the sequence */

typedef struct {
    int64_t last;           /* highest seq taken; -1 none yet */
    int64_t cand;           /* newest refused seq; -1 none */
    uint32_t cand_run;      /* consecutive frames continuing from cand */
    int64_t window;
    uint32_t resync_after;
    /* counters */
    int64_t lost;           /* seqs skipped by forward jumps within the window */
    int64_t out_of_order;   /* repeats and older frames, ignored */
    int64_t jumps_refused;  /* frames beyond the window (or negative seq), ignored */
    int64_t resyncs;        /* sequence moved after resync_after consistent frames */
    int64_t restarts;       /* seq 0 after a later one: a new run */
} seqw_t;

/* window < 1 and resync_after 0 are taken as 1 */
void seqw_init(seqw_t *s, int64_t window, uint32_t resync_after);

/* true: take the frame; false: ignore it (counted) */
bool seqw_accept(seqw_t *s, int64_t seq);

/* a counter for a 32-bit telemetry field: saturated at 2^32 - 1 */
uint32_t seqw_count32(int64_t count);

#ifdef __cplusplus
}
#endif

#endif /* SATMD_SEQ_WINDOW_H */
