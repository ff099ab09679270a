/*
 * Reset entry shared by the Cortex-M4F boards: FPU on, .data copied from
 * flash, .bss cleared, then main(). The vector tables live with each board
 * (their interrupt lists differ); they point slot 1 here.
 */
#include <stdint.h>

#include "cm4.h"

/* Linker script symbols (sections.ld) */
extern uint32_t __data_load[];
extern uint32_t __data_start[];
extern uint32_t __data_end[];
extern uint32_t __bss_start[];
extern uint32_t __bss_end[];

void cm4_reset_handler(void)
{
    /* CP10/CP11 full access before the first floating-point instruction. */
    CM4_SCB_CPACR |= CM4_CPACR_CP10_CP11_FULL;
    cm4_dsb_isb();

    const uint32_t *src = __data_load;
    for (uint32_t *dst = __data_start; dst < __data_end; ++dst) {
        *dst = *src;
        ++src;
    }
    for (uint32_t *dst = __bss_start; dst < __bss_end; ++dst) {
        *dst = 0u;
    }

    (void)main();
    for (;;) {
        cm4_wfi();
    }
}

/* Unexpected exception or interrupt: stop here (a debugger shows where);
 * on silicon the watchdog then resets the part into its safe state. */
__attribute__((weak)) void cm4_default_handler(void)
{
    cm4_irq_disable();
    for (;;) {
    }
}
