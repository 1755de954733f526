# SPDX-License-Identifier: MIT
# CMake toolchain file: bare-metal Arm Cortex-M4F (hard-float FPv4-SP) with the GNU Arm
# Embedded toolchain (Debian: gcc-arm-none-eabi, libnewlib-arm-none-eabi,
# libstdc++-arm-none-eabi-newlib). Used by benchmarks/mcu and scripts/mcu_size.sh:
#   cmake -S benchmarks/mcu -B build/mcu -DCMAKE_TOOLCHAIN_FILE="$PWD/benchmarks/mcu/cortex_m4f.cmake"
# (a relative toolchain path is taken relative to the build directory). The compilers are
# looked up on PATH; set POISE_ARM_TOOLCHAIN_PREFIX (a directory plus "arm-none-eabi-") to use
# another installation.

set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

if(NOT DEFINED POISE_ARM_TOOLCHAIN_PREFIX)
  set(POISE_ARM_TOOLCHAIN_PREFIX "arm-none-eabi-")
endif()
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES POISE_ARM_TOOLCHAIN_PREFIX)
set(CMAKE_C_COMPILER "${POISE_ARM_TOOLCHAIN_PREFIX}gcc")
set(CMAKE_CXX_COMPILER "${POISE_ARM_TOOLCHAIN_PREFIX}g++")
set(CMAKE_ASM_COMPILER "${POISE_ARM_TOOLCHAIN_PREFIX}gcc")

# No OS to run test programs on: the compiler checks build a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# The core, its FPU and the float ABI: every translation unit and the link use these, so the
# multilib (thumb/v7e-m+fp/hard) of newlib and libstdc++ matches.
set(POISE_MCU_CPU_FLAGS "-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb")
set(CMAKE_C_FLAGS_INIT "${POISE_MCU_CPU_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${POISE_MCU_CPU_FLAGS}")
set(CMAKE_ASM_FLAGS_INIT "${POISE_MCU_CPU_FLAGS}")
# The link line repeats CMAKE_CXX_FLAGS (so the CPU flags). The C library and system-call
# layer are chosen per program (benchmarks/mcu/CMakeLists.txt): newlib-nano with
# --specs=nosys.specs (stubs; the measured ELF) or --specs=rdimon.specs (semihosting; the
# QEMU run).

# Never pick up host libraries, headers or packages for the target: searches are rooted at
# the toolchain's own target directory (the one holding newlib's libc.a; an empty root would
# mean the host's paths). Host-side, architecture-independent headers (Eigen) are found
# explicitly by benchmarks/mcu/CMakeLists.txt.
execute_process(
  COMMAND "${CMAKE_CXX_COMPILER}" -print-file-name=libc.a
  OUTPUT_VARIABLE poise_mcu_libc
  OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE poise_mcu_libc_result)
if(poise_mcu_libc_result EQUAL 0 AND IS_ABSOLUTE "${poise_mcu_libc}")
  get_filename_component(poise_mcu_target_root "${poise_mcu_libc}" REALPATH)
  get_filename_component(poise_mcu_target_root "${poise_mcu_target_root}" DIRECTORY)  # .../lib
  get_filename_component(poise_mcu_target_root "${poise_mcu_target_root}" DIRECTORY)
  set(CMAKE_FIND_ROOT_PATH "${poise_mcu_target_root}")
endif()
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
