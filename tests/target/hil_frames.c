/*
 * The CAN frames of the hardware-in-the-loop replay (make test-target): the
 * emulated rig's recorded motion (recorded_rig.h, rig-emu davbg, 3 s chirp)
 * as the rig sends it in lockstep, RIG_ACCEL / RIG_LVDT / RIG_EXC / RIG_SYNC
 * per sample through the CAN codec, in candump -l format on stdout. Both
 * satmd-ctrl (--can replay:...) and the Cortex-M image under qemu read it;
 * their CTRL_CMD and CTRL_PARAM_ACK frames must be the same, bit for bit.
 *
 * Besides the plain samples it holds what the receive paths must treat alike:
 * RIG_TIME every 100 samples; parameter requests from sender 1 (w = 60 at
 * sample 200, a refused w = -5 and an unknown id at 500, law = VBG at 800,
 * cmd_on_V = 9 at 1100) and one from sender 2 (1150); configuration requests
 * (OP_CONFIG, without --silence) at 1200: a GET from sender 3, a staged SET of
 * hp_corner_hz, a SET from sender 2, an unknown index, an out-of-range value,
 * an online SET of w; at 1300 a REINIT (the hold runs to the end); a sample without its RIG_LVDT (300), one with a corrupted RIG_ACCEL
 * (400, CRC), eight samples with their RIG_SYNC only (1000..1007: stale,
 * fail-safe; then a counter jump the receiver refuses once, and gap filling);
 * the last sample flagged LAST. With --silence, a line "# silent 80" after
 * sample 600: 80 board ticks without a frame, for the board's own timeout
 * (satmd-ctrl skips comment lines; the replay board gives the ticks). (Every sample keeps its RIG_SYNC: the replay,
 * like a rig in lockstep, waits for the answer to each before the next.)
 */
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "recorded_rig.h"
#include "satmd/can_codec.h"
#include "satmd/ctl_cfgsrv.h"
#include "satmd/ctl_params.h"

static void put(uint32_t k, const canc_frame_t *f)
{
    printf("(%" PRIu32 ".%06" PRIu32 ") vcan0 %03" PRIX32 "#", k / 500u, (k % 500u) * 2000u, f->id);
    for (unsigned i = 0; i < f->dlc; ++i)
        printf("%02X", f->data[i]);
    printf("\n");
}

static uint8_t param_counter;
static uint8_t config_counter;
static uint8_t token; /* per request, as a tool chooses it */

static void param_from(uint32_t k, ctl_param_t id, float value, uint8_t sender)
{
    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_OP_PARAM;
    m.counter = param_counter;
    param_counter = (uint8_t)((param_counter + 1u) % 16u);
    m.u.param.param = (uint8_t)id;
    m.u.param.value = value;
    m.u.param.sender = sender;
    m.u.param.token = token;
    token = (uint8_t)((token + 1u) % 16u);
    canc_frame_t f;
    (void)canc_encode(&m, &f);
    put(k, &f);
}

static void param(uint32_t k, ctl_param_t id, float value)
{
    param_from(k, id, value, 1u);
}

static void config(uint32_t k, ctl_cfg_op_t op, uint32_t index, float value, uint8_t sender)
{
    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_OP_CONFIG;
    m.counter = config_counter;
    config_counter = (uint8_t)((config_counter + 1u) % 16u);
    m.u.config.op = (uint8_t)op;
    m.u.config.index = (uint8_t)index;
    m.u.config.value = value;
    m.u.config.sender = sender;
    m.u.config.token = token;
    token = (uint8_t)((token + 1u) % 16u);
    canc_frame_t f;
    (void)canc_encode(&m, &f);
    put(k, &f);
}

static uint32_t index_of(const char *key)
{
    return (uint32_t)(ctl_param_find(key) - ctl_params_table());
}

static void config_requests(uint32_t k)
{
    if (k == 1200u) {
        config(k, CTL_CFG_GET, index_of("w_per_s"), 0.0f, 3u);
        config(k, CTL_CFG_SET, index_of("hp_corner_hz"), 2.0f, 1u);
        config(k, CTL_CFG_SET, index_of("w_per_s"), 80.0f, 2u);
        config(k, CTL_CFG_SET, 200u, 1.0f, 1u);
        config(k, CTL_CFG_SET, index_of("cmd_on_V"), 12.0f, 1u);
        config(k, CTL_CFG_SET, index_of("w_per_s"), 90.0f, 1u);
    }
    if (k == 1300u)
        config(k, CTL_CFG_REINIT, 0u, 0.0f, 1u);
}

static void rig_time(uint32_t k)
{
    canc_msg_data_t m;
    memset(&m, 0, sizeof m);
    m.msg = CANC_MSG_RIG_TIME;
    m.counter = (uint8_t)((k / 100u) % 16u);
    m.u.time.rig_time_us = (uint64_t)k * 2000u;
    canc_frame_t f;
    (void)canc_encode(&m, &f);
    put(k, &f);
}

static void requests(uint32_t k)
{
    if (k == 200u)
        param(k, CTL_P_W_PER_S, 60.0f);
    if (k == 500u) {
        param(k, CTL_P_W_PER_S, -5.0f);
        param(k, (ctl_param_t)99, 1.0f);
    }
    if (k == 800u)
        param(k, CTL_P_LAW, (float)CTL_LAW_VBG);
    if (k == 1100u)
        param(k, CTL_P_CMD_ON_V, 9.0f);
    if (k == 1150u)
        param_from(k, CTL_P_LAW, (float)CTL_LAW_PASSIVE, 2u); /* not the writer */
}

int main(int argc, char **argv)
{
    const bool silence = argc > 1 && strcmp(argv[1], "--silence") == 0;
    for (uint32_t k = 0; k < REC_N; ++k) {
        if (silence && k == 601u)
            printf("# silent 80\n");
        if (k % 100u == 0u)
            rig_time(k);
        requests(k);
        if (!silence)
            config_requests(k);
        canc_sample_t s;
        memset(&s, 0, sizeof s);
        s.seq = k;
        s.sync_flags = (uint8_t)(CANC_SYNC_LOCKSTEP | (k + 1u == REC_N ? CANC_SYNC_LAST : 0u));
        s.have = 0x7u;
        s.accel.accel_primary_mps2 = (float)rec_rig[k][0] * REC_ACCEL_MPS2_PER_COUNT;
        s.accel.accel_aux_mps2 = (float)rec_rig[k][1] * REC_ACCEL_MPS2_PER_COUNT;
        s.lvdt.lvdt_rel_m = (float)rec_rig[k][2] * REC_LVDT_M_PER_COUNT;
        s.exc.accel_shaker_mps2 = 40.0f * s.accel.accel_primary_mps2;
        canc_frame_t f[4];
        (void)canc_encode_sample(&s, f);
        if (k == 400u)
            f[0].data[5] ^= 0x04u;
        const bool lost_parts = (k >= 1000u) && (k < 1008u); /* RIG_SYNC only */
        for (unsigned i = 0; i < 4u; ++i)
            if (!(k == 300u && i == 1u) && !(lost_parts && i < 3u))
                put(k, &f[i]);
    }
    return 0;
}
