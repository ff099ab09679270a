/*
 * STM32F407 configuration store (board.h, board_store_*): flash sector 1,
 * 16 KiB at 0x08004000, reserved by stm32f407.ld (the vector table keeps
 * sector 0, the code starts at sector 2, so erasing the store never touches
 * code and the erase is the shortest the part has: 16 KiB, typically 250 ms,
 * at most 500 ms at x32 parallelism, RM0090 / DS8626).
 *
 * write: unlock (FLASH_KEYR), clear the error flags, erase the sector (SER,
 * PSIZE x32), program the block word by word (PG), lock again, reset the
 * flash data cache, read back and compare. Every error flag (OPERR, WRPERR,
 * PGAERR, PGPERR, PGSERR) and every time-out fails the write. While the
 * sector is busy, a read of flash would stall the bus (and with it the
 * watchdog's refresh): the command start and the busy wait run from RAM
 * (.ramfunc) with interrupts masked, and the wait refreshes the IWDG
 * (~10 ms, the loop's setting) itself, bounded by TIM5 (2 s erase, 1 ms per
 * word) and by a poll count should TIM5 not run. Needs VDD 2.7-3.6 V (x32).
 */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "../board.h"
#include "../cm4.h"
#include "../store_mapped.h"
#include "stm32f4_regs.h"


#define STORE_SECTOR 1u
#define ERASE_LIMIT_US 2000000u /* 4 x the datasheet's maximum */
#define WORD_LIMIT_US 1000u     /* datasheet: at most 100 us per word */
#define POLLS_MAX 50000000u     /* if TIM5 stands still: > 2 s at 168 MHz */

/* *target = value (FLASH_CR with STRT, or a word into the sector), then wait
 * for BSY to clear; false on a time-out. Runs from RAM and touches no flash. */
__attribute__((section(".ramfunc"), noinline, long_call)) static bool
flash_op_ram(volatile uint32_t *target, uint32_t value, uint32_t limit_us)
{
    *target = value;
    const uint32_t t0 = TIM_CNT(TIM5_BASE);
    for (uint32_t i = 0u; i < POLLS_MAX; ++i) {
        if ((FLASH_SR & FLASH_SR_BSY) == 0u) {
            return true;
        }
        IWDG_KR = IWDG_KEY_RELOAD;
        if ((TIM_CNT(TIM5_BASE) - t0) > limit_us) {
            return false;
        }
    }
    return false;
}

static bool flash_unlock(void)
{
    if (!cm4_wait_bits(&FLASH_SR, FLASH_SR_BSY, 0u)) {
        return false;
    }
    if ((FLASH_CR & FLASH_CR_LOCK) != 0u) {
        FLASH_KEYR = FLASH_KEY1;
        FLASH_KEYR = FLASH_KEY2;
    }
    FLASH_SR = FLASH_SR_EOP | FLASH_SR_ERRORS; /* write 1 to clear */
    return (FLASH_CR & FLASH_CR_LOCK) == 0u;
}

static bool flash_erase_store(void)
{
    const uint32_t cr = FLASH_CR_PSIZE_X32 | FLASH_CR_SER | FLASH_CR_SNB(STORE_SECTOR);
    FLASH_CR = cr;
    const bool done = flash_op_ram(&FLASH_CR, cr | FLASH_CR_STRT, ERASE_LIMIT_US);
    return done && ((FLASH_SR & FLASH_SR_ERRORS) == 0u);
}

static bool flash_program(const uint8_t *buf, uint32_t n)
{
    FLASH_CR = FLASH_CR_PSIZE_X32 | FLASH_CR_PG;
    for (uint32_t i = 0u; i < n; i += 4u) {
        uint32_t w = 0xFFFFFFFFu; /* a partial last word keeps its tail erased */
        memcpy(&w, &buf[i], ((n - i) < 4u) ? (n - i) : 4u);
        volatile uint32_t *dst = (volatile uint32_t *)(void *)&__store_start[i];
        if (!flash_op_ram(dst, w, WORD_LIMIT_US) || ((FLASH_SR & FLASH_SR_ERRORS) != 0u)) {
            return false;
        }
    }
    return true;
}

bool board_store_write(const uint8_t *buf, uint32_t n)
{
    if ((n == 0u) || (n > board_store_capacity())) {
        return false;
    }
    cm4_irq_disable(); /* the handlers and the vector table are in flash */
    const bool ok = flash_unlock() && flash_erase_store() && flash_program(buf, n);
    FLASH_CR = FLASH_CR_LOCK; /* clears PG / SER too */
    /* the data cache may still hold the sector as it was */
    FLASH_ACR &= ~FLASH_ACR_DCEN;
    FLASH_ACR |= FLASH_ACR_DCRST;
    FLASH_ACR &= ~FLASH_ACR_DCRST;
    FLASH_ACR |= FLASH_ACR_DCEN;
    cm4_irq_enable();
    return ok && (memcmp(__store_start, buf, n) == 0);
}
