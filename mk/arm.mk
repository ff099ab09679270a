# Cortex-M4F: the STM32F407 firmware image and the golden-vector image for
# qemu-system-arm -M mps2-an386.
#
#   make firmware-arm   ELF (+ .hex/.bin) + map + size report in $(BUILD)/arm/, budgets printed
#   make test-target    golden vectors on host and under QEMU, bit-identical; budgets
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
ARM_INC        := -Ifirmware/core/include -Ifirmware/wire/include -DCTL_PARAM_QUEUE_LEN=4u
ARM_CORE_FLAGS := $(ARM_COMMON) -Wpedantic -Wconversion $(ARM_INC)
ARM_PORT_FLAGS := $(ARM_COMMON) $(ARM_INC) -Ifirmware/port/cortexm
ARM_LDFLAGS := $(ARM_ARCH) -nostartfiles --specs=nano.specs -Wl,--gc-sections \
               -Lfirmware/port/cortexm -Wl,--no-warn-rwx-segments

# the core library holds the controller and the CAN wire (codec, node)
ARM_CORE_SRC := $(sort $(wildcard firmware/core/src/*.c)) $(sort $(wildcard firmware/wire/src/*.c))
ARM_CORE_OBJ := $(patsubst %.c,$(ARM_OBJ)/%.o,$(ARM_CORE_SRC))
ARM_CORE_LIB := $(ARM_DIR)/libsatmd_core.a

ARM_STM32_SRC := firmware/port/cortexm/startup.c \
                 $(sort $(wildcard firmware/port/cortexm/stm32f4/*.c))
ARM_STM32_OBJ := $(patsubst %.c,$(ARM_OBJ)/%.o,$(ARM_STM32_SRC))
ARM_STM32_ELF := $(ARM_DIR)/satmd-stm32f407.elf
ARM_STM32_LD  := firmware/port/cortexm/stm32f4/stm32f407.ld

ARM_MPS2_SRC := firmware/port/cortexm/startup.c firmware/port/cortexm/semihost.c \
                firmware/port/cortexm/mps2/board_mps2.c \
                $(filter-out tests/target/golden_host.c,$(wildcard tests/target/golden*.c))
ARM_MPS2_OBJ := $(patsubst %.c,$(ARM_OBJ)/%.o,$(ARM_MPS2_SRC))
ARM_MPS2_ELF := $(ARM_DIR)/satmd-golden-mps2.elf
ARM_MPS2_LD  := firmware/port/cortexm/mps2/mps2_an386.ld

ARM_BUDGET := firmware/port/cortexm/tools/arm_budget.py
ARM_QEMU_CMD = $(ARM_QEMU) -M mps2-an386 -nographic -monitor none -serial none \
               -semihosting-config enable=on,target=native -icount shift=$(ARM_ICOUNT) \
               -kernel $(ARM_MPS2_ELF)

# test scripts find the build dir through this (absolute: tests run from anywhere)
export SATMD_BUILD := $(abspath $(BUILD))

.PHONY: firmware-arm test-target golden-host
firmware-arm: bootstrap $(ARM_STM32_ELF) $(ARM_MPS2_ELF)
	@echo "STM32F407 image: $(ARM_STM32_ELF) (.hex .bin), map $(ARM_STM32_ELF:.elf=.map)"
	@echo "golden-vector image (qemu -M mps2-an386): $(ARM_MPS2_ELF)"
	@$(ARM_SIZE) -B $(ARM_STM32_ELF) $(ARM_MPS2_ELF) | tee $(ARM_DIR)/size.txt
	@timeout 60 $(ARM_QEMU_CMD) </dev/null >$(ARM_DIR)/golden-target.txt; \
	  echo "golden image under QEMU: exit status $$? ($(ARM_DIR)/golden-target.txt)"
	@$(PY) $(ARM_BUDGET) --build $(ARM_DIR) --elf $(ARM_STM32_ELF) \
	  --golden $(ARM_DIR)/golden-target.txt --limits firmware/port/cortexm/budgets.txt \
	  --json $(ARM_DIR)/budget.json

# host build of the same golden vectors (CMake target in tests/target)
golden-host: $(BUILD)/build.ninja
	@cmake --build $(BUILD) --target satmd-golden-host >/dev/null

test-target: firmware-arm golden-host
	$(PY) -m pytest -q -p no:cacheprovider tests/python/test_target.py

TEST_TARGETS += test-target

# the core and the wire with the core's flags; ports and the golden vectors with the port's
$(ARM_OBJ)/%.o: %.c
	@mkdir -p $(dir $@)
	$(ARM_CC) $(if $(filter firmware/core/% firmware/wire/%,$<),$(ARM_CORE_FLAGS),$(ARM_PORT_FLAGS)) -c $< -o $@

$(ARM_CORE_LIB): $(ARM_CORE_OBJ)
	@rm -f $@
	$(ARM_AR) rcs $@ $^

$(ARM_STM32_ELF): $(ARM_STM32_OBJ) $(ARM_CORE_LIB) $(ARM_STM32_LD) firmware/port/cortexm/sections.ld
	$(ARM_CC) $(ARM_LDFLAGS) -T $(ARM_STM32_LD) -Wl,-Map=$(@:.elf=.map) \
	  $(ARM_STM32_OBJ) $(ARM_CORE_LIB) -o $@
	arm-none-eabi-objcopy -O ihex $@ $(@:.elf=.hex)
	arm-none-eabi-objcopy -O binary $@ $(@:.elf=.bin)

$(ARM_MPS2_ELF): $(ARM_MPS2_OBJ) $(ARM_CORE_LIB) $(ARM_MPS2_LD) firmware/port/cortexm/sections.ld
	$(ARM_CC) $(ARM_LDFLAGS) -T $(ARM_MPS2_LD) -Wl,-Map=$(@:.elf=.map) \
	  $(ARM_MPS2_OBJ) $(ARM_CORE_LIB) -o $@

-include $(ARM_CORE_OBJ:.o=.d) $(ARM_STM32_OBJ:.o=.d) $(ARM_MPS2_OBJ:.o=.d)

# Static analysis of the core (cppcheck + MISRA C:2012 addon, clang-tidy); not
# part of make test: it reports counts against firmware/MISRA.md.
.PHONY: lint-core
lint-core:
	@python3 firmware/tools/lint_core.py
