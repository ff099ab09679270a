/* The configuration block (satmd/ctl_store.h). */
#include "satmd/ctl_store.h"

#include <stdbool.h>

#include "satmd/ctl.h"

#define HEADER_BYTES 12u

static void put_u32(uint8_t *buf, size_t at, uint32_t v)
{
    buf[at] = (uint8_t)(v & 0xFFu);
    buf[at + 1u] = (uint8_t)((v >> 8) & 0xFFu);
    buf[at + 2u] = (uint8_t)((v >> 16) & 0xFFu);
    buf[at + 3u] = (uint8_t)((v >> 24) & 0xFFu);
}

static uint32_t get_u32(const uint8_t *buf, size_t at)
{
    return (uint32_t)buf[at] | ((uint32_t)buf[at + 1u] << 8) | ((uint32_t)buf[at + 2u] << 16) |
           ((uint32_t)buf[at + 3u] << 24);
}

static uint32_t get_u16(const uint8_t *buf, size_t at)
{
    return (uint32_t)buf[at] | ((uint32_t)buf[at + 1u] << 8);
}

/* IEEE-754 single bits of a float and back (the core's targets are all
 * IEEE-754 binary32; MISRA.md, rule 19.2) */
typedef union {
    float f;
    uint32_t u;
} float_word_t;

static uint32_t float_bits(float f)
{
    float_word_t w;
    w.f = f;
    return w.u;
}

static float bits_float(uint32_t u)
{
    float_word_t w;
    w.u = u;
    return w.f;
}

size_t ctl_store_size(void)
{
    return HEADER_BYTES + (4u * ctl_params_count()) + 4u;
}

static uint32_t fnv1a(uint32_t h, uint32_t b)
{
    return (h ^ b) * 16777619u;
}

uint32_t ctl_store_layout(void)
{
    uint32_t h = 2166136261u;
    ctl_param_entry_t e = {0u, NULL, 0.0f};
    while (ctl_params_visit(NULL, NULL, &e)) {
        for (const char *c = e.d->key; *c != '\0'; ++c) {
            h = fnv1a(h, (uint32_t)(uint8_t)*c);
        }
        h = fnv1a(fnv1a(h, (uint32_t)e.d->type), 0u);
        e.index++;
    }
    return h;
}

uint32_t ctl_store_crc32(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0u; i < n; ++i) {
        c ^= (uint32_t)p[i];
        for (uint32_t k = 0u; k < 8u; ++k) {
            c = ((c & 1u) != 0u) ? ((c >> 1) ^ 0xEDB88320u) : (c >> 1);
        }
    }
    return c ^ 0xFFFFFFFFu;
}

size_t ctl_store_encode(const ctl_config_t *cfg, const ctl_param_delta_t *online, uint8_t *buf,
                        size_t cap)
{
    const size_t size = ctl_store_size();
    if ((cfg == NULL) || (buf == NULL) || (cap < size)) {
        return 0u;
    }
    const uint32_t n = (uint32_t)ctl_params_count();
    put_u32(buf, 0u, CTL_STORE_MAGIC);
    put_u32(buf, 4u, CTL_STORE_VERSION | (n << 16));
    put_u32(buf, 8u, ctl_store_layout());
    ctl_param_entry_t e = {0u, NULL, 0.0f};
    while (ctl_params_visit(cfg, online, &e)) {
        put_u32(buf, HEADER_BYTES + (4u * e.index), float_bits(e.value));
        e.index++;
    }
    put_u32(buf, size - 4u, ctl_store_crc32(buf, size - 4u));
    return size;
}

/* no block was ever written: nothing, or only erased (0xFF) or zeroed bytes
 * where the block would be */
static bool erased(const uint8_t *buf, size_t n)
{
    const size_t span = (n < ctl_store_size()) ? n : ctl_store_size();
    bool all_ff = true;
    bool all_00 = true;
    for (size_t i = 0u; i < span; ++i) {
        all_ff = all_ff && (buf[i] == 0xFFu);
        all_00 = all_00 && (buf[i] == 0x00u);
    }
    return all_ff || all_00;
}

static ctl_store_status_t check_header(const uint8_t *buf, size_t n)
{
    ctl_store_status_t st = CTL_STORE_OK;
    const bool whole_header = n >= HEADER_BYTES;
    if ((buf == NULL) || erased(buf, n)) {
        st = CTL_STORE_EMPTY;
    } else if ((n < 4u) || (get_u32(buf, 0u) != CTL_STORE_MAGIC)) {
        st = CTL_STORE_CRC; /* written, but not a block: corrupt (a flipped magic byte) */
    } else if (whole_header && (get_u16(buf, 4u) != CTL_STORE_VERSION)) {
        st = CTL_STORE_VERSION_MISMATCH;
    } else if (whole_header && ((get_u16(buf, 6u) != (uint32_t)ctl_params_count()) ||
                                (get_u32(buf, 8u) != ctl_store_layout()))) {
        st = CTL_STORE_LAYOUT;
    } else if (n < ctl_store_size()) { /* also a header cut short */
        st = CTL_STORE_SIZE;
    } else {
        st = CTL_STORE_OK;
    }
    return st;
}

/* the values of an intact block into *cfg (defaults first); CTL_STORE_RANGE
 * and *bad on the first one the table refuses */
static ctl_store_status_t read_values(const uint8_t *buf, ctl_config_t *cfg,
                                      const ctl_param_desc_t **bad)
{
    ctl_config_default(cfg);
    ctl_param_entry_t e = {0u, NULL, 0.0f};
    while (ctl_params_visit(NULL, NULL, &e)) {
        const float v = bits_float(get_u32(buf, HEADER_BYTES + (4u * e.index)));
        if (ctl_param_check(e.d, v, 0.0f) != CTL_OK) {
            if (bad != NULL) {
                *bad = e.d;
            }
            return CTL_STORE_RANGE;
        }
        ctl_param_put(cfg, e.d, v);
        e.index++;
    }
    return (ctl_params_check_config(cfg, bad) == CTL_OK) ? CTL_STORE_OK : CTL_STORE_RANGE;
}

ctl_store_status_t ctl_store_decode(const uint8_t *buf, size_t n, ctl_config_t *out,
                                    const ctl_param_desc_t **bad)
{
    if (bad != NULL) {
        *bad = NULL;
    }
    ctl_store_status_t st = check_header(buf, n);
    if (st == CTL_STORE_OK) {
        const size_t size = ctl_store_size();
        if (get_u32(buf, size - 4u) != ctl_store_crc32(buf, size - 4u)) {
            st = CTL_STORE_CRC;
        } else {
            ctl_config_t cfg;
            st = read_values(buf, &cfg, bad);
            if ((st == CTL_STORE_OK) && (out != NULL)) {
                *out = cfg;
            }
        }
    }
    return st;
}

ctl_store_status_t ctl_store_load(const uint8_t *buf, size_t n, ctl_config_t *cfg)
{
    const ctl_store_status_t st = ctl_store_decode(buf, n, cfg, NULL);
    if (st != CTL_STORE_OK) {
        ctl_config_default(cfg);
    }
    return st;
}

const char *ctl_store_status_name(ctl_store_status_t st)
{
    switch (st) {
    case CTL_STORE_OK: return "ok";
    case CTL_STORE_EMPTY: return "empty";
    case CTL_STORE_SIZE: return "size";
    case CTL_STORE_VERSION_MISMATCH: return "version";
    case CTL_STORE_LAYOUT: return "layout";
    case CTL_STORE_CRC: return "crc";
    case CTL_STORE_RANGE: return "range";
    default: return "unknown";
    }
}
