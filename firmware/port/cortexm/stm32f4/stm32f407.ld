/* STM32F407xG: 1 MiB flash at 0x08000000 (aliased at 0 on boot), 128 KiB
 * SRAM1+SRAM2 at 0x20000000. (The 64 KiB CCM at 0x10000000 is unused.) */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
STACK_SIZE = 4K;
INCLUDE sections.ld
