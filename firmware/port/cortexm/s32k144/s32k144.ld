/* NXP S32K144: 512 KiB program flash at 0 (vector table at 0, the flash
 * configuration field at 0x400..0x40F inside the .vectors block), SRAM_U
 * 28 KiB at 0x20000000 for data, bss and stack. (SRAM_L at 0x1FFF8000 is on
 * the other bus and left unused: no object may straddle 0x20000000.) The
 * reset code clears the RAM region with word stores before any C runs (ECC).
 * The last 4 KiB sector of program flash is the configuration store
 * (board_s32k144_store.c), outside the image. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 508K
    STORE (r)   : ORIGIN = 0x0007F000, LENGTH = 4K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 28K
}
STACK_SIZE = 4K;
__ram_start = ORIGIN(RAM);
__ram_end = ORIGIN(RAM) + LENGTH(RAM);
INCLUDE sections.ld
SECTIONS
{
    .store (NOLOAD) : { __store_start = .; . = . + LENGTH(STORE); __store_end = .; } > STORE
}
ASSERT(s32k_vectors == 0, "the S32K144 vector table must start the flash")
ASSERT(__store_start == 0x7F000 && __store_end == 0x80000,
       "the S32K144 store must be the last 4 KiB program-flash sector")
