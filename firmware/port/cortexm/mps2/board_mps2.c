/*
 * ARM MPS2 AN386 (Cortex-M4F) as modelled by qemu-system-arm: the board of
 * the target test image. No peripherals beyond the core's SysTick; output
 * and exit status go through semihosting. A fault ends the run with exit
 * status 99 and a message, instead of hanging the test.
 */
#include <stdint.h>

#include "../cm4.h"
#include "../semihost.h"

extern uint32_t __stack_top[];

static void mps2_fault(void)
{
    static const char msg[] = "FAULT: unexpected exception on the Cortex-M4 image\n";
    semihost_write(msg, sizeof msg - 1u);
    semihost_exit(99);
}

void cm4_default_handler(void) { mps2_fault(); }

/* 16 system exceptions; the image enables no external interrupt. */
__attribute__((section(".vectors"), used)) const cm4_vector_t mps2_vectors[16] = {
    (cm4_vector_t)(uintptr_t)__stack_top, /* initial SP */
    cm4_reset_handler,                    /* reset */
    mps2_fault,                           /* NMI */
    mps2_fault,                           /* HardFault */
    mps2_fault,                           /* MemManage */
    mps2_fault,                           /* BusFault */
    mps2_fault,                           /* UsageFault */
    0, 0, 0, 0,                           /* reserved */
    mps2_fault,                           /* SVCall */
    mps2_fault,                           /* DebugMonitor */
    0,                                    /* reserved */
    mps2_fault,                           /* PendSV */
    mps2_fault,                           /* SysTick (never enabled as an IRQ) */
};
