/*
 * Writes the seed corpora of the harnesses into DIR/<harness>/ (make fuzz-seeds; the
 * result is kept in tests/fuzz/corpus/): valid traffic the fuzzer then mutates, so that
 * it starts past the checksums and fingerprints.
 *   fuzz_can_node  60 samples of a 23 Hz motion as the rig sends them (4 frames each,
 *                  E2E protected), with OP_PARAM and OP_CONFIG frames between
 *   fuzz_lcm       LCM datagrams: sensor frames and a ctrl_params request
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "lcmtypes/satmd_ctrl_params.h"
#include "lcmtypes/satmd_sensor_frame.h"
#include "fuzz_common.h"
#include "satmd/can_codec.h"

static FILE *open_seed(const char *dir, const char *harness, const char *name)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, harness);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/%s/%s", dir, harness, name);
    FILE *f = fopen(path, "wb");
    if (f == NULL)
        perror(path);
    return f;
}

static void put_frame(FILE *f, const canc_frame_t *fr)
{
    const unsigned char head[3] = {(unsigned char)(fr->id & 0xFFu), (unsigned char)(fr->id >> 8), fr->dlc};
    fwrite(head, 1, 3, f);
    fwrite(fr->data, 1, 8, f);
}

static void can_seeds(const char *dir)
{
    FILE *f = open_seed(dir, "fuzz_can_node", "sine_with_params");
    if (f == NULL)
        return;
    for (uint32_t k = 0; k < 60u; ++k) {
        const float t = (float)k * 0.002f, w = 2.0f * 3.14159265f * 23.0f;
        canc_sample_t s;
        memset(&s, 0, sizeof s);
        s.seq = k;
        s.have = 0x7u;
        s.accel.accel_primary_mps2 = 0.5f * sinf(w * t);
        s.accel.accel_aux_mps2 = 3.0f * sinf(w * t - 1.2f);
        s.lvdt.lvdt_rel_m = 1e-4f * sinf(w * t + 0.4f);
        s.exc.force_N = 160.0f * sinf(w * t);
        canc_frame_t fr[4];
        canc_encode_sample(&s, fr);
        for (int i = 0; i < 4; ++i)
            put_frame(f, &fr[i]);
        if (k % 20u == 10u) {
            canc_msg_data_t m;
            memset(&m, 0, sizeof m);
            m.msg = CANC_MSG_OP_PARAM;
            m.counter = (uint8_t)((k / 20u) & 0xFu);
            m.u.param.param = (uint8_t)(k / 20u); /* law, then w, then cmd_on_V */
            m.u.param.value = k / 20u == 1u ? 30.0f : 3.0f;
            m.u.param.sender = 1u; /* the harness's writer */
            m.u.param.token = (uint8_t)(k & 0xFu);
            canc_frame_t p;
            canc_encode(&m, &p);
            put_frame(f, &p);
        }
        if (k % 20u == 15u) { /* a configuration request: set, then reinit, then get */
            canc_msg_data_t m;
            memset(&m, 0, sizeof m);
            m.msg = CANC_MSG_OP_CONFIG;
            m.counter = (uint8_t)((k / 20u) & 0xFu);
            m.u.config.op = (uint8_t)(k / 20u == 1u ? 5u : (k / 20u == 0u ? 1u : 0u));
            m.u.config.index = 2u; /* hp_corner_hz */
            m.u.config.value = 2.0f;
            m.u.config.sender = 1u;
            m.u.config.token = (uint8_t)(k & 0xFu);
            canc_frame_t p;
            canc_encode(&m, &p);
            put_frame(f, &p);
        }
    }
    fclose(f);
}

static size_t datagram(uint8_t *buf, size_t cap, uint32_t seq, const char *channel,
                       const uint8_t *payload, size_t n)
{
    const size_t cl = strlen(channel) + 1u;
    if (8u + cl + n > cap)
        return 0;
    const uint32_t magic = 0x4c433032u;
    for (int i = 0; i < 4; ++i) {
        buf[i] = (uint8_t)(magic >> (24 - 8 * i));
        buf[4 + i] = (uint8_t)(seq >> (24 - 8 * i));
    }
    memcpy(buf + 8, channel, cl);
    memcpy(buf + 8 + cl, payload, n);
    return 8u + cl + n;
}

static void put_datagram(FILE *f, const uint8_t *d, size_t n)
{
    const unsigned char len[2] = {(unsigned char)(n & 0xFFu), (unsigned char)(n >> 8)};
    fwrite(len, 1, 2, f);
    fwrite(d, 1, n, f);
}

static void lcm_seeds(const char *dir)
{
    FILE *f = open_seed(dir, "fuzz_lcm", "frames_and_params");
    if (f == NULL)
        return;
    uint8_t payload[512], dg[600];
    for (int k = 0; k < 20; ++k) {
        satmd_sensor_frame s;
        memset(&s, 0, sizeof s);
        s.seq = k;
        s.t_s = k * 0.002;
        s.accel_primary_mps2 = 0.5f * sinf(0.289f * (float)k);
        s.accel_aux_mps2 = 3.0f * sinf(0.289f * (float)k - 1.2f);
        s.lvdt_rel_m = 1e-4f * sinf(0.289f * (float)k + 0.4f);
        s.flags = SATMD_SENSOR_FRAME_FLAG_LOCKSTEP;
        const int n = satmd_sensor_frame_encode(payload, 0, (int)sizeof payload, &s);
        if (n > 0)
            put_datagram(f, dg, datagram(dg, sizeof dg, (uint32_t)k, "SATMD_SENSOR", payload, (size_t)n));
    }
    satmd_ctrl_params p;
    memset(&p, 0, sizeof p);
    p.request_id = 7;
    p.sender_id = FUZZ_WRITER;
    p.mask = SATMD_CTRL_PARAMS_SET_W_PER_S | SATMD_CTRL_PARAMS_SET_LAW;
    p.w_per_s = 30.0f;
    p.law = 3;
    const int n = satmd_ctrl_params_encode(payload, 0, (int)sizeof payload, &p);
    if (n > 0)
        put_datagram(f, dg, datagram(dg, sizeof dg, 99u, "SATMD_PARAMS", payload, (size_t)n));
    fclose(f);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: fuzz_seeds DIR\n");
        return 2;
    }
    mkdir(argv[1], 0755);
    can_seeds(argv[1]);
    lcm_seeds(argv[1]);
    return 0;
}
