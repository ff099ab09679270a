/* Shared by the replay board's files (board_mps2_hil.c, board_mps2_store.c). */
#ifndef SATMD_MPS2_HIL_H
#define SATMD_MPS2_HIL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* onto the semihosting console, buffered (flushed at the end of the run) */
void mps2_out(const char *s, size_t n);
void mps2_out_str(const char *s);
void mps2_out_dec(uint32_t v);

/* the newest damper command the port wrote to the board's output [V] */
extern float mps2_cmd_V;

/* A "# ..." line of the replay file that is not a silence: the test entries
 * of board_mps2_store.c ("# store", "# store-fault");
 * false when it is none of them (an ordinary comment). */
bool mps2_test_line(const char *line);

#endif /* SATMD_MPS2_HIL_H */
