# quadmpc firmware checks: Cortex-M4F cross build, symbol/size/stack reports, and the
# software-in-the-loop (SIL) replay under QEMU compared bit-for-bit with a host build.
#
#   make -C firmware_sim/arm firmware   # ARM libqmpc.a (-Werror), nm/size/stack reports,
#                                       # replay ELF, example controller, CMake build
#   make -C firmware_sim/arm sil        # record inputs, run the replay under QEMU and on the
#                                       # host, compare bit-exactly (and with the Python binding)
#   make -C firmware_sim/arm icount     # instructions per axis solve (QEMU execution trace)
#
# Everything is written under $(BUILD). Tools: arm-none-eabi-gcc + newlib (libnewlib-arm-none-eabi),
# qemu-system-arm, gcc, cmake (firmware-cmake only), $(PYTHON) with quadmpc importable.
# The library itself is built through generated/qmpc.mk, exactly as a firmware project would:
# this Makefile re-invokes itself once per toolchain (TARGET=arm, TARGET=host).
# Docs: docs/firmware.md.

HERE := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
REPO := $(abspath $(HERE)/../..)
GENERATED ?= $(REPO)/generated
BUILD ?= $(REPO)/build/firmware
PYTHON ?= python3
QEMU ?= qemu-system-arm
CROSS ?= arm-none-eabi-
HOST_CC ?= gcc
CMAKE ?= cmake

# The flags under test (docs/firmware.md).
ARM_ARCH := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
OPT_FLAGS := -O2 -ffp-contract=off
WARN_FLAGS := -std=c99 -Wall -Wextra -Werror
SECTION_FLAGS := -ffunction-sections -fdata-sections

QEMU_FLAGS := -M mps2-an386 -nographic -monitor none -serial none \
              -semihosting-config enable=on,target=native
FWTOOL := $(PYTHON) $(HERE)/fwtool.py
RECORDER := $(PYTHON) $(REPO)/firmware_sim/host/record_inputs.py

ARM_DIR ?= $(BUILD)/arm
HOST_DIR := $(BUILD)/host
SIL_DIR := $(BUILD)/sil

ifeq ($(TARGET),)
# ------------------------------------------------------------------------------------------
# Orchestration (no TARGET given)
# ------------------------------------------------------------------------------------------
.PHONY: firmware firmware-lib firmware-reports firmware-cmake firmware-f64 cmake-demo sil sil-run icount host clean

firmware: firmware-reports firmware-cmake

firmware-lib:
	$(MAKE) -f $(HERE)/Makefile TARGET=arm lib elf example footprint

