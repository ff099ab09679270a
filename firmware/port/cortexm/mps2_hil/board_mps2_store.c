/*
 * The replay board's configuration store (board.h, board_store_*): RAM that
 * behaves like the boards' flash sectors, so the port's store path runs
 * under qemu as it does on silicon:
 *   erased    every byte 0xFF (a missing host file reads as an erased sector)
 *   program   can only clear bits: a byte that would need a 0 turned back
 *             into 1 is refused and the write fails (a program without its
 *             erase, see "# store-fault")
 *   write     erase + program + read back, like the boards
 * The sector persists across qemu runs in the host file STORE_FILE in qemu's
 * working directory (semihosting): read at the first access, written whole
 * after each write (a failed one leaves what the sector then holds, as on
 * silicon). A "reboot" is a second run of the same image
 * in the same directory; the test edits the file between runs.
 *
 * Test entries, lines of the replay file (hil_frames.log), each served when
 * the replay reaches it, in the loop's context between two steps (the
 * configuration requests themselves come as OP_CONFIG frames):
 *   "# store"      -> "# store boot=S fallbacks=N saves=N failures=N"
 *   "# store-fault skip-erase"   the next write programs without erasing
 * Each write prints "# store-write bytes=N damper_mV=M ok=0|1" (the damper
 * level the port set before it).
 */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "../board.h"
#include "../port_cm.h"
#include "../semihost.h"
#include "mps2_hil.h"

#define SECTOR_BYTES 4096u /* as the S32K144's */
static const char STORE_FILE[] = "satmd_store.bin";

static uint8_t sector[SECTOR_BYTES];
static bool loaded;
static bool skip_erase; /* test fault: the next write does not erase first */

static void load(void)
{
    if (loaded) {
        return;
    }
    memset(sector, 0xFF, sizeof sector);
    const int32_t fd = semihost_open_read(STORE_FILE, sizeof STORE_FILE - 1u);
    if (fd >= 0) {
        (void)semihost_read(fd, sector, sizeof sector);
        (void)semihost_close(fd);
    }
    loaded = true;
}

static bool persist(void)
{
    const int32_t fd = semihost_open_write(STORE_FILE, sizeof STORE_FILE - 1u);
    if (fd < 0) {
        return false;
    }
    const bool ok = semihost_write_file(fd, sector, sizeof sector);
    return semihost_close(fd) && ok;
}

uint32_t board_store_capacity(void) { return SECTOR_BYTES; }

bool board_store_read(uint8_t *buf, uint32_t n)
{
    if (n > SECTOR_BYTES) {
        return false;
    }
    load();
    memcpy(buf, sector, n);
    return true;
}

/* flash programming: bits go from 1 to 0 only */
static bool program(const uint8_t *buf, uint32_t n)
{
    for (uint32_t i = 0u; i < n; ++i) {
        const bool refused = (uint8_t)(sector[i] & buf[i]) != buf[i]; /* needs an erase */
        sector[i] &= buf[i]; /* the bits that can go to 0 do, as in a flash cell */
        if (refused) {
            return false; /* the program stops with an error */
        }
    }
    return true;
}

bool board_store_write(const uint8_t *buf, uint32_t n)
{
    if ((n == 0u) || (n > SECTOR_BYTES)) {
        return false;
    }
    load();
    if (!skip_erase) {
        memset(sector, 0xFF, sizeof sector);
    }
    skip_erase = false;
    bool ok = program(buf, n) && (memcmp(sector, buf, n) == 0);
    ok = persist() && ok; /* what the sector holds now, also after a refused program */
    const float mv = mps2_cmd_V * 1000.0f;
    mps2_out_str("# store-write bytes=");
    mps2_out_dec(n);
    mps2_out_str(" damper_mV=");
    mps2_out_dec((mv > 0.0f) ? (uint32_t)(mv + 0.5f) : 0u);
    mps2_out_str(ok ? " ok=1\n" : " ok=0\n");
    return ok;
}

/* ---- test entries ------------------------------------------------------------------ */

static void store_line(void)
{
    mps2_out_str("# store boot=");
    mps2_out_str(ctl_store_status_name(port_cm_store.boot));
    mps2_out_str(" fallbacks=");
    mps2_out_dec(port_cm_store.fallbacks);
    mps2_out_str(" saves=");
    mps2_out_dec(port_cm_store.saves);
    mps2_out_str(" failures=");
    mps2_out_dec(port_cm_store.write_failures);
    mps2_out_str("\n");
}

bool mps2_test_line(const char *line)
{
    if (strcmp(line, "# store") == 0) {
        store_line();
    } else if (strcmp(line, "# store-fault skip-erase") == 0) {
        skip_erase = true;
    } else {
        return false;
    }
    return true;
}
