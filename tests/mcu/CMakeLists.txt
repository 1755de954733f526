# SPDX-License-Identifier: MIT
# mcu_cortex_m4f_build: the full controller in float cross-compiled for a Cortex-M4F
# (benchmarks/mcu, -Wdouble-promotion -Werror -fno-exceptions -fno-rtti) must build, link,
# and contain no double-precision code. Runs scripts/mcu_size.sh into a directory of this
# build tree and leaves its size report in mcu_size.json next to it. Label: mcu (exclude
# with `ctest -LE mcu`). Needs the Debian packages gcc-arm-none-eabi,
# libnewlib-arm-none-eabi and libstdc++-arm-none-eabi-newlib; without them the test is
# reported as skipped. When qemu-system-arm is found too, the program is also run on QEMU's
# Cortex-M4 board (mps2-an386, semihosting) and must report success.
find_program(POISE_ARM_NONE_EABI_GXX arm-none-eabi-g++)
find_program(POISE_BASH bash)
find_program(POISE_QEMU_SYSTEM_ARM qemu-system-arm)

if(POISE_ARM_NONE_EABI_GXX AND POISE_BASH)
  get_filename_component(poise_arm_bin_dir ${POISE_ARM_NONE_EABI_GXX} DIRECTORY)
  set(poise_mcu_env "POISE_ARM_TOOLCHAIN_PREFIX=${poise_arm_bin_dir}/arm-none-eabi-")
  set(poise_mcu_qemu_arg "")
  if(POISE_QEMU_SYSTEM_ARM)
    set(poise_mcu_qemu_arg --qemu)
    list(APPEND poise_mcu_env "POISE_QEMU_SYSTEM_ARM=${POISE_QEMU_SYSTEM_ARM}")
  endif()
  add_test(NAME mcu_cortex_m4f_build
    COMMAND ${POISE_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/../../scripts/mcu_size.sh
            ${CMAKE_CURRENT_BINARY_DIR}/cortex_m4f
            --json ${CMAKE_CURRENT_BINARY_DIR}/mcu_size.json ${poise_mcu_qemu_arg})
  set_tests_properties(mcu_cortex_m4f_build PROPERTIES
    ENVIRONMENT "${poise_mcu_env}"
    # 77: the script found no arm-none-eabi-g++ at run time.
    SKIP_RETURN_CODE 77
    TIMEOUT 900
    LABELS mcu)
else()
  if(NOT POISE_ARM_NONE_EABI_GXX)
    set(poise_mcu_missing "arm-none-eabi-g++ was not found when configuring")
  else()
    set(poise_mcu_missing "bash was not found when configuring")
  endif()
  message(STATUS "poise: ${poise_mcu_missing}; the test mcu_cortex_m4f_build will report as skipped")
  add_test(NAME mcu_cortex_m4f_build
    COMMAND sh -c "echo 'mcu_cortex_m4f_build skipped: ${poise_mcu_missing} (install gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib and re-run cmake)'; exit 77")
  set_tests_properties(mcu_cortex_m4f_build PROPERTIES
    SKIP_RETURN_CODE 77
    LABELS mcu)
endif()
