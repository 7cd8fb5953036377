# quadmpc drop "@QMPC_NAME@": CMake build of the generated library (docs/firmware.md).
#
#     add_subdirectory(path/to/drop @QMPC_NAME@)          # or: cmake -S path/to/drop (standalone)
#     target_link_libraries(firmware PRIVATE quadmpc::@QMPC_NAME@)   # include dir and libm come along
#
# or, after `cmake --install`:  find_package(quadmpc REQUIRED COMPONENTS @QMPC_NAME@)
#
# The library takes the project's toolchain and CMAKE_C_FLAGS (e.g. -mcpu=cortex-m4 ...).
# Every cache variable and target starts with the drop's name, so two drops can live in one
# project.
cmake_minimum_required(VERSION 3.13)
project(@QMPC_NAME@ VERSION @QMPC_VERSION@ LANGUAGES C)

set(QMPC_PRECISIONS "f32" CACHE STRING
    "quadmpc drop @QMPC_NAME@: precisions to build (f32, f64; a semicolon list). Instances: @QMPC_INSTANCES@")
option(QMPC_FP_CONTRACT_OFF
       "Compile with -ffp-contract=off (bit-exact with the host tests and the Python binding)" ON)

@QMPC_SOURCE_LISTS@

set(_qmpc_sources ${QMPC_SOURCES_COMMON})
foreach(p IN LISTS QMPC_PRECISIONS)
  if(NOT DEFINED QMPC_SOURCES_${p})
    message(FATAL_ERROR "quadmpc drop @QMPC_NAME@: unknown precision '${p}' (f32, f64)")
  endif()
  list(APPEND _qmpc_sources ${QMPC_SOURCES_${p}})
endforeach()
list(TRANSFORM _qmpc_sources PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")

add_library(@QMPC_NAME@ STATIC ${_qmpc_sources})
add_library(quadmpc::@QMPC_NAME@ ALIAS @QMPC_NAME@)
target_include_directories(@QMPC_NAME@
  PUBLIC "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
         "$<INSTALL_INTERFACE:include/quadmpc/@QMPC_NAME@>"
  PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
foreach(p f32 f64)
  if(NOT p IN_LIST QMPC_PRECISIONS)
    string(TOUPPER "${p}" _qmpc_up)
    target_compile_definitions(@QMPC_NAME@ PUBLIC QMPC_WITH_${_qmpc_up}=0)
  endif()
endforeach()
set_target_properties(@QMPC_NAME@ PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  if(QMPC_FP_CONTRACT_OFF)
    target_compile_options(@QMPC_NAME@ PRIVATE -ffp-contract=off)
  endif()
  # No build type (the CMake default) means no optimisation at all: build the solver at
  # @QMPC_OPT@ (docs/firmware.md, section 2).
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    target_compile_options(@QMPC_NAME@ PRIVATE @QMPC_OPT@)
  endif()
endif()
if(NOT MSVC)
  target_link_libraries(@QMPC_NAME@ PUBLIC m)   # sqrtf, sinf, atan2f, ...
endif()

include(GNUInstallDirs)
install(TARGETS @QMPC_NAME@ EXPORT quadmpc-@QMPC_NAME@-targets
        ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/include/"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/quadmpc/@QMPC_NAME@")
install(EXPORT quadmpc-@QMPC_NAME@-targets NAMESPACE quadmpc::
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/quadmpc")
install(FILES "${CMAKE_CURRENT_SOURCE_DIR}/cmake/quadmpcConfig.cmake"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/quadmpc")
