/*
 * Golden vectors: deterministic sensor sequences run through the firmware
 * core, reduced to text lines (checksums, counters, sampled rows, filter
 * coefficients as IEEE-754 bit patterns). The same source is compiled for
 * the host and for the Cortex-M4F test image; the two outputs must be
 * byte-identical.
 *
 * Float only, no libm, no printf: everything the lines contain is computed
 * with operations IEEE 754 defines exactly (+ - * / and conversions), so a
 * difference means the two builds disagree about the core's arithmetic.
 */
#ifndef SATMD_GOLDEN_H
#define SATMD_GOLDEN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "satmd/ctl.h"

/* Receives complete lines, each ending in '\n'. */
typedef void (*golden_write_fn)(const char *buf, size_t len);

/* Run every vector; returns the number of vectors whose expected
 * behaviour (e.g. "fail-safe was entered") did not show (0 = all fine).
 * Bit identity is judged by the caller comparing host and target text. */
int golden_run_all(golden_write_fn write);

/* Optional instruction meter around every ctl_step of the vectors (the
 * Cortex-M4F image sets one; the host does not). With a meter, each vector
 * line is followed by "#insn <vector> mean=.. max=.." (target-only lines,
 * left out of the comparison). */
typedef struct {
    uint32_t (*start)(void);            /* opaque reading */
    uint32_t (*insns_since)(uint32_t);  /* instructions since that reading */
} golden_meter_t;
void golden_set_meter(const golden_meter_t *meter);

/* The loop body (ctl_app) over a scripted port (golden_app.c): one line. */
bool golden_run_app(golden_write_fn write);

/* The CAN codec on the synthetic signals (golden_can.c): one line. */
bool golden_run_can_codec(golden_write_fn write);

/* Synthetic sensor source (golden_sig.c), exposed so the target can time
 * ctl_step on the same signals. */
typedef struct {
    float rate_hz;
    float f_hz;          /* current excitation frequency */
    float df_hz;         /* frequency increment per step (chirp) */
    float c, s;          /* unit phasor of the primary motion */
    float amp_m;         /* primary displacement amplitude */
    float rel_amp_m;     /* relative (aux - primary) displacement amplitude */
    float rel_cos, rel_sin; /* phase of the relative motion */
    uint32_t rng;        /* xorshift32 state */
    uint32_t seq;
} golden_sig_t;

void golden_sig_init(golden_sig_t *g, float rate_hz, float f0_hz, float f1_hz,
                     uint32_t steps, uint32_t seed);
void golden_sig_next(golden_sig_t *g, ctl_in_t *in);

#endif /* SATMD_GOLDEN_H */
