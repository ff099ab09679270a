/* board_store_capacity / board_store_read of a memory-mapped flash store (store_mapped.h). */
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "board.h"
#include "store_mapped.h"

uint32_t board_store_capacity(void)
{
    return (uint32_t)(__store_end - __store_start);
}

bool board_store_read(uint8_t *buf, uint32_t n)
{
    if (n > board_store_capacity()) {
        return false;
    }
    memcpy(buf, __store_start, n);
    return true;
}
