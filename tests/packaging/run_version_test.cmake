# SPDX-License-Identifier: MIT
# packaging_version_mismatch: the installed poiseConfigVersion.cmake (SameMinorVersion)
# rejects another major version, a newer and an older minor one, and accepts 0.2. Needs the prefix that
# packaging_install leaves behind (CTest fixture poise_installed).
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

set(prefix "${POISE_PACKAGING_WORK_DIR}/install/prefix")
if(NOT EXISTS "${prefix}/share/cmake/poise/poiseConfigVersion.cmake")
  message(FATAL_ERROR "[packaging] no installed poise in ${prefix}: run packaging_install first")
endif()
set(binary_dir "${POISE_PACKAGING_WORK_DIR}/version-build")
file(REMOVE_RECURSE "${binary_dir}")
poise_step("version consumer: configure (1.0, 0.3 and 0.1 rejected, 0.2 accepted)"
  COMMAND "${CMAKE_COMMAND}" -S "${POISE_PACKAGING_SOURCE_DIR}/version_consumer"
          -B "${binary_dir}" ${POISE_COMMON_CONFIGURE_ARGS}
          "-DCMAKE_PREFIX_PATH=${prefix}"
          "-DPOISE_EXPECTED_PREFIX=${prefix}")
