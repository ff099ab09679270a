#!/bin/sh
# Build the board tests of this tree against the board layer of another commit
# (default d5370f9, before issue 23) and run them: how the defects they catch
# showed. The old sources get only the host build's register redirection (the
# same as firmware/port/cortexm/board_host.h gives the current ones) and this
# tree's pure clock files (clock_tree.c, clock_*.c), which the tests' cross-checks
# call. Usage: tests/boards/against_commit.sh [COMMIT]   (from the tree's root)
set -eu
REV=${1:-d5370f9}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
git archive "$REV" firmware | tar -x -C "$W"
B=$W/firmware/port/cortexm
C=firmware/port/cortexm
cp $C/cm4.h $C/board_host.h $C/clock_tree.h $C/clock_tree.c $B/
cp $C/stm32f4/clock_stm32f4.[ch] $B/stm32f4/
cp $C/s32k144/clock_s32k144.[ch] $B/s32k144/
python3 - "$B" <<'PY'
import sys
B = sys.argv[1]
def patch(p, pairs):
    s = open(p).read()
    for a, b in pairs:
        if a in s:
            s = s.replace(a, b)
    open(p, 'w').write(s)
H = '#ifdef SATMD_BOARD_HOST\n#include "../board_host.h"\n'
patch(B + '/stm32f4/stm32f4_regs.h', [(
    '#define STM32_REG(base, off) (*(volatile uint32_t *)((base) + (off)))',
    H + '#define STM32_REG(base, off) (*board_host_reg((uintptr_t)(base) + (off)))\n#else\n'
    '#define STM32_REG(base, off) (*(volatile uint32_t *)((base) + (off)))\n#endif')])
patch(B + '/s32k144/s32k144_regs.h', [(
    '#define S32K_REG(base, off) (*(volatile uint32_t *)((base) + (off)))',
    H + '#define S32K_REG(base, off) (*board_host_reg((uintptr_t)(base) + (off)))\n'
    '#define S32K_REG8(a) (*board_host_reg8((uintptr_t)(a)))\n#else\n'
    '#define S32K_REG(base, off) (*(volatile uint32_t *)((base) + (off)))\n'
    '#define S32K_REG8(a) (*(volatile uint8_t *)(a))\n#endif'),
    ('#define FTFC_REG8(off) (*(volatile uint8_t *)(FTFC_BASE + (off)))',
     '#define FTFC_REG8(off) S32K_REG8(FTFC_BASE + (off))')])
patch(B + '/s32k144/board_s32k144.c', [
    ('__attribute__((naked, noreturn)) void s32k_reset(void)\n{',
     '#ifndef SATMD_BOARD_HOST\n__attribute__((naked, noreturn)) void s32k_reset(void)\n{'),
    ('                     ".ltorg");\n}', '                     ".ltorg");\n}\n#else\nvoid s32k_reset(void) {}\n#endif'),
    ('#define D cm4_default_handler\ntypedef struct {', '#ifndef SATMD_BOARD_HOST\n#define D cm4_default_handler\ntypedef struct {'),
    ('== 0x400u) ? 1 : -1];', '== 0x400u) ? 1 : -1];\n#endif')])
patch(B + '/s32k144/board_s32k144_can.c', [(
    '    for (uint32_t i = 0u; i < WAIT_LIMIT; ++i) {\n        if ((*reg & mask) == want) {',
    '    for (uint32_t i = 0u; i < WAIT_LIMIT; ++i) {\n#ifdef SATMD_BOARD_HOST\n'
    '        board_host_poll(reg);\n#endif\n        if ((*reg & mask) == want) {')])
PY
T=tests/boards
# the CAN database of this tree's DBC (a commit since it is generated: satmd/can_wire_db.h)
python3 tools/satmd_tools/bus/gen_wire.py msgs/satmd.dbc "$W/gen/satmd/can_wire_db.h"
F="-std=c99 -ffp-contract=off -w -DSATMD_BOARD_HOST -I$B -I$W/firmware/core/include -I$W/firmware/wire/include -I$W/gen -I$T"
cc $F -I$B/stm32f4 $T/test_board_stm32f4.c $T/host_regs.c $B/stm32f4/*.c $B/clock_tree.c -lm \
  -o "$W/stm32" 2>/dev/null || cc $F -I$B/stm32f4 $T/test_board_stm32f4.c $T/host_regs.c \
  $B/stm32f4/board_stm32f4.c $B/stm32f4/clock_stm32f4.c $B/clock_tree.c -lm -o "$W/stm32"
rc=0
"$W/stm32" || rc=1
for mv in 3300 5000; do
  cc $F -DSATMD_S32K_VDD_MV=$mv -I$B/s32k144 $T/test_board_s32k144.c $T/host_regs.c \
    $B/s32k144/board_s32k144.c $B/s32k144/board_s32k144_can.c $B/s32k144/board_s32k144_store.c \
    $B/s32k144/clock_s32k144.c $B/store_mapped.c $B/clock_tree.c -lm -o "$W/s32k$mv"
  "$W/s32k$mv" || rc=1
done
exit $rc
