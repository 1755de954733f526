# SPDX-License-Identifier: MIT
# packaging_install: install poise from the source tree into a prefix, then build and run a
# consumer that finds it with find_package(poise 0.2 CONFIG REQUIRED).
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

set(work "${POISE_PACKAGING_WORK_DIR}/install")
set(poise_build "${work}/poise-build")
set(prefix "${work}/prefix")
file(REMOVE_RECURSE "${work}")
file(MAKE_DIRECTORY "${work}")

# 1. Fresh configure of poise with only the install rules, then install into the prefix.
poise_step("poise: configure (tests, examples, benchmarks OFF; install ON)"
  COMMAND "${CMAKE_COMMAND}" -S "${POISE_SOURCE_DIR}" -B "${poise_build}"
          ${POISE_COMMON_CONFIGURE_ARGS}
          "-DCMAKE_INSTALL_PREFIX=${prefix}"
          -DPOISE_BUILD_TESTS=OFF
          -DPOISE_BUILD_EXAMPLES=OFF
          -DPOISE_BUILD_BENCHMARKS=OFF
          -DPOISE_INSTALL=ON)
poise_step("poise: build"
  COMMAND "${CMAKE_COMMAND}" --build "${poise_build}" ${POISE_CONFIG_ARGS})
poise_step("poise: install into the prefix"
  COMMAND "${CMAKE_COMMAND}" --install "${poise_build}" --prefix "${prefix}" ${POISE_CONFIG_ARGS})

# 2. The installed tree has the umbrella header and the package files.
foreach(file
    include/poise/poise.hpp
    include/poise/version.hpp
    share/cmake/poise/poiseConfig.cmake
    share/cmake/poise/poiseConfigVersion.cmake
    share/cmake/poise/poiseTargets.cmake)
  if(NOT EXISTS "${prefix}/${file}")
    message(FATAL_ERROR "[packaging] not installed: ${file}")
  endif()
endforeach()
# The exported target must refer to the installed headers, never to the source tree.
file(GLOB target_files "${prefix}/share/cmake/poise/poiseTargets*.cmake")
foreach(target_file IN LISTS target_files)
  file(READ "${target_file}" contents)
  string(FIND "${contents}" "${POISE_SOURCE_DIR}" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "[packaging] ${target_file} refers to the source tree")
  endif()
endforeach()

# 3. The consumer finds poise in the prefix (and only there), builds and runs.
poise_configure_build_run(consumer
  "${POISE_PACKAGING_SOURCE_DIR}/consumer" "${work}/consumer-build"
  "-DCMAKE_PREFIX_PATH=${prefix}"
  "-DPOISE_EXPECTED_PREFIX=${prefix}")
