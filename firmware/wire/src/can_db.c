/*
 * satmd CAN codec: the database of msgs/satmd.dbc (identifiers, names, E2E
 * Data ID bases, cycle times; the rows generated into satmd/can_wire_db.h)
 * and the names of statuses and counters (see satmd/can_codec.h).
 */
#include "satmd/can_codec.h"

/* ---- database ------------------------------------------------------------ */
#define INFO_ROW(id, name, data_id_base, cycle_ms) {(id), (name), (data_id_base), (cycle_ms)},
static const canc_msg_info_t k_info[CANC_MSG_COUNT] = {CANC_DB_MESSAGES(INFO_ROW)};

const canc_msg_info_t *canc_msg_info(canc_msg_t msg)
{
    if ((unsigned)msg >= (unsigned)CANC_MSG_COUNT) {
        return NULL;
    }
    return &k_info[msg];
}

canc_msg_t canc_msg_from_id(uint32_t id)
{
    for (unsigned i = 0u; i < (unsigned)CANC_MSG_COUNT; ++i) {
        if (k_info[i].id == id) {
            return (canc_msg_t)i;
        }
    }
    return CANC_MSG_COUNT;
}

#define NAME_ROW(name) name,
static const char *const k_counter_names[CANC_CNT_COUNT] = {CANC_DB_COUNTERS(NAME_ROW)};

const char *canc_counter_name(canc_counter_idx_t idx)
{
    if ((unsigned)idx >= (unsigned)CANC_CNT_COUNT) {
        return "?";
    }
    return k_counter_names[idx];
}
