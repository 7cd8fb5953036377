# quadmpc drop "qmpc": CMake build of the generated library (docs/firmware.md).
#
#     add_subdirectory(path/to/drop qmpc)          # or: cmake -S path/to/drop (standalone)
#     target_link_libraries(firmware PRIVATE quadmpc::qmpc)   # include dir and libm come along
#
# or, after `cmake --install`:  find_package(quadmpc REQUIRED COMPONENTS qmpc)
#
# The library takes the project's toolchain and CMAKE_C_FLAGS (e.g. -mcpu=cortex-m4 ...).
# Every cache variable and target starts with the drop's name, so two drops can live in one
# project.
cmake_minimum_required(VERSION 3.13)
project(qmpc VERSION 0.2.0 LANGUAGES C)

set(QMPC_PRECISIONS "f32" CACHE STRING
    "quadmpc drop qmpc: precisions to build (f32, f64; a semicolon list). Instances: qmpc_report_f64 qmpc_report_f32 qmpc_smooth_f64 qmpc_smooth_f32")
option(QMPC_FP_CONTRACT_OFF
       "Compile with -ffp-contract=off (bit-exact with the host tests and the Python binding)" ON)

set(QMPC_SOURCES_COMMON src/qmpc_status.c src/qmpc_version.c)
set(QMPC_SOURCES_f64
    src/qmpc_f64_axis_limits.c
    src/qmpc_f64_flight_config.c
    src/qmpc_f64_flight_map.c
    src/qmpc_f64_flight_memory.c
    src/qmpc_f64_flight_target.c
    src/qmpc_f64_guidance.c
    src/qmpc_f64_path.c
    src/qmpc_f64_path_circle.c
    src/qmpc_f64_path_line.c
    src/qmpc_f64_path_polyline.c
    src/qmpc_f64_path_sine.c
    src/qmpc_f64_vehicle.c
    src/qmpc_report_f64_axis.c
    src/qmpc_report_f64_flight.c
    src/qmpc_report_f64_maps.c
    src/qmpc_smooth_f64_axis.c
    src/qmpc_smooth_f64_flight.c
    src/qmpc_smooth_f64_maps.c)
set(QMPC_SOURCES_f32
    src/qmpc_f32_axis_limits.c
    src/qmpc_f32_flight_config.c
    src/qmpc_f32_flight_map.c
    src/qmpc_f32_flight_memory.c
    src/qmpc_f32_flight_target.c
    src/qmpc_f32_guidance.c
    src/qmpc_f32_path.c
    src/qmpc_f32_path_circle.c
    src/qmpc_f32_path_line.c
    src/qmpc_f32_path_polyline.c
    src/qmpc_f32_path_sine.c
    src/qmpc_f32_vehicle.c
    src/qmpc_report_f32_axis.c
    src/qmpc_report_f32_flight.c
    src/qmpc_report_f32_maps.c
    src/qmpc_smooth_f32_axis.c
    src/qmpc_smooth_f32_flight.c
    src/qmpc_smooth_f32_maps.c)

set(_qmpc_sources ${QMPC_SOURCES_COMMON})
foreach(p IN LISTS QMPC_PRECISIONS)
  if(NOT DEFINED QMPC_SOURCES_${p})
    message(FATAL_ERROR "quadmpc drop qmpc: unknown precision '${p}' (f32, f64)")
  endif()
  list(APPEND _qmpc_sources ${QMPC_SOURCES_${p}})
endforeach()
list(TRANSFORM _qmpc_sources PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")

add_library(qmpc STATIC ${_qmpc_sources})
add_library(quadmpc::qmpc ALIAS qmpc)
target_include_directories(qmpc
  PUBLIC "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
         "$<INSTALL_INTERFACE:include/quadmpc/qmpc>"
  PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
foreach(p f32 f64)
  if(NOT p IN_LIST QMPC_PRECISIONS)
    string(TOUPPER "${p}" _qmpc_up)
    target_compile_definitions(qmpc PUBLIC QMPC_WITH_${_qmpc_up}=0)
  endif()
endforeach()
set_target_properties(qmpc PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  if(QMPC_FP_CONTRACT_OFF)
    target_compile_options(qmpc PRIVATE -ffp-contract=off)
  endif()
  # No build type (the CMake default) means no optimisation at all: build the solver at
  # -O2 (docs/firmware.md, section 2).
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    target_compile_options(qmpc PRIVATE -O2)
  endif()
endif()
if(NOT MSVC)
  target_link_libraries(qmpc PUBLIC m)   # sqrtf, sinf, atan2f, ...
endif()

include(GNUInstallDirs)
install(TARGETS qmpc EXPORT quadmpc-qmpc-targets
        ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/include/"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/quadmpc/qmpc")
install(EXPORT quadmpc-qmpc-targets NAMESPACE quadmpc::
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/quadmpc")
install(FILES "${CMAKE_CURRENT_SOURCE_DIR}/cmake/quadmpcConfig.cmake"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/quadmpc")
