/*
 * Reading an LCM udpm group's socket directly (no liblcm receive thread).
 *
 * liblcm's udpm provider receives on a thread of its own and hands each message
 * to the caller through a pipe: two thread wake-ups per message, plus one of the
 * receive thread for every datagram of the group the process does not take. The
 * lockstep loop processes (satmd-ctrl, rig-emu) and satmd-logger therefore read
 * the group's socket themselves, in the udpm wire format, and keep publishing
 * through liblcm (whose instance then never creates its receive side).
 * SATMD_LCM_DIRECT=0 in the environment keeps liblcm's receive path.
 */
#ifndef SATMD_UDPM_DIRECT_H
#define SATMD_UDPM_DIRECT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define UDPM_MAGIC_SHORT 0x4c433032u /* "LC02": a whole message in one datagram */
#define UDPM_MAGIC_LONG 0x4c433033u  /* "LC03": a fragment of a large message */

/* "udpm://ADDR:PORT?opts" (NULL or "": liblcm's default group 239.255.76.67:7667)
 * -> a non-blocking socket bound to the port and joined to the group only, with
 * the URL's recv_buf_size applied and, if `timestamps`, SO_TIMESTAMP on.
 * -1 when SATMD_LCM_DIRECT=0, the URL is not udpm (then liblcm receives), or the
 * socket could not be set up. */
int udpm_direct_open(const char *url, bool timestamps);

/* Split a short ("LC02") datagram into channel and payload. false for a fragment,
 * a datagram that is not LCM, or a channel name without its NUL; *is_fragment
 * tells the first case apart. */
bool udpm_parse_short(const uint8_t *buf, size_t n, const char **channel, const uint8_t **payload,
                      uint32_t *payload_size, bool *is_fragment);

#ifdef __cplusplus
}
#endif

#endif
