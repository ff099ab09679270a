/*
 * satmd CAN codec: the database of msgs/satmd.dbc (identifiers, E2E Data ID
 * bases, cycle times) and the names of statuses and counters (see
 * satmd/can_codec.h).
 */
#include "satmd/can_codec.h"

/* ---- database ------------------------------------------------------------ */
static const canc_msg_info_t k_info[CANC_MSG_COUNT] = {
    {CANC_ID_CTRL_CMD, "CTRL_CMD", 0x10u, 2u},
    {CANC_ID_RIG_ACCEL, "RIG_ACCEL", 0x20u, 2u},
    {CANC_ID_RIG_LVDT, "RIG_LVDT", 0x30u, 2u},
    {CANC_ID_RIG_EXC, "RIG_EXC", 0x40u, 2u},
    {CANC_ID_RIG_SYNC, "RIG_SYNC", 0x50u, 2u},
    {CANC_ID_RIG_TIME, "RIG_TIME", 0x60u, 100u},
    {CANC_ID_CTRL_STATUS, "CTRL_STATUS", 0x70u, 50u},
    {CANC_ID_CTRL_COUNTERS, "CTRL_COUNTERS", 0x80u, 50u},
    {CANC_ID_OP_PARAM, "OP_PARAM", 0x90u, 0u},
    {CANC_ID_CTRL_PARAM_ACK, "CTRL_PARAM_ACK", 0xA0u, 0u},
    {CANC_ID_OP_CONFIG, "OP_CONFIG", 0xB0u, 0u},
    {CANC_ID_CTRL_CONFIG_ACK, "CTRL_CONFIG_ACK", 0xC0u, 0u},
    {CANC_ID_CTRL_PARAM_CHANGE, "CTRL_PARAM_CHANGE", 0xD0u, 0u},
};

const canc_msg_info_t *canc_msg_info(canc_msg_t msg)
{
    if ((unsigned)msg >= (unsigned)CANC_MSG_COUNT) {
        return NULL;
    }
    return &k_info[msg];
}

canc_msg_t canc_msg_from_id(uint32_t id)
{
    unsigned i;
    for (i = 0u; i < (unsigned)CANC_MSG_COUNT; ++i) {
        if (k_info[i].id == id) {
            return (canc_msg_t)i;
        }
    }
    return CANC_MSG_COUNT;
}

const char *canc_status_name(canc_status_t st)
{
    switch (st) {
    case CANC_OK: return "ok";
    case CANC_E_UNKNOWN_ID: return "unknown_id";
    case CANC_E_DLC: return "dlc";
    case CANC_E_CRC: return "crc";
    case CANC_E_REPEATED: return "repeated";
    case CANC_E_SEQUENCE: return "sequence";
    case CANC_W_CLAMPED: return "clamped";
    case CANC_W_INVALID: return "invalid";
    default: return "?";
    }
}

static const char *const k_counter_names[CANC_CNT_COUNT] = {
    "rx_ok", "rx_crc", "rx_repeated", "rx_sequence", "rx_dlc", "rx_unknown_id",
    "rx_lost", "rx_invalid", "rx_kernel_drops", "rx_error_frames", "tx_retries",
    "tx_dropped", "samples_incomplete", "steps", "steps_missing", "core_rejected",
    "params_accepted", "params_rejected", "seq_out_of_order", "seq_jumps_refused",
    "seq_resyncs", "seq_restarts", "bus_off", "config_requests", "config_refused",
    "writes_disabled", "writes_wrong_sender", "params_superseded", "params_dropped",
    "config_saves", "store_boot", "store_fallbacks", "store_write_failures",
};

const char *canc_counter_name(canc_counter_idx_t idx)
{
    if ((unsigned)idx >= (unsigned)CANC_CNT_COUNT) {
        return "?";
    }
    return k_counter_names[idx];
}
