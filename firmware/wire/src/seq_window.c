/* satmd sequence window (satmd/seq_window.h). */
#include "satmd/seq_window.h"

void seqw_init(seqw_t *s, int64_t window, uint32_t resync_after)
{
    s->last = -1;
    s->cand = -1;
    s->cand_run = 0u;
    s->window = (window > 0) ? window : 1;
    s->resync_after = (resync_after > 0u) ? resync_after : 1u;
    s->lost = 0;
    s->out_of_order = 0;
    s->jumps_refused = 0;
    s->resyncs = 0;
    s->restarts = 0;
}

/* take seq as the newest; the gap from the previous one (within the window) is lost */
static bool take(seqw_t *s, int64_t seq)
{
    if ((s->last >= 0) && (seq > (s->last + 1))) {
        s->lost += seq - s->last - 1; /* < window: no overflow */
    }
    s->last = seq;
    s->cand = -1;
    s->cand_run = 0u;
    return true;
}

/* a frame older than the newest or beyond the window: refused, unless it is the
 * resync_after-th in a row continuing from the previous refused one */
static bool refuse_or_resync(seqw_t *s, int64_t seq, int64_t *refused)
{
    bool taken;
    if ((s->cand >= 0) && (seq > s->cand) && ((seq - s->cand) <= s->window)) {
        s->cand_run++;
    } else {
        s->cand_run = 1u;
    }
    s->cand = seq;
    if (s->cand_run < s->resync_after) {
        (*refused)++;
        taken = false;
    } else {
        s->resyncs++;
        s->last = -1; /* nothing counted as lost across a resync */
        taken = take(s, seq);
    }
    return taken;
}

bool seqw_accept(seqw_t *s, int64_t seq)
{
    bool taken;
    if (seq < 0) {
        s->jumps_refused++; /* never a rig's sequence number */
        taken = false;
    } else {
        if ((seq == 0) && (s->last > 0)) {
            s->restarts++; /* the rig started a new run: its sequence restarts */
            s->last = -1;
        }
        /* seq > last >= 0 before the subtraction: no overflow */
        if ((s->last < 0) || ((seq > s->last) && ((seq - s->last) <= s->window))) {
            taken = take(s, seq);
        } else if (seq <= s->last) { /* older than, or a repeat of, one already seen */
            taken = refuse_or_resync(s, seq, &s->out_of_order);
        } else { /* a forward jump beyond the window */
            taken = refuse_or_resync(s, seq, &s->jumps_refused);
        }
    }
    return taken;
}

uint32_t seqw_count32(int64_t count)
{
    uint32_t v;
    if (count <= 0) {
        v = 0u;
    } else if (count >= (int64_t)UINT32_MAX) {
        v = UINT32_MAX;
    } else {
        v = (uint32_t)count;
    }
    return v;
}