firmware-reports: firmware-lib
	$(FWTOOL) symbols --nm $(CROSS)nm $(ARM_DIR)/qmpc/libqmpc.a
	$(FWTOOL) size --size $(CROSS)size $(ARM_DIR)/qmpc/libqmpc.a \
	    --footprint $(ARM_DIR)/footprint.elf --baseline $(ARM_DIR)/footprint_baseline.elf
	$(FWTOOL) stack --objdump $(CROSS)objdump --entry qmpc_f32_axis_solve \
	    --also qmpc_f32_guidance_update --also qmpc_f32_flight_step \
	    --elf $(ARM_DIR)/whole_lib.elf $(ARM_DIR)/qmpc/*.ci

# The CMake fragment, cross-compiled through add_subdirectory(generated) (cmake_example/).
firmware-cmake:
	$(CMAKE) -S $(HERE)/cmake_example -B $(BUILD)/cmake -DQMPC_GENERATED_DIR=$(GENERATED) \
	    -DCMAKE_TOOLCHAIN_FILE=$(HERE)/arm-none-eabi.cmake
	$(CMAKE) --build $(BUILD)/cmake

# The float64 instance on the Cortex-M4F: compiles -Werror clean, but every double operation
# is a software call (__aeabi_dadd, ...). Shown for information; `symbols` is expected to fail.
firmware-f64:
	$(MAKE) -f $(HERE)/Makefile TARGET=arm ARM_DIR=$(BUILD)/arm-f64 QMPC_PRECISIONS=f64 lib
	$(FWTOOL) size --size $(CROSS)size $(BUILD)/arm-f64/qmpc/libqmpc.a
	-$(FWTOOL) symbols --nm $(CROSS)nm $(BUILD)/arm-f64/qmpc/libqmpc.a

# Run the CMake-built demo image (one ctrl_update) under QEMU.
cmake-demo: firmware-cmake
	timeout 60 $(QEMU) $(QEMU_FLAGS) -kernel $(BUILD)/cmake/controller_demo.elf

host:
	$(MAKE) -f $(HERE)/Makefile TARGET=host replay

$(SIL_DIR)/inputs.txt $(SIL_DIR)/expected_python.txt: FORCE
	@mkdir -p $(SIL_DIR)
	$(RECORDER) -o $(SIL_DIR)/inputs.txt --expected $(SIL_DIR)/expected_python.txt

sil-run: firmware-lib host $(SIL_DIR)/inputs.txt
	cd $(SIL_DIR) && rm -f outputs_qemu.txt outputs_host.txt report_qemu.txt && \
	    timeout 120 $(QEMU) $(QEMU_FLAGS),arg=replay.elf,arg=inputs.txt,arg=outputs_qemu.txt,arg=report_qemu.txt \
	        -kernel $(ARM_DIR)/replay.elf
	cd $(SIL_DIR) && $(HOST_DIR)/replay inputs.txt outputs_host.txt

sil: sil-run
	$(FWTOOL) compare $(SIL_DIR)/outputs_qemu.txt $(SIL_DIR)/outputs_host.txt \
	    --label-a qemu-cortex-m4f --label-b host-x86-64
	$(FWTOOL) compare $(SIL_DIR)/outputs_qemu.txt $(SIL_DIR)/expected_python.txt \
	    --label-a qemu-cortex-m4f --label-b python-binding
	$(FWTOOL) report $(SIL_DIR)/report_qemu.txt

icount: sil-run
	$(FWTOOL) icount --qemu $(QEMU) --elf $(ARM_DIR)/replay.elf --nm $(CROSS)nm \
	    --objdump $(CROSS)objdump --cwd $(SIL_DIR) --inputs inputs.txt \
	    --report $(SIL_DIR)/report_qemu.txt --json $(SIL_DIR)/icount.json

clean:
	rm -rf $(BUILD)

FORCE:

else ifeq ($(TARGET),arm)
# ------------------------------------------------------------------------------------------
# Cortex-M4F: libqmpc.a through generated/qmpc.mk, the replay ELF, the example, footprint
# ------------------------------------------------------------------------------------------
CC := $(CROSS)gcc
AR := $(CROSS)ar
CFLAGS := $(ARM_ARCH) $(OPT_FLAGS) $(WARN_FLAGS) $(SECTION_FLAGS) -fstack-usage -fcallgraph-info=su
QMPC_BUILD_DIR := $(ARM_DIR)/qmpc
include $(GENERATED)/qmpc.mk

LDFLAGS := $(ARM_ARCH) -nostartfiles -T $(HERE)/mps2_an386.ld -Wl,--gc-sections
LDLIBS := -Wl,--start-group -lc -lm -lrdimon -lgcc -Wl,--end-group
APP_CFLAGS := $(ARM_ARCH) $(OPT_FLAGS) $(WARN_FLAGS) $(SECTION_FLAGS) $(QMPC_INCLUDES) -I$(HERE)

.PHONY: lib elf example footprint
lib: $(QMPC_LIB)
elf: $(ARM_DIR)/replay.elf
example: $(ARM_DIR)/example_controller.o
footprint: $(ARM_DIR)/footprint.elf $(ARM_DIR)/footprint_baseline.elf $(ARM_DIR)/whole_lib.elf

$(ARM_DIR)/%.o: $(HERE)/%.c $(QMPC_HEADERS) $(wildcard $(HERE)/*.h)
	@mkdir -p $(@D)
	$(CC) $(APP_CFLAGS) -c $< -o $@

$(ARM_DIR)/%.o: $(HERE)/%.S
	@mkdir -p $(@D)
	$(CC) $(ARM_ARCH) -c $< -o $@

$(ARM_DIR)/replay.elf: $(ARM_DIR)/startup.o $(ARM_DIR)/stack_probe.o $(ARM_DIR)/replay.o \
                       $(QMPC_LIB) $(HERE)/mps2_an386.ld
	$(CC) $(LDFLAGS) -Wl,-Map=$(ARM_DIR)/replay.map -o $@ $(filter %.o %.a,$^) $(LDLIBS)

# Flash/RAM cost of qmpc_f32_axis_solve in an image: footprint.elf minus footprint_baseline.elf.
$(ARM_DIR)/footprint_baseline.o: $(HERE)/footprint.c $(QMPC_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(APP_CFLAGS) -DFOOTPRINT_BASELINE -c $< -o $@

FOOTPRINT_LINK = $(CC) $(LDFLAGS) -nostdlib -o $@ $< $(QMPC_LIB) -lm -lc -lgcc
$(ARM_DIR)/footprint.elf: $(ARM_DIR)/footprint.o $(QMPC_LIB) $(HERE)/mps2_an386.ld
	$(FOOTPRINT_LINK)
$(ARM_DIR)/footprint_baseline.elf: $(ARM_DIR)/footprint_baseline.o $(QMPC_LIB) $(HERE)/mps2_an386.ld
	$(FOOTPRINT_LINK)

# Every library function kept (no --gc-sections): the stack analysis reads the libm/libc
# functions any qmpc entry point may call (memset, sqrtf, sinf, ...) from this image.
$(ARM_DIR)/whole_lib.elf: $(ARM_DIR)/footprint_baseline.o $(QMPC_LIB) $(HERE)/mps2_an386.ld
	$(CC) $(ARM_ARCH) -nostartfiles -nostdlib -T $(HERE)/mps2_an386.ld -o $@ $< \
	    -Wl,--whole-archive $(QMPC_LIB) -Wl,--no-whole-archive -lm -lc -lgcc

else ifeq ($(TARGET),host)
# ------------------------------------------------------------------------------------------
# Host (x86-64) build of the same replay program and library, same -O2 -ffp-contract=off
# ------------------------------------------------------------------------------------------
CC := $(HOST_CC)
AR := ar
CFLAGS := $(OPT_FLAGS) $(WARN_FLAGS)
QMPC_BUILD_DIR := $(HOST_DIR)/qmpc
include $(GENERATED)/qmpc.mk

.PHONY: replay
replay: $(HOST_DIR)/replay

$(HOST_DIR)/%.o: $(HERE)/%.c $(QMPC_HEADERS) $(wildcard $(HERE)/*.h)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(QMPC_INCLUDES) -I$(HERE) -c $< -o $@

$(HOST_DIR)/platform_host.o: $(REPO)/firmware_sim/host/platform_host.c $(HERE)/replay_platform.h
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -I$(HERE) -c $< -o $@

$(HOST_DIR)/replay: $(HOST_DIR)/replay.o $(HOST_DIR)/platform_host.o $(QMPC_LIB)
	$(CC) -o $@ $^ -lm

else
$(error TARGET must be empty, arm or host)
endif
