# Cortex-M4F: the firmware image of every board in the list below, the golden-vector
# image and the CAN replay image for qemu-system-arm -M mps2-an386.
#
#   make firmware-arm   per board ELF (+ .hex/.bin) + map + size report in $(BUILD)/arm/,
#                       budgets printed
#   make test-target    golden vectors on host and under QEMU, bit-identical; budgets;
#                       the configuration store across qemu runs (test_target_store.py)
#
# Built with plain rules (no CMake toolchain): the image is a handful of files.

ARM_DIR    := $(BUILD)/arm
ARM_OBJ    := $(ARM_DIR)/obj
ARM_CC     := arm-none-eabi-gcc
ARM_AR     := arm-none-eabi-ar
ARM_SIZE   := arm-none-eabi-size
ARM_QEMU   := qemu-system-arm
# 2^7 ns of virtual time per instruction: 3.2 SysTick ticks per instruction
# on mps2-an386 (25 MHz), enough to count single instructions.
ARM_ICOUNT := 7

ARM_ARCH   := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
ARM_OPT    := -O2
ARM_COMMON := $(ARM_ARCH) -std=c99 -ffp-contract=off $(ARM_OPT) -g \
              -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su \
              -Wall -Wextra -Wdouble-promotion -Wshadow -Werror -MMD -MP
# the core and the CAN wire get the same warnings as their host build; the board
# refills the CAN node's parameter queue only when it is empty, 3 frames at most
# the CAN database, generated from msgs/satmd.dbc (satmd/can_wire_db.h, as the host build)
ARM_GEN_INC    := $(ARM_DIR)/gen/include
ARM_WIRE_DB    := $(ARM_GEN_INC)/satmd/can_wire_db.h
ARM_INC        := -Ifirmware/core/include -Ifirmware/app/include -Ifirmware/wire/include -I$(ARM_GEN_INC) \
                  -DCTL_PARAM_QUEUE_LEN=8u -DCTL_APP_FIFO_LEN=1u
ARM_CORE_FLAGS := $(ARM_COMMON) -Wpedantic -Wconversion $(ARM_INC)
ARM_PORT_FLAGS := $(ARM_COMMON) $(ARM_INC) -Ifirmware/port/cortexm
ARM_LDFLAGS := $(ARM_ARCH) -nostartfiles --specs=nano.specs -Wl,--gc-sections \
               -Lfirmware/port/cortexm -Wl,--no-warn-rwx-segments

# ---- the boards: one line each ------------------------------------------------------------
#   BOARD_<name> := <board dir> <linker script> <interrupt handlers, comma-separated>
#                   <core MHz> [-D...] [extra .c]
# Each builds $(ARM_DIR)/satmd-<name>.elf (+ .hex .bin .map) from startup.c, the port
# (port_cortexm.c, port_cortexm_hil.c) and every .c in its dir, with its defines and
# -I<board dir>; its budgets go to $(ARM_DIR)/budget-<name>.json. Adding a board: its dir
# (board.h implemented, vector table, registers, linker script) and one line here.
# SATMD_HIL_CAN=1: the sensor samples can come from the CAN sensor frames (strap at boot).
# clock_tree.c: the settings derived from the board's clock tree (its dir's clock_*.c).
# SATMD_S32K_VDD_MV: the S32K144's supply, 3300 or 5000 (the EVB's 5 V option): the PWM
# command's amplitude (board.h, board_output).
BOARD_stm32f407 := firmware/port/cortexm/stm32f4 firmware/port/cortexm/stm32f4/stm32f407.ld \
                   ADC_IRQHandler,cm4_default_handler 168 -DSATMD_HIL_CAN=1 \
                   firmware/port/cortexm/store_mapped.c firmware/port/cortexm/clock_tree.c
BOARD_s32k144   := firmware/port/cortexm/s32k144 firmware/port/cortexm/s32k144/s32k144.ld \
                   SysTick_Handler,ADC0_IRQHandler,cm4_default_handler 80 -DSATMD_HIL_CAN=1 \
                   -DSATMD_S32K_VDD_MV=3300 \
                   firmware/port/cortexm/store_mapped.c firmware/port/cortexm/clock_tree.c
