# SPDX-License-Identifier: MIT
# poise on a microcontroller: the full lateral stepping controller in float, cross-compiled
# for a Cortex-M4F. A standalone project (not part of the main build):
#
#   cmake -S benchmarks/mcu -B build/mcu -DCMAKE_TOOLCHAIN_FILE="$PWD/benchmarks/mcu/cortex_m4f.cmake"
#   cmake --build build/mcu
#
# or simply scripts/mcu_size.sh, which also reports the code size. Without the toolchain file
# the same program builds and runs on the host (a quick check of the synthetic inputs).
cmake_minimum_required(VERSION 3.16)

project(poise_mcu LANGUAGES CXX)

set(POISE_MCU_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
get_filename_component(POISE_MCU_SOURCE_ROOT ${POISE_MCU_SOURCE_ROOT} ABSOLUTE)

option(POISE_MCU_NDEBUG "Define NDEBUG (no Eigen run-time asserts, as in release firmware)" ON)
option(POISE_MCU_QEMU "Also build poise_mcu_tick_qemu (semihosting, QEMU mps2-an386) and a CTest running it" OFF)
set(POISE_MCU_EIGEN3_INCLUDE_DIR "" CACHE PATH
  "Eigen 3.4 include directory (empty: find_package(Eigen3 3.4 NO_MODULE) on the host)")

# Eigen is header-only and architecture independent, so the host's copy (Debian:
# libeigen3-dev) serves the cross build: it is looked up outside CMAKE_FIND_ROOT_PATH, which
# the toolchain file points at the target's own libraries. Nothing else comes from the host.
add_library(poise_mcu_eigen INTERFACE)
if(POISE_MCU_EIGEN3_INCLUDE_DIR)
  target_include_directories(poise_mcu_eigen SYSTEM INTERFACE ${POISE_MCU_EIGEN3_INCLUDE_DIR})
else()
  find_package(Eigen3 3.4 REQUIRED NO_MODULE NO_CMAKE_FIND_ROOT_PATH)
  if(Eigen3_VERSION VERSION_GREATER_EQUAL 6)
    message(FATAL_ERROR "poise supports Eigen 3.4 up to (not including) 6; found ${Eigen3_VERSION}")
  endif()
  # An imported target's include directories are system includes: Eigen's own code is not
  # held to the flags below (-Wdouble-promotion -Werror), poise's headers are.
  target_link_libraries(poise_mcu_eigen INTERFACE Eigen3::Eigen)
endif()

# float_instantiations.cpp: every member of the float controller stack, held to the same flags.
add_executable(poise_mcu_tick main.cpp float_instantiations.cpp)

# The flags of every program here: C++17, -O2, no exceptions or RTTI, warnings as errors
# (-Wdouble-promotion: float math must stay float), one section per function for gc.
function(poise_mcu_program target)
  target_include_directories(${target} PRIVATE ${POISE_MCU_SOURCE_ROOT}/include)
  target_link_libraries(${target} PRIVATE poise_mcu_eigen)
  set_target_properties(${target} PROPERTIES
    CXX_STANDARD 17
    CXX_STANDARD_REQUIRED ON
    CXX_EXTENSIONS OFF)
  if(POISE_MCU_NDEBUG)
    target_compile_definitions(${target} PRIVATE NDEBUG)
  endif()
  # Given after CMAKE_CXX_FLAGS(_<CONFIG>), so -O2 holds whatever the build type.
  target_compile_options(${target} PRIVATE
    -O2 -fno-exceptions -fno-rtti
    -Wall -Wextra -Wpedantic -Wdouble-promotion -Werror
    -ffunction-sections -fdata-sections)
  if(CMAKE_CROSSCOMPILING)
    target_link_options(${target} PRIVATE
      -Wl,--gc-sections
      -Wl,-Map=$<TARGET_FILE_DIR:${target}>/${target}.map)
    set_target_properties(${target} PROPERTIES SUFFIX ".elf")
  endif()
endfunction()

poise_mcu_program(poise_mcu_tick)
enable_testing()
if(CMAKE_CROSSCOMPILING)
  # The CPU flags come from the toolchain file. newlib-nano; no OS: the nosys stubs and the
  # toolchain's default linker script.
  target_link_options(poise_mcu_tick PRIVATE --specs=nano.specs --specs=nosys.specs)
  if(POISE_MCU_QEMU)
    # The same program with semihosting output, linked for QEMU's Cortex-M4 board.
    add_executable(poise_mcu_tick_qemu main.cpp qemu/startup.cpp)
    poise_mcu_program(poise_mcu_tick_qemu)
    target_compile_definitions(poise_mcu_tick_qemu PRIVATE POISE_MCU_STDOUT)
    target_link_options(poise_mcu_tick_qemu PRIVATE
      --specs=nano.specs --specs=rdimon.specs
      -T ${CMAKE_CURRENT_SOURCE_DIR}/qemu/mps2_an386.ld)
    set_target_properties(poise_mcu_tick_qemu PROPERTIES
      LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/qemu/mps2_an386.ld)
    find_program(POISE_QEMU_SYSTEM_ARM qemu-system-arm)
    if(POISE_QEMU_SYSTEM_ARM)
      add_test(NAME poise_mcu_tick_qemu
        COMMAND ${POISE_QEMU_SYSTEM_ARM} -machine mps2-an386 -cpu cortex-m4 -nographic
                -monitor none -serial none -semihosting-config enable=on,target=native
                -kernel $<TARGET_FILE:poise_mcu_tick_qemu>)
      set_tests_properties(poise_mcu_tick_qemu PROPERTIES
        TIMEOUT 300
        PASS_REGULAR_EXPRESSION "poise_mcu_tick: ok")
    endif()
  endif()
else()
  target_compile_definitions(poise_mcu_tick PRIVATE POISE_MCU_STDOUT)
  add_test(NAME poise_mcu_tick_host COMMAND poise_mcu_tick)
endif()
