/*
 * The configuration store of a board whose store is a flash sector mapped in
 * the address space (STM32F407, S32K144): the sector is the linker script's
 * .store section, __store_start .. __store_end. store_mapped.c supplies the
 * two board.h functions that are the same for every such board (capacity and
 * read); the board's own file supplies board_store_write (its flash
 * controller's erase and program), which may use these symbols.
 */
#ifndef SATMD_STORE_MAPPED_H
#define SATMD_STORE_MAPPED_H

#include <stdint.h>

extern uint8_t __store_start[]; /* the board's linker script */
extern uint8_t __store_end[];

#endif /* SATMD_STORE_MAPPED_H */
