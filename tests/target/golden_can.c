/*
 * Golden vectors: the CAN codec on the synthetic signals: scaling and
 * rounding (float), E2E CRC, receiver checks. Hashes every encoded byte and
 * every decoded value; see golden.h.
 */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "golden.h"
#include "golden_text.h"
#include "satmd/can_codec.h"

static float f32_from_bits(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static uint32_t fnv_frame(uint32_t h, const canc_frame_t *f)
{
    h = fnv_u32(h, f->id);
    h = fnv_u32(h, f->dlc);
    for (size_t i = 0u; i < 8u; ++i) {
        h = fnv_u32(h, f->data[i]);
    }
    return h;
}

typedef struct {
    canc_rx_t rx;
    canc_sample_rx_t srx;
    uint32_t h_tx;
    uint32_t h_rx;
    uint32_t n_frames;
    uint32_t n_samples;
} can_run_t;

static void sample_from(const ctl_in_t *in, canc_sample_t *smp)
{
    memset(smp, 0, sizeof *smp);
    smp->seq = in->seq;
    smp->have = 0x7u;
    smp->accel.accel_primary_mps2 = in->accel_primary_mps2;
    smp->accel.accel_aux_mps2 = in->accel_aux_mps2;
    smp->lvdt.lvdt_primary_m = in->disp_m;
    smp->lvdt.lvdt_rel_m = in->lvdt_rel_m;
    smp->exc.accel_shaker_mps2 = 40.0f * in->accel_primary_mps2;
    smp->exc.force_N = 2.943f * smp->exc.accel_shaker_mps2;
}

static uint32_t hash_sample(uint32_t h, const canc_sample_t *got)
{
    h = fnv_u32(h, got->seq);
    h = fnv_u32(h, got->have);
    h = fnv_f32(h, got->accel.accel_primary_mps2);
    h = fnv_f32(h, got->accel.accel_aux_mps2);
    h = fnv_f32(h, got->lvdt.lvdt_primary_m);
    h = fnv_f32(h, got->lvdt.lvdt_rel_m);
    h = fnv_f32(h, got->exc.accel_shaker_mps2);
    return fnv_f32(h, got->exc.force_N);
}

/* one sample's frames through encoder and receiver */
static void stream_sample(can_run_t *r, uint32_t k, const ctl_in_t *in)
{
    canc_sample_t smp;
    sample_from(in, &smp);
    canc_frame_t fr[4];
    r->h_tx = fnv_u32(r->h_tx, (uint32_t)canc_encode_sample(&smp, fr));
    for (size_t i = 0u; i < 4u; ++i) {
        if ((k % 97u) == 5u && i == 1u) {
            fr[i].data[3] ^= 0x10u; /* a corrupted frame now and then */
        }
        r->h_tx = fnv_frame(r->h_tx, &fr[i]);
        r->n_frames++;
        canc_msg_data_t m;
        const canc_status_t st = canc_rx_accept(&r->rx, &fr[i], &m);
        r->h_rx = fnv_u32(r->h_rx, (uint32_t)st);
        canc_sample_t got;
        if ((st == CANC_OK) && canc_sample_feed(&r->srx, &m, &got)) {
            r->n_samples++;
            r->h_rx = hash_sample(r->h_rx, &got);
        }
    }
}

/* edge values of the damper command: limits, half steps, out of range, NaN
 * and Inf (sent as INVALID) */
static uint32_t edge_hash(void)
{
    static const uint32_t cmd_bits[] = {
        0xBF800000u, /* -1 */ 0x00000000u, 0x3A03126Fu, /* 0.0005 */
        0x3AC49BA6u, /* 0.0015 */ 0x411FFEF9u, /* 9.9995 */ 0x41200000u, /* 10 */
        0x41300000u, /* 11 */ 0x7FC00000u, /* NaN */ 0x7F800000u, /* Inf */
        0x80000000u, /* -0 */ 0x00000001u, /* denormal */
    };
    uint32_t h = FNV_OFFSET;
    for (size_t i = 0u; i < (sizeof cmd_bits / sizeof cmd_bits[0]); ++i) {
        canc_msg_data_t m;
        memset(&m, 0, sizeof m);
        m.msg = CANC_MSG_CTRL_CMD;
        m.counter = (uint8_t)i;
        m.u.cmd.cmd_V = f32_from_bits(cmd_bits[i]);
        m.u.cmd.seq = 0xABCDEFu;
        canc_frame_t f;
        h = fnv_u32(h, (uint32_t)canc_encode(&m, &f));
        h = fnv_frame(h, &f);
        canc_msg_data_t back;
        h = fnv_u32(h, (uint32_t)canc_decode(&f, &back));
        h = fnv_f32(h, back.u.cmd.cmd_V);
    }
    return h;
}

bool golden_run_can_codec(golden_write_fn write)
{
    static can_run_t r;
    golden_sig_t sig;
    golden_sig_init(&sig, 500.0f, 15.0f, 30.0f, 1000u, 41u);
    canc_rx_init(&r.rx, 3u);
    canc_sample_init(&r.srx);
    r.h_tx = FNV_OFFSET;
    r.h_rx = FNV_OFFSET;
    r.n_frames = 0u;
    r.n_samples = 0u;
    for (uint32_t k = 0u; k < 1000u; ++k) {
        ctl_in_t in;
        golden_sig_next(&sig, &in);
        stream_sample(&r, k, &in);
    }
    const uint32_t h_edge = edge_hash();
    const canc_rx_counters_t *c = &r.rx.counters;
    line_t l = {{0}, 0u};
    ln_str(&l, "can frames=");
    ln_u32(&l, r.n_frames);
    ln_ku(&l, "samples", r.n_samples);
    ln_str(&l, " tx_hash=");
    ln_hex(&l, r.h_tx);
    ln_str(&l, " rx_hash=");
    ln_hex(&l, r.h_rx);
    ln_str(&l, " edge_hash=");
    ln_hex(&l, h_edge);
    ln_ku(&l, "rx_ok", c->rx_ok);
    ln_ku(&l, "rx_crc", c->rx_crc);
    ln_ku(&l, "rx_lost", c->rx_lost);
    ln_ku(&l, "incomplete", r.srx.incomplete);
    const bool ok = (c->rx_crc > 0u) && (c->rx_ok + c->rx_crc == r.n_frames) &&
                    (r.n_samples == 1000u) && (r.srx.incomplete > 0u);
    ln_str(&l, ok ? " ok" : " FAIL");
    ln_emit(&l, write);
    return ok;
}
