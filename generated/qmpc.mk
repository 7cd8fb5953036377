# quadmpc drop "qmpc": Makefile fragment for firmware builds (docs/firmware.md).
#
#     include path/to/drop/qmpc.mk             # QMPC_DIR defaults to this file's directory
#     CFLAGS += $(QMPC_INCLUDES)               # for your sources that include "qmpc.h"
#     firmware.elf: main.o $(QMPC_LIB)
#             $(CC) $(CFLAGS) $(LDFLAGS) -o $@ main.o $(QMPC_LIB) -lm
#
# The library is compiled with the includer's $(CC), $(CPPFLAGS), $(CFLAGS) and $(AR), plus
# $(QMPC_CFLAGS). Every variable and target starts with the drop's name, so two drops can be
# included by one Makefile. Including this file does not change the includer's default goal.

QMPC_MK_DIR := $(patsubst %/,%,$(dir $(lastword $(MAKEFILE_LIST))))
QMPC_DIR ?= $(QMPC_MK_DIR)

# Precisions to build: f32 (hardware FPU on Cortex-M4F) and/or f64 (software floating point on
# single-precision FPUs). Each holds every cost of the drop: qmpc_report_f64 qmpc_report_f32 qmpc_smooth_f64 qmpc_smooth_f32.
QMPC_PRECISIONS ?= f32

QMPC_SOURCES_COMMON := $(QMPC_DIR)/src/qmpc_status.c $(QMPC_DIR)/src/qmpc_version.c
QMPC_SOURCES_f64 := $(QMPC_DIR)/src/qmpc_f64_axis_limits.c \
    $(QMPC_DIR)/src/qmpc_f64_flight_config.c \
    $(QMPC_DIR)/src/qmpc_f64_flight_map.c \
    $(QMPC_DIR)/src/qmpc_f64_flight_memory.c \
    $(QMPC_DIR)/src/qmpc_f64_flight_target.c \
    $(QMPC_DIR)/src/qmpc_f64_guidance.c \
    $(QMPC_DIR)/src/qmpc_f64_path.c \
    $(QMPC_DIR)/src/qmpc_f64_path_circle.c \
    $(QMPC_DIR)/src/qmpc_f64_path_line.c \
    $(QMPC_DIR)/src/qmpc_f64_path_polyline.c \
    $(QMPC_DIR)/src/qmpc_f64_path_sine.c \
    $(QMPC_DIR)/src/qmpc_f64_vehicle.c \
    $(QMPC_DIR)/src/qmpc_report_f64_axis.c \
    $(QMPC_DIR)/src/qmpc_report_f64_flight.c \
    $(QMPC_DIR)/src/qmpc_report_f64_maps.c \
    $(QMPC_DIR)/src/qmpc_smooth_f64_axis.c \
    $(QMPC_DIR)/src/qmpc_smooth_f64_flight.c \
    $(QMPC_DIR)/src/qmpc_smooth_f64_maps.c
QMPC_SOURCES_f32 := $(QMPC_DIR)/src/qmpc_f32_axis_limits.c \
    $(QMPC_DIR)/src/qmpc_f32_flight_config.c \
    $(QMPC_DIR)/src/qmpc_f32_flight_map.c \
    $(QMPC_DIR)/src/qmpc_f32_flight_memory.c \
    $(QMPC_DIR)/src/qmpc_f32_flight_target.c \
    $(QMPC_DIR)/src/qmpc_f32_guidance.c \
    $(QMPC_DIR)/src/qmpc_f32_path.c \
    $(QMPC_DIR)/src/qmpc_f32_path_circle.c \
    $(QMPC_DIR)/src/qmpc_f32_path_line.c \
    $(QMPC_DIR)/src/qmpc_f32_path_polyline.c \
    $(QMPC_DIR)/src/qmpc_f32_path_sine.c \
    $(QMPC_DIR)/src/qmpc_f32_vehicle.c \
    $(QMPC_DIR)/src/qmpc_report_f32_axis.c \
    $(QMPC_DIR)/src/qmpc_report_f32_flight.c \
    $(QMPC_DIR)/src/qmpc_report_f32_maps.c \
    $(QMPC_DIR)/src/qmpc_smooth_f32_axis.c \
    $(QMPC_DIR)/src/qmpc_smooth_f32_flight.c \
    $(QMPC_DIR)/src/qmpc_smooth_f32_maps.c

QMPC_SOURCES ?= $(QMPC_SOURCES_COMMON) $(foreach p,$(QMPC_PRECISIONS),$(QMPC_SOURCES_$(p)))
QMPC_HEADERS = $(wildcard $(QMPC_DIR)/include/*.h $(QMPC_DIR)/src/*.h)
# A precision that is not built is hidden from qmpc.h: using it fails at compile time.
QMPC_INCLUDES ?= -I$(QMPC_DIR)/include \
    $(if $(filter f32,$(QMPC_PRECISIONS)),,-DQMPC_WITH_F32=0) \
    $(if $(filter f64,$(QMPC_PRECISIONS)),,-DQMPC_WITH_F64=0)

# Flags for the library's own objects. -ffp-contract=off keeps every float operation
# separately rounded, so the target computes bit-for-bit what the host tests and the Python
# binding compute (GCC's default in GNU C modes fuses a*b+c into vfma.f32 on an FPv4 FPU). It
# is applied after $(CFLAGS) and before $(QMPC_CFLAGS), so overriding QMPC_CFLAGS (e.g. the
# optimisation level) keeps it; only a -ffp-contract in QMPC_CFLAGS itself replaces it.
QMPC_CFLAGS ?= -O2

QMPC_BUILD_DIR ?= build/qmpc
QMPC_LIB ?= $(QMPC_BUILD_DIR)/libqmpc.a
QMPC_OBJECTS = $(patsubst $(QMPC_DIR)/src/%.c,$(QMPC_BUILD_DIR)/%.o,$(QMPC_SOURCES))

QMPC_SAVED_DEFAULT_GOAL := $(.DEFAULT_GOAL)

$(QMPC_LIB): $(QMPC_OBJECTS)
	@mkdir -p $(@D)
	rm -f $@
	$(AR) rcs $@ $^

$(QMPC_BUILD_DIR)/%.o: $(QMPC_DIR)/src/%.c $(QMPC_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -ffp-contract=off $(QMPC_CFLAGS) $(QMPC_INCLUDES) -I$(QMPC_DIR)/src -c $< -o $@

.PHONY: qmpc-lib qmpc-clean
qmpc-lib: $(QMPC_LIB)
qmpc-clean:
	rm -f $(QMPC_LIB) $(QMPC_OBJECTS) $(QMPC_OBJECTS:.o=.su) $(QMPC_OBJECTS:.o=.ci)

.DEFAULT_GOAL := $(QMPC_SAVED_DEFAULT_GOAL)
