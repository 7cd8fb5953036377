# quadmpc: CMake build of the generated solver library.
#
# Copied verbatim into generated/ by the code generator (source:
# codegen/templates/CMakeLists.txt); edit the template, not generated/CMakeLists.txt.
# From a firmware project:
#
#     add_subdirectory(path/to/generated quadmpc)     # or: cmake -S generated (standalone)
#     target_link_libraries(firmware PRIVATE qmpc)    # adds the include dir and libm
#
# The library takes the project's toolchain and CMAKE_C_FLAGS (e.g. -mcpu=cortex-m4 ...).
# Docs: docs/firmware.md.
cmake_minimum_required(VERSION 3.13)
project(qmpc LANGUAGES C)

# Solver instances: f32/s32 (float32: report cost / smooth flight cost; hardware FPU on
# Cortex-M4F) and f64/s64 (software double on single-precision FPUs). A semicolon list.
set(QMPC_PRECISIONS "f32;s32" CACHE STRING "quadmpc solver instances to build (f32, s32, f64, s64)")
option(QMPC_FP_CONTRACT_OFF
       "Compile with -ffp-contract=off (bit-exact with the host tests and the Python binding)" ON)

# Every generated source of the selected instances (axis solver, CasADi maps, and any later
# module such as qmpc_<p>_guidance.c / qmpc_<p>_flight.c) plus the shared status table.
set(QMPC_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/qmpc_status.c")
foreach(p IN LISTS QMPC_PRECISIONS)
  file(GLOB _qmpc_instance_sources CONFIGURE_DEPENDS
       "${CMAKE_CURRENT_SOURCE_DIR}/qmpc_${p}_*.c")
  if(NOT _qmpc_instance_sources)
    message(FATAL_ERROR "quadmpc: no generated sources for instance '${p}'")
  endif()
  list(SORT _qmpc_instance_sources)
  list(APPEND QMPC_SOURCES ${_qmpc_instance_sources})
endforeach()

add_library(qmpc STATIC ${QMPC_SOURCES})
add_library(qmpc::qmpc ALIAS qmpc)
target_include_directories(qmpc PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
set_target_properties(qmpc PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(QMPC_FP_CONTRACT_OFF AND CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(qmpc PRIVATE -ffp-contract=off)
endif()
if(NOT MSVC)
  target_link_libraries(qmpc PUBLIC m)   # sqrtf (and sinf, ... in later modules)
endif()
