/* ARM MPS2 AN386 (Cortex-M4) as QEMU models it: 4 MiB SSRAM at 0 acting as
 * flash (the vector table is read from 0), 4 MiB SSRAM at 0x20000000. The
 * golden-vector image uses only a small part of it. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
STACK_SIZE = 16K;
INCLUDE sections.ld
