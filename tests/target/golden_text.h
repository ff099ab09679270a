/*
 * Golden vectors: the text lines (built without printf, so host and target
 * format alike) and the FNV-1a hash over 32-bit words, shared by golden.c,
 * golden_can.c and golden_app.c.
 */
#ifndef SATMD_GOLDEN_TEXT_H
#define SATMD_GOLDEN_TEXT_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "golden.h"
#include "satmd/ctl_filter.h"

/* ---- text output ---------------------------------------------------------- */

typedef struct {
    char buf[320];
    size_t n;
} line_t;

static inline void ln_str(line_t *l, const char *s)
{
    while ((*s != '\0') && (l->n < (sizeof l->buf - 2u))) {
        l->buf[l->n] = *s;
        l->n++;
        s++;
    }
}

/* v in base 10 or 16, no leading zeros */
static inline void ln_uint(line_t *l, uint32_t v, uint32_t base)
{
    char tmp[11];
    size_t k = 0u;
    do {
        tmp[k] = "0123456789abcdef"[v % base];
        k++;
        v /= base;
    } while (v != 0u);
    while ((k > 0u) && (l->n < (sizeof l->buf - 2u))) {
        k--;
        l->buf[l->n] = tmp[k];
        l->n++;
    }
}

static inline void ln_u32(line_t *l, uint32_t v) { ln_uint(l, v, 10u); }

static inline void ln_hex(line_t *l, uint32_t v)
{
    static const char digits[] = "0123456789abcdef";
    char tmp[9];
    for (int i = 7; i >= 0; --i) {
        tmp[i] = digits[v & 0xFu];
        v >>= 4;
    }
    tmp[8] = '\0';
    ln_str(l, tmp);
}

static inline uint32_t f32_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* key=value with the float's bit pattern */
static inline void ln_kf(line_t *l, const char *key, float f)
{
    ln_str(l, " ");
    ln_str(l, key);
    ln_str(l, "=");
    ln_hex(l, f32_bits(f));
}

static inline void ln_ku(line_t *l, const char *key, uint32_t v)
{
    ln_str(l, " ");
    ln_str(l, key);
    ln_str(l, "=");
    ln_u32(l, v);
}

/* key=value in hex without leading zeros */
static inline void ln_kx(line_t *l, const char *key, uint32_t v)
{
    ln_str(l, " ");
    ln_str(l, key);
    ln_str(l, "=");
    ln_uint(l, v, 16u);
}

static inline void ln_emit(line_t *l, golden_write_fn write)
{
    l->buf[l->n] = '\n';
    l->n++;
    write(l->buf, l->n);
    l->n = 0u;
}

/* ---- FNV-1a over 32-bit words (by value: independent of byte order) -------- */

#define FNV_OFFSET 2166136261u
#define FNV_PRIME 16777619u

static inline uint32_t fnv_u32(uint32_t h, uint32_t w)
{
    for (int i = 0; i < 4; ++i) {
        h ^= (w >> (8 * i)) & 0xFFu;
        h *= FNV_PRIME;
    }
    return h;
}

static inline uint32_t fnv_f32(uint32_t h, float f)
{
    return fnv_u32(h, f32_bits(f));
}

static inline uint32_t fnv_sos(uint32_t h, const ctl_sos_t *f)
{
    h = fnv_u32(h, f->n);
    h = fnv_f32(h, f->gain);
    for (uint8_t i = 0u; i < f->n; ++i) {
        const ctl_biquad_t *b = &f->sec[i];
        h = fnv_f32(h, b->b0);
        h = fnv_f32(h, b->b1);
        h = fnv_f32(h, b->b2);
        h = fnv_f32(h, b->a1);
        h = fnv_f32(h, b->a2);
    }
    return h;
}

#endif /* SATMD_GOLDEN_TEXT_H */
