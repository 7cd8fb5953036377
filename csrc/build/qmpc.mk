# quadmpc drop "@QMPC_NAME@": Makefile fragment for firmware builds (docs/firmware.md).
#
#     include path/to/drop/qmpc.mk             # QMPC_DIR defaults to this file's directory
#     CFLAGS += $(QMPC_INCLUDES)               # for your sources that include "@QMPC_NAME@.h"
#     firmware.elf: main.o $(QMPC_LIB)
#             $(CC) $(CFLAGS) $(LDFLAGS) -o $@ main.o $(QMPC_LIB) -lm
#
# The library is compiled with the includer's $(CC), $(CPPFLAGS), $(CFLAGS) and $(AR), plus
# $(QMPC_CFLAGS). Every variable and target starts with the drop's name, so two drops can be
# included by one Makefile. Including this file does not change the includer's default goal.

QMPC_MK_DIR := $(patsubst %/,%,$(dir $(lastword $(MAKEFILE_LIST))))
QMPC_DIR ?= $(QMPC_MK_DIR)

# Precisions to build: f32 (hardware FPU on Cortex-M4F) and/or f64 (software floating point on
# single-precision FPUs). Each holds every cost of the drop: @QMPC_INSTANCES@.
QMPC_PRECISIONS ?= f32

@QMPC_SOURCE_LISTS@

QMPC_SOURCES ?= $(QMPC_SOURCES_COMMON) $(foreach p,$(QMPC_PRECISIONS),$(QMPC_SOURCES_$(p)))
QMPC_HEADERS = $(wildcard $(QMPC_DIR)/include/*.h $(QMPC_DIR)/src/*.h)
# A precision that is not built is hidden from @QMPC_NAME@.h: using it fails at compile time.
QMPC_INCLUDES ?= -I$(QMPC_DIR)/include \
    $(if $(filter f32,$(QMPC_PRECISIONS)),,-DQMPC_WITH_F32=0) \
    $(if $(filter f64,$(QMPC_PRECISIONS)),,-DQMPC_WITH_F64=0)

# Flags for the library's own objects. -ffp-contract=off keeps every float operation
# separately rounded, so the target computes bit-for-bit what the host tests and the Python
# binding compute (GCC's default in GNU C modes fuses a*b+c into vfma.f32 on an FPv4 FPU). It
# is applied after $(CFLAGS) and before $(QMPC_CFLAGS), so overriding QMPC_CFLAGS (e.g. the
# optimisation level) keeps it; only a -ffp-contract in QMPC_CFLAGS itself replaces it.
QMPC_CFLAGS ?= @QMPC_OPT@

QMPC_BUILD_DIR ?= build/@QMPC_NAME@
QMPC_LIB ?= $(QMPC_BUILD_DIR)/lib@QMPC_NAME@.a
QMPC_OBJECTS = $(patsubst $(QMPC_DIR)/src/%.c,$(QMPC_BUILD_DIR)/%.o,$(QMPC_SOURCES))

QMPC_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

$(QMPC_LIB): $(QMPC_OBJECTS)
	@mkdir -p $(@D)
	rm -f $@
	$(AR) rcs $@ $^

$(QMPC_BUILD_DIR)/%.o: $(QMPC_DIR)/src/%.c $(QMPC_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -ffp-contract=off $(QMPC_CFLAGS) $(QMPC_INCLUDES) -I$(QMPC_DIR)/src -c $< -o $@

.PHONY: @QMPC_NAME@-lib @QMPC_NAME@-clean
@QMPC_NAME@-lib: $(QMPC_LIB)
@QMPC_NAME@-clean:
	rm -f $(QMPC_LIB) $(QMPC_OBJECTS) $(QMPC_OBJECTS:.o=.su) $(QMPC_OBJECTS:.o=.ci)

.DEFAULT_GOAL := $(QMPC_SAVED_DEFAULT_GOAL)
