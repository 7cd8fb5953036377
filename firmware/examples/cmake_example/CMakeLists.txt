# quadmpc CMake integration example: a firmware project consuming generated/ with
# add_subdirectory(), cross-compiled for the Cortex-M4F and runnable under QEMU mps2-an386.
#
#   cmake -S firmware/examples/cmake_example -B build/cmake \
#         -DCMAKE_TOOLCHAIN_FILE=firmware/arm/arm-none-eabi.cmake
#   cmake --build build/cmake
#   qemu-system-arm -M mps2-an386 -nographic -semihosting-config enable=on,target=native \
#         -kernel build/cmake/controller_demo.elf
cmake_minimum_required(VERSION 3.13)
project(quadmpc_firmware_example C ASM)

get_filename_component(FW_EXAMPLES_DIR "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
get_filename_component(FW_ARM_DIR "${FW_EXAMPLES_DIR}/../arm" ABSOLUTE)
set(QMPC_GENERATED_DIR "${FW_EXAMPLES_DIR}/../../generated" CACHE PATH "quadmpc drop directory")

# The flags under test (docs/firmware.md); the toolchain file adds -mcpu/-mfpu/-mfloat-abi.
set(CMAKE_C_FLAGS "${CMAKE_C_FLAGS} -O2 -ffp-contract=off -Wall -Wextra -Werror -ffunction-sections -fdata-sections")

add_subdirectory("${QMPC_GENERATED_DIR}" qmpc)   # -> target quadmpc::qmpc (libqmpc.a)

add_library(example_controller STATIC "${FW_EXAMPLES_DIR}/example_controller.c")
target_include_directories(example_controller PUBLIC "${FW_EXAMPLES_DIR}")
target_link_libraries(example_controller PUBLIC quadmpc::qmpc)
set_target_properties(example_controller PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)

# A semihosted demo image: start-up and linker script of the SIL harness.
add_executable(controller_demo "${FW_EXAMPLES_DIR}/example_main.c" "${FW_ARM_DIR}/startup.c")
set_target_properties(controller_demo PROPERTIES SUFFIX ".elf" C_STANDARD 99 C_EXTENSIONS OFF)
target_link_libraries(controller_demo PRIVATE example_controller)
target_link_options(controller_demo PRIVATE -nostartfiles "-T${FW_ARM_DIR}/mps2_an386.ld"
                    -Wl,--gc-sections)
target_link_libraries(controller_demo PRIVATE -Wl,--start-group c m rdimon gcc -Wl,--end-group)
