# quadmpc firmware checks: Cortex-M4F cross build, symbol/size/stack reports, and the
# software-in-the-loop (SIL) replay under QEMU compared bit-for-bit with a host build.
#
#   make -C firmware firmware   # ARM libqmpc.a (-Werror), nm/size/stack reports,
#                                       # replay ELF, example controller, CMake build
#   make -C firmware sil        # record inputs (axis solves and flight steps), run the
#                                       # replay under QEMU and on the host, compare bit-exactly
#                                       # (and with the Python binding)
#   make -C firmware icount     # instructions per axis solve and per flight step
#                                       # (QEMU execution trace); icount-axis / icount-flight
#   make -C firmware icount-guidance  # instructions per guidance update on a prepared
#                                       # polyline: an ordinary and the worst (dense) case
#   make -C firmware loop       # host firmware loop (C only) flying the simulated
#                                       # quadrotor over pipes, compared with the Python loop
#   make -C firmware figures    # all of the above measured, one markdown file:
#                                       # $(BUILD)/figures.md (quoted by docs/firmware.md)
#
# Everything is written under $(BUILD). Tools: arm-none-eabi-gcc + newlib (libnewlib-arm-none-eabi),
# qemu-system-arm, gcc, cmake (firmware-cmake only), $(PYTHON) with quadmpc importable.
# The library itself is built through generated/qmpc.mk, exactly as a firmware project would:
# this Makefile re-invokes itself once per toolchain (TARGET=arm, TARGET=host).
# Docs: docs/firmware.md.

HERE := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
REPO := $(abspath $(HERE)/..)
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
FWTOOL := $(PYTHON) -m quadmpc_tools.firmware.fwtool
RECORDER := $(PYTHON) -m quadmpc_tools.firmware.sil_record
DRIVER := $(PYTHON) -m quadmpc_tools.firmware.host_loop
# `make loop` arguments for the host-loop driver (--help lists them), e.g. LOOP_ARGS="--path sine"
LOOP_ARGS ?= --path circle --duration 24

ARM_DIR ?= $(BUILD)/arm
HOST_DIR := $(BUILD)/host
SIL_DIR := $(BUILD)/sil

ifeq ($(TARGET),)
# ------------------------------------------------------------------------------------------
# Orchestration (no TARGET given)
# ------------------------------------------------------------------------------------------
.PHONY: firmware firmware-lib firmware-reports firmware-cmake firmware-f64 cmake-demo sil sil-run \
        sil-axis sil-flight icount icount-axis icount-flight icount-guidance host loop \
        loop-build figures clean

firmware: firmware-reports firmware-cmake

firmware-lib:
	$(MAKE) -f $(HERE)/Makefile TARGET=arm lib elf example footprint

