# quadmpc: Makefile fragment for firmware builds.
#
# Copied verbatim into generated/ by the code generator (source: codegen/templates/qmpc.mk);
# edit the template, not generated/qmpc.mk. Include it from a firmware Makefile:
#
#     include path/to/generated/qmpc.mk        # QMPC_DIR defaults to this file's directory
#     CFLAGS += $(QMPC_INCLUDES)               # for your own sources that include "qmpc.h"
#     firmware.elf: main.o $(QMPC_LIB)
#             $(CC) $(CFLAGS) $(LDFLAGS) -o $@ main.o $(QMPC_LIB) -lm
#
# The library is compiled with the includer's $(CC), $(CPPFLAGS), $(CFLAGS) and $(AR), plus
# $(QMPC_CFLAGS). Including this file does not change the includer's default goal.
# Docs: docs/firmware.md.

QMPC_MK_DIR := $(patsubst %/,%,$(dir $(lastword $(MAKEFILE_LIST))))
QMPC_DIR ?= $(QMPC_MK_DIR)

# Solver instances to build (generated/qmpc_model.json lists them): f32 / s32 (float32, the
# report's cost / the smooth flight cost; hardware FPU on Cortex-M4F) and f64 / s64 (double,
# software floating point on single-precision FPUs).
QMPC_PRECISIONS ?= f32 s32

# Every generated source of the selected instances (axis solver, CasADi maps, and any later
# module such as qmpc_<p>_guidance.c / qmpc_<p>_flight.c) plus the shared status table. A new
# generated module is picked up without editing this file; to pin an explicit list instead,
# set QMPC_SOURCES before including.
QMPC_SOURCES ?= $(QMPC_DIR)/qmpc_status.c \
    $(sort $(foreach p,$(QMPC_PRECISIONS),$(wildcard $(QMPC_DIR)/qmpc_$(p)_*.c)))
QMPC_HEADERS = $(wildcard $(QMPC_DIR)/*.h)
QMPC_INCLUDES ?= -I$(QMPC_DIR)

# Extra flags for the library's own objects. -ffp-contract=off keeps every float operation
# separately rounded, so the target computes bit-for-bit what the host tests and the Python
# binding compute (GCC's default in GNU C modes fuses a*b+c into vfma.f32 on an FPv4 FPU).
QMPC_CFLAGS ?= -ffp-contract=off

QMPC_BUILD_DIR ?= build/qmpc
QMPC_LIB ?= $(QMPC_BUILD_DIR)/libqmpc.a
QMPC_OBJECTS = $(patsubst $(QMPC_DIR)/%.c,$(QMPC_BUILD_DIR)/%.o,$(QMPC_SOURCES))

QMPC_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

$(QMPC_LIB): $(QMPC_OBJECTS)
	@mkdir -p $(@D)
	rm -f $@
	$(AR) rcs $@ $^

$(QMPC_BUILD_DIR)/%.o: $(QMPC_DIR)/%.c $(QMPC_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(QMPC_CFLAGS) $(QMPC_INCLUDES) -c $< -o $@

.PHONY: qmpc-lib qmpc-clean
qmpc-lib: $(QMPC_LIB)
qmpc-clean:
	rm -f $(QMPC_LIB) $(QMPC_OBJECTS) $(QMPC_OBJECTS:.o=.su) $(QMPC_OBJECTS:.o=.ci)

.DEFAULT_GOAL := $(QMPC_SAVED_DEFAULT_GOAL)