# test boards: built the same way, no budgets. mps2hil: the port under qemu -M mps2-an386,
# its CAN bus a replay of recorded frames read by semihosting (make test-target), writes
# from sender 1; mps2hilro: the same built without SATMD_WRITER_ID (writes off)
TBOARD_mps2hil  := firmware/port/cortexm/mps2_hil firmware/port/cortexm/mps2/mps2_an386.ld \
                   cm4_default_handler 25 -DSATMD_HIL_CAN=1 -DSATMD_WRITER_ID=1 \
                   firmware/port/cortexm/semihost.c
TBOARD_mps2hilro := firmware/port/cortexm/mps2_hil firmware/port/cortexm/mps2/mps2_an386.ld \
                   cm4_default_handler 25 -DSATMD_HIL_CAN=1 firmware/port/cortexm/semihost.c

ARM_BOARDS  := $(sort $(patsubst BOARD_%,%,$(filter BOARD_%,$(.VARIABLES))))
ARM_TBOARDS := $(sort $(patsubst TBOARD_%,%,$(filter TBOARD_%,$(.VARIABLES))))
arm_board    = $(or $(BOARD_$(1)),$(TBOARD_$(1)))
board_dir    = $(word 1,$(call arm_board,$(1)))
board_ld     = $(word 2,$(call arm_board,$(1)))
board_isrs   = $(word 3,$(call arm_board,$(1)))
board_mhz    = $(word 4,$(call arm_board,$(1)))
board_defs   = $(filter -D%,$(call arm_board,$(1)))
board_src    = firmware/port/cortexm/startup.c firmware/port/cortexm/port_cortexm.c \
               firmware/port/cortexm/port_cortexm_hil.c firmware/port/cortexm/port_cortexm_cfg.c \
               $(sort $(wildcard $(call board_dir,$(1))/*.c)) $(filter %.c,$(call arm_board,$(1)))
board_obj    = $(patsubst %.c,$(ARM_DIR)/$(1)/obj/%.o,$(call board_src,$(1)))
board_elf    = $(ARM_DIR)/satmd-$(1).elf

# the core library holds the controller and the CAN wire (codec, node)
ARM_CORE_SRC := $(sort $(wildcard firmware/core/src/*.c)) $(sort $(wildcard firmware/app/src/*.c)) \
                $(sort $(wildcard firmware/wire/src/*.c))
ARM_CORE_OBJ := $(patsubst %.c,$(ARM_OBJ)/%.o,$(ARM_CORE_SRC))
ARM_CORE_LIB := $(ARM_DIR)/libsatmd_core.a

ARM_MPS2_SRC := firmware/port/cortexm/startup.c firmware/port/cortexm/semihost.c \
                firmware/port/cortexm/mps2/board_mps2.c \
                $(filter-out tests/target/golden_host.c,$(wildcard tests/target/golden*.c))
ARM_MPS2_OBJ := $(patsubst %.c,$(ARM_OBJ)/%.o,$(ARM_MPS2_SRC))
ARM_MPS2_ELF := $(ARM_DIR)/satmd-golden-mps2.elf
ARM_MPS2_LD  := firmware/port/cortexm/mps2/mps2_an386.ld

ARM_ELFS := $(foreach b,$(ARM_BOARDS),$(call board_elf,$(b)))
ARM_TELFS := $(foreach b,$(ARM_TBOARDS),$(call board_elf,$(b)))

ARM_BUDGET := firmware/port/cortexm/tools/arm_budget.py
ARM_QEMU_CMD = $(ARM_QEMU) -M mps2-an386 -nographic -monitor none -serial none \
               -semihosting-config enable=on,target=native -icount shift=$(ARM_ICOUNT) \
               -kernel $(ARM_MPS2_ELF)

# test scripts find the build dir through this (absolute: tests run from anywhere)
export SATMD_BUILD := $(abspath $(BUILD))

.PHONY: firmware-arm test-target golden-host
firmware-arm: bootstrap $(ARM_ELFS) $(ARM_TELFS) $(ARM_MPS2_ELF)
	@for b in $(ARM_BOARDS); do echo "board $$b: $(ARM_DIR)/satmd-$$b.elf (.hex .bin .map)"; done
	@echo "golden-vector image (qemu -M mps2-an386): $(ARM_MPS2_ELF)"
	@echo "replay image (qemu -M mps2-an386, CAN frames by semihosting): $(ARM_TELFS)"
	@$(ARM_SIZE) -B $(ARM_ELFS) $(ARM_TELFS) $(ARM_MPS2_ELF) | tee $(ARM_DIR)/size.txt
	@timeout 60 $(ARM_QEMU_CMD) </dev/null >$(ARM_DIR)/golden-target.txt; \
	  echo "golden image under QEMU: exit status $$? ($(ARM_DIR)/golden-target.txt)"
	@set -e; $(foreach b,$(ARM_BOARDS),$(PY) $(ARM_BUDGET) --board $(b) --build $(ARM_DIR) \
	  --obj $(ARM_OBJ)/firmware/core --obj $(ARM_OBJ)/firmware/app --obj $(ARM_OBJ)/firmware/wire --obj $(ARM_DIR)/$(b)/obj --elf $(call board_elf,$(b)) \
	  --isrs $(call board_isrs,$(b)) --core-mhz $(call board_mhz,$(b)) --golden $(ARM_DIR)/golden-target.txt \
	  --limits firmware/port/cortexm/budgets.txt --json $(ARM_DIR)/budget-$(b).json;)

# host build of the same golden vectors (CMake target in tests/target)
# (and what the replay test runs on the host: the frames, satmd-ctrl)
golden-host: $(BUILD)/build.ninja
	@cmake --build $(BUILD) --target satmd-golden-host satmd-hil-frames satmd-ctrl >/dev/null

test-target: firmware-arm golden-host
	$(PY) -m pytest -q -p no:cacheprovider tests/python/test_target.py tests/python/test_target_store.py

TEST_TARGETS += test-target

$(ARM_WIRE_DB): msgs/satmd.dbc tools/satmd_tools/bus/gen_wire.py tools/satmd_tools/bus/can_wire.py
	python3 tools/satmd_tools/bus/gen_wire.py msgs/satmd.dbc $@

# the core and the wire with the core's flags; ports and the golden vectors with the port's
# (every object after the generated header: the first build has no .d files yet)
$(ARM_OBJ)/%.o: %.c | $(ARM_WIRE_DB)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(if $(filter firmware/core/% firmware/app/% firmware/wire/%,$<),$(ARM_CORE_FLAGS),$(ARM_PORT_FLAGS)) -c $< -o $@

$(ARM_CORE_LIB): $(ARM_CORE_OBJ)
	@rm -f $@
	$(ARM_AR) rcs $@ $^

# per board: its objects with its defines, its image
define ARM_BOARD_RULES
$(ARM_DIR)/$(1)/obj/%.o: %.c | $(ARM_WIRE_DB)
	@mkdir -p $$(dir $$@)
	$(ARM_CC) $(ARM_PORT_FLAGS) $(call board_defs,$(1)) -I$(call board_dir,$(1)) -c $$< -o $$@

$(call board_elf,$(1)): $(call board_obj,$(1)) $(ARM_CORE_LIB) $(call board_ld,$(1)) \
                        firmware/port/cortexm/sections.ld
	$(ARM_CC) $(ARM_LDFLAGS) -T $(call board_ld,$(1)) -Wl,-Map=$$(@:.elf=.map) \
	  $(call board_obj,$(1)) $(ARM_CORE_LIB) -o $$@
	arm-none-eabi-objcopy -O ihex $$@ $$(@:.elf=.hex)
	arm-none-eabi-objcopy -O binary --gap-fill 0xFF $$@ $$(@:.elf=.bin)

-include $(patsubst %.o,%.d,$(call board_obj,$(1)))
endef
$(foreach b,$(ARM_BOARDS) $(ARM_TBOARDS),$(eval $(call ARM_BOARD_RULES,$(b))))

$(ARM_MPS2_ELF): $(ARM_MPS2_OBJ) $(ARM_CORE_LIB) $(ARM_MPS2_LD) firmware/port/cortexm/sections.ld
	$(ARM_CC) $(ARM_LDFLAGS) -T $(ARM_MPS2_LD) -Wl,-Map=$(@:.elf=.map) \
	  $(ARM_MPS2_OBJ) $(ARM_CORE_LIB) -o $@

-include $(ARM_CORE_OBJ:.o=.d) $(ARM_MPS2_OBJ:.o=.d)

# Static analysis of the core (cppcheck + MISRA C:2012 addon, clang-tidy); not
# part of make test: it reports counts against firmware/MISRA.md.
.PHONY: lint-core
lint-core:
	@python3 firmware/tools/lint_core.py