firmware-reports: firmware-lib
	$(FWTOOL) symbols --nm $(CROSS)nm $(ARM_DIR)/qmpc/libqmpc.a
	$(FWTOOL) size --size $(CROSS)size $(ARM_DIR)/qmpc/libqmpc.a \
	    --footprint $(ARM_DIR)/footprint.elf --baseline $(ARM_DIR)/footprint_baseline.elf \
	    --linked qmpc_smooth_f32_flight_step $(ARM_DIR)/footprint_flight.elf \
	        $(ARM_DIR)/footprint_flight_baseline.elf
	$(FWTOOL) stack --objdump $(CROSS)objdump --entry qmpc_report_f32_axis_solve \
	    --also qmpc_f32_guidance_update --also qmpc_report_f32_flight_step \
	    --also qmpc_smooth_f32_axis_solve --also qmpc_smooth_f32_flight_step \
	    --elf $(ARM_DIR)/whole_lib.elf $(ARM_DIR)/qmpc/*.ci

# The CMake fragment, cross-compiled through add_subdirectory(generated) (examples/cmake_example/).
firmware-cmake:
	$(CMAKE) -S $(HERE)/examples/cmake_example -B $(BUILD)/cmake -DQMPC_GENERATED_DIR=$(GENERATED) \
	    -DCMAKE_TOOLCHAIN_FILE=$(HERE)/arm/arm-none-eabi.cmake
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
	$(MAKE) -f $(HERE)/Makefile TARGET=host replay sil-libm

# Axis records: float32 AxisMPC closed loops on the triple integrator.
$(SIL_DIR)/inputs.txt $(SIL_DIR)/expected_python.txt: FORCE
	@mkdir -p $(SIL_DIR)
	$(RECORDER) -o $(SIL_DIR)/inputs.txt --expected $(SIL_DIR)/expected_python.txt

# Flight records: quadmpc.Controller (smooth, float32) flying the simulated quadrotor. Twice: with the
# platform libm (glibc; what the binding normally uses) and with the SIL libm preloaded
# (sil_libm.c: the same sinf/cosf/atan2f as the *_sil_libm builds), docs/firmware.md section 4.
$(SIL_DIR)/flight_inputs.txt $(SIL_DIR)/flight_expected_python.txt: FORCE
	@mkdir -p $(SIL_DIR)
	$(RECORDER) --flight -o $(SIL_DIR)/flight_inputs.txt \
	    --expected $(SIL_DIR)/flight_expected_python.txt

$(SIL_DIR)/flight_inputs_sil_libm.txt $(SIL_DIR)/flight_expected_python_sil_libm.txt: FORCE host
	@mkdir -p $(SIL_DIR)
	LD_PRELOAD=$(HOST_DIR)/libsil_libm.so $(RECORDER) --flight \
	    -o $(SIL_DIR)/flight_inputs_sil_libm.txt \
	    --expected $(SIL_DIR)/flight_expected_python_sil_libm.txt

QEMU_REPLAY = timeout 120 $(QEMU) $(QEMU_FLAGS),arg=replay.elf,arg=$(1),arg=$(2),arg=$(3) -kernel $(4)

sil-axis: firmware-lib host $(SIL_DIR)/inputs.txt
	cd $(SIL_DIR) && rm -f outputs_qemu.txt outputs_host.txt report_qemu.txt && \
	    $(call QEMU_REPLAY,inputs.txt,outputs_qemu.txt,report_qemu.txt,$(ARM_DIR)/replay.elf)
	cd $(SIL_DIR) && $(HOST_DIR)/replay inputs.txt outputs_host.txt

sil-flight: firmware-lib host $(SIL_DIR)/flight_inputs.txt $(SIL_DIR)/flight_inputs_sil_libm.txt
	cd $(SIL_DIR) && rm -f flight_outputs_*.txt flight_report_*.txt && \
	    $(call QEMU_REPLAY,flight_inputs.txt,flight_outputs_qemu.txt,flight_report_qemu.txt,$(ARM_DIR)/replay.elf) && \
	    $(call QEMU_REPLAY,flight_inputs_sil_libm.txt,flight_outputs_qemu_sil_libm.txt,flight_report_qemu_sil_libm.txt,$(ARM_DIR)/replay_sil_libm.elf)
	cd $(SIL_DIR) && $(HOST_DIR)/replay flight_inputs.txt flight_outputs_host.txt && \
	    $(HOST_DIR)/replay_sil_libm flight_inputs_sil_libm.txt flight_outputs_host_sil_libm.txt

sil-run: sil-axis sil-flight

sil: sil-run
	$(FWTOOL) compare $(SIL_DIR)/outputs_qemu.txt $(SIL_DIR)/outputs_host.txt \
	    --label-a qemu-cortex-m4f --label-b host-x86-64
	$(FWTOOL) compare $(SIL_DIR)/outputs_qemu.txt $(SIL_DIR)/expected_python.txt \
	    --label-a qemu-cortex-m4f --label-b python-binding
	$(FWTOOL) report $(SIL_DIR)/report_qemu.txt
	@echo "flight step, common SIL libm (sil_libm.c) on all three:"
	$(FWTOOL) compare $(SIL_DIR)/flight_outputs_qemu_sil_libm.txt \
	    $(SIL_DIR)/flight_outputs_host_sil_libm.txt \
	    --label-a qemu-cortex-m4f+sil-libm --label-b host-x86-64+sil-libm
	$(FWTOOL) compare $(SIL_DIR)/flight_outputs_qemu_sil_libm.txt \
	    $(SIL_DIR)/flight_expected_python_sil_libm.txt \
	    --label-a qemu-cortex-m4f+sil-libm --label-b python-binding+sil-libm
	@echo "flight step, each platform's own libm:"
	$(FWTOOL) compare $(SIL_DIR)/flight_outputs_host.txt $(SIL_DIR)/flight_expected_python.txt \
	    --label-a host-x86-64+glibc --label-b python-binding+glibc
	$(FWTOOL) compare $(SIL_DIR)/flight_outputs_qemu.txt $(SIL_DIR)/flight_outputs_host.txt \
	    --label-a qemu-cortex-m4f+newlib --label-b host-x86-64+glibc --informational --show 0
	$(FWTOOL) report $(SIL_DIR)/flight_report_qemu.txt

icount: icount-axis icount-flight

icount-axis: sil-axis
	$(FWTOOL) icount --qemu $(QEMU) --elf $(ARM_DIR)/replay.elf --nm $(CROSS)nm \
	    --objdump $(CROSS)objdump --cwd $(SIL_DIR) --inputs inputs.txt \
	    --report $(SIL_DIR)/report_qemu.txt --json $(SIL_DIR)/icount.json

# The production image (newlib's libm), all flight records (a few minutes).
icount-flight: sil-flight
	$(FWTOOL) icount --qemu $(QEMU) --elf $(ARM_DIR)/replay.elf --nm $(CROSS)nm \
	    --objdump $(CROSS)objdump --cwd $(SIL_DIR) --inputs flight_inputs.txt \
	    --entry qmpc_smooth_f32_flight_step --timeout 1200 \
	    --report $(SIL_DIR)/flight_report_qemu.txt --json $(SIL_DIR)/icount_flight.json

# Bounded polylines on the target (docs/guidance.md): instructions per qmpc_f32_guidance_update
# on a prepared zig-zag, 1 cm spacing (an ordinary window) and 0.5 mm (the window bound reached
# in every search: the worst case of the default build). PARAMS: COUNT SPACING WIGGLE L UPDATES.
# GUIDANCE_POINTS: the polyline's length (the target's RAM holds 40,000); the window bound, not
# the length, decides an update's cost, so any length past the window's reach (~2,500 points
# on the dense path) measures the same worst case.
GUIDANCE_POINTS ?= 40000
icount-guidance: firmware-lib
	$(MAKE) -f $(HERE)/Makefile TARGET=arm $(ARM_DIR)/guidance_window.elf
	@mkdir -p $(SIL_DIR)
	@set -e; for c in ordinary dense; do \
	    case $$c in ordinary) p="$(GUIDANCE_POINTS) 0.01 0.004 0.25 20";; dense) p="$(GUIDANCE_POINTS) 0.0005 0.0002 0.25 20";; esac; \
	    echo "$$p" > $(SIL_DIR)/guidance_$$c.txt; \
	    echo "guidance update, $$c ($$p):"; \
	    $(FWTOOL) icount --qemu $(QEMU) --elf $(ARM_DIR)/guidance_window.elf --nm $(CROSS)nm \
	        --objdump $(CROSS)objdump --cwd $(SIL_DIR) --inputs guidance_$$c.txt \
	        --entry qmpc_f32_guidance_update --timeout 600 \
	        --json $(SIL_DIR)/icount_guidance_$$c.json; \
	    cat $(SIL_DIR)/icount_outputs.txt; \
	done

# Every measured figure docs/firmware.md quotes, in $(BUILD)/figures.md (and
# figures.json): fwtool figures over what firmware, sil, icount and firmware-f64 leave in
# $(BUILD), plus two flag variants of the replay run on the same SIL inputs (the library with
# -ffp-contract=fast, as GNU C modes default to; and with -fno-math-errno) and fwtool's own
# probes (struct sizes, the guidance's linked cost, newlib vs glibc sinf/cosf/atan2f).
figures: firmware sil icount firmware-f64
	$(MAKE) -f $(HERE)/Makefile TARGET=arm ARM_DIR=$(BUILD)/arm-fp-contract \
	    QMPC_CFLAGS="-O2 -ffp-contract=fast" lib elf
	$(MAKE) -f $(HERE)/Makefile TARGET=arm ARM_DIR=$(BUILD)/arm-no-math-errno \
	    QMPC_CFLAGS="-O2 -ffp-contract=off -fno-math-errno" lib elf footprint
	cd $(SIL_DIR) && \
	    $(call QEMU_REPLAY,inputs.txt,outputs_qemu_fp_contract.txt,report_qemu_fp_contract.txt,$(BUILD)/arm-fp-contract/replay.elf) && \
	    $(call QEMU_REPLAY,flight_inputs.txt,flight_outputs_qemu_fp_contract.txt,flight_report_qemu_fp_contract.txt,$(BUILD)/arm-fp-contract/replay.elf) && \
	    $(call QEMU_REPLAY,inputs.txt,outputs_qemu_no_math_errno.txt,report_qemu_no_math_errno.txt,$(BUILD)/arm-no-math-errno/replay.elf) && \
	    $(call QEMU_REPLAY,flight_inputs.txt,flight_outputs_qemu_no_math_errno.txt,flight_report_qemu_no_math_errno.txt,$(BUILD)/arm-no-math-errno/replay.elf)
	$(FWTOOL) figures --build $(BUILD) --out $(BUILD)/figures.md --generated $(GENERATED) \
	    --firmware-dir $(HERE) --cross $(CROSS) --host-cc $(HOST_CC) --qemu $(QEMU) --probe

# Host firmware loop: host/firmware_loop.c (C only: the flight step at 1/dt) flying
# firmware_sim.quadrotor over pipes through firmware_sim.closed_loop.fly (host_loop.py),
# compared with the Python Controller on the same path and seeds.
loop-build:
	$(MAKE) -f $(HERE)/Makefile TARGET=host firmware-loop

loop: loop-build
	$(DRIVER) --loop $(HOST_DIR)/firmware_loop --compare $(LOOP_ARGS)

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

LD_SCRIPT := $(HERE)/arm/mps2_an386.ld
LDFLAGS := $(ARM_ARCH) -nostartfiles -T $(LD_SCRIPT) -Wl,--gc-sections
LDLIBS := -Wl,--start-group -lc -lm -lrdimon -lgcc -Wl,--end-group
APP_CFLAGS := $(ARM_ARCH) $(OPT_FLAGS) $(WARN_FLAGS) $(SECTION_FLAGS) $(QMPC_INCLUDES) \
    -I$(HERE)/sil -I$(HERE)/examples
APP_HEADERS := $(QMPC_HEADERS) $(wildcard $(HERE)/sil/*.h $(HERE)/examples/*.h)
vpath %.c $(HERE)/arm $(HERE)/sil $(HERE)/examples
vpath %.S $(HERE)/arm

.PHONY: lib elf example footprint
lib: $(QMPC_LIB)
elf: $(ARM_DIR)/replay.elf $(ARM_DIR)/replay_sil_libm.elf
example: $(ARM_DIR)/example_controller.o
footprint: $(ARM_DIR)/footprint.elf $(ARM_DIR)/footprint_baseline.elf $(ARM_DIR)/whole_lib.elf \
           $(ARM_DIR)/footprint_flight.elf $(ARM_DIR)/footprint_flight_baseline.elf

$(ARM_DIR)/%.o: %.c $(APP_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(APP_CFLAGS) -c $< -o $@

$(ARM_DIR)/%.o: %.S
	@mkdir -p $(@D)
	$(CC) $(ARM_ARCH) -c $< -o $@

$(ARM_DIR)/replay.elf: $(ARM_DIR)/startup.o $(ARM_DIR)/stack_probe.o $(ARM_DIR)/replay.o \
                       $(QMPC_LIB) $(LD_SCRIPT)
	$(CC) $(LDFLAGS) -Wl,-Map=$(ARM_DIR)/replay.map -o $@ $(filter %.o %.a,$^) $(LDLIBS)

$(ARM_DIR)/guidance_window.elf: $(ARM_DIR)/startup.o $(ARM_DIR)/stack_probe.o \
                                $(ARM_DIR)/guidance_window.o $(QMPC_LIB) $(LD_SCRIPT)
	$(CC) $(LDFLAGS) -o $@ $(filter %.o %.a,$^) $(LDLIBS)

# The same replay with the SIL libm (sil_libm.c) instead of newlib's sinf/cosf/atan2f.
$(ARM_DIR)/sil_libm.o: sil_libm.c
	@mkdir -p $(@D)
	$(CC) $(APP_CFLAGS) -fno-builtin -c $< -o $@

$(ARM_DIR)/replay_sil_libm.elf: $(ARM_DIR)/startup.o $(ARM_DIR)/stack_probe.o \
                                $(ARM_DIR)/replay.o $(ARM_DIR)/sil_libm.o $(QMPC_LIB) $(LD_SCRIPT)
	$(CC) $(LDFLAGS) -o $@ $(filter %.o %.a,$^) $(LDLIBS)

# Flash/RAM cost of the report-cost float32 axis solve in an image: footprint.elf minus
# footprint_baseline.elf.
$(ARM_DIR)/footprint_baseline.o: footprint.c $(APP_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(APP_CFLAGS) -DFOOTPRINT_BASELINE -c $< -o $@

FOOTPRINT_LINK = $(CC) $(LDFLAGS) -nostdlib -o $@ $< $(QMPC_LIB) -lm -lc -lgcc
$(ARM_DIR)/footprint.elf: $(ARM_DIR)/footprint.o $(QMPC_LIB) $(LD_SCRIPT)
	$(FOOTPRINT_LINK)
$(ARM_DIR)/footprint_baseline.elf: $(ARM_DIR)/footprint_baseline.o $(QMPC_LIB) $(LD_SCRIPT)
	$(FOOTPRINT_LINK)

# The same for the flight default (qmpc_smooth_f32_flight_step + qmpc_f32_guidance_init).
$(ARM_DIR)/footprint_flight.o: footprint.c $(APP_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(APP_CFLAGS) -DFOOTPRINT_FLIGHT -c $< -o $@
$(ARM_DIR)/footprint_flight_baseline.o: footprint.c $(APP_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(APP_CFLAGS) -DFOOTPRINT_FLIGHT -DFOOTPRINT_BASELINE -c $< -o $@
$(ARM_DIR)/footprint_flight.elf: $(ARM_DIR)/footprint_flight.o $(QMPC_LIB) $(LD_SCRIPT)
	$(FOOTPRINT_LINK)
$(ARM_DIR)/footprint_flight_baseline.elf: $(ARM_DIR)/footprint_flight_baseline.o $(QMPC_LIB) \
                                          $(LD_SCRIPT)
	$(FOOTPRINT_LINK)

# Every library function kept (no --gc-sections): the stack analysis reads the libm/libc
# functions any qmpc entry point may call (memset, sqrtf, sinf, ...) from this image.
$(ARM_DIR)/whole_lib.elf: $(ARM_DIR)/footprint_baseline.o $(QMPC_LIB) $(LD_SCRIPT)
	$(CC) $(ARM_ARCH) -nostartfiles -nostdlib -T $(LD_SCRIPT) -o $@ $< \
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
HOST_HEADERS := $(QMPC_HEADERS) $(wildcard $(HERE)/sil/*.h)
vpath %.c $(HERE)/sil $(HERE)/host

.PHONY: replay sil-libm firmware-loop
replay: $(HOST_DIR)/replay
sil-libm: $(HOST_DIR)/replay_sil_libm $(HOST_DIR)/libsil_libm.so
firmware-loop: $(HOST_DIR)/firmware_loop

$(HOST_DIR)/%.o: %.c $(HOST_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(QMPC_INCLUDES) -I$(HERE)/sil -c $< -o $@

$(HOST_DIR)/replay: $(HOST_DIR)/replay.o $(HOST_DIR)/platform_host.o $(QMPC_LIB)
	$(CC) -o $@ $^ -lm

# SIL libm: linked into a replay (its definitions win over libm.so's) and as a shared object
# for LD_PRELOAD under Python (sil_record.py), so the cffi extension calls it too.
$(HOST_DIR)/sil_libm.o: sil_libm.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -fno-builtin -c $< -o $@

$(HOST_DIR)/replay_sil_libm: $(HOST_DIR)/replay.o $(HOST_DIR)/platform_host.o \
                             $(HOST_DIR)/sil_libm.o $(QMPC_LIB)
	$(CC) -o $@ $^ -lm

$(HOST_DIR)/libsil_libm.so: sil_libm.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -fno-builtin -fPIC -shared $< -o $@

$(HOST_DIR)/firmware_loop: $(HOST_DIR)/firmware_loop.o $(QMPC_LIB)
	$(CC) -o $@ $^ -lm

else
$(error TARGET must be empty, arm or host)
endif
