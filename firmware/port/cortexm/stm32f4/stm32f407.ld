/* STM32F407xG: 1 MiB flash at 0x08000000 (aliased at 0 on boot), 128 KiB
 * SRAM1+SRAM2 at 0x20000000. (The 64 KiB CCM at 0x10000000 is unused.)
 * Flash sectors 0-3 are 16 KiB: sector 0 holds the vector table only,
 * sector 1 is the configuration store (board_stm32f4_store.c; erasing it
 * never stalls on code of its own, and 16 KiB is the part's shortest erase),
 * the code starts at sector 2. */
MEMORY
{
    VECTORS (rx) : ORIGIN = 0x08000000, LENGTH = 16K
    STORE (r)    : ORIGIN = 0x08004000, LENGTH = 16K
    FLASH (rx)   : ORIGIN = 0x08008000, LENGTH = 992K
    RAM   (rwx)  : ORIGIN = 0x20000000, LENGTH = 128K
}
STACK_SIZE = 4K;
SECTIONS
{
    .vectors : { KEEP(*(.vectors)) } > VECTORS
    .store (NOLOAD) : { __store_start = .; . = . + LENGTH(STORE); __store_end = .; } > STORE
}
INCLUDE sections.ld
ASSERT(__store_start == 0x08004000 && __store_end == 0x08008000,
       "the STM32F407 store must be flash sector 1 (board_stm32f4_store.c erases sector 1)")
