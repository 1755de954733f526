# SPDX-License-Identifier: MIT
# packaging_add_subdirectory: a consumer adds the poise source tree with add_subdirectory(),
# builds and runs; poise's own tests, examples, benchmarks and install rules stay off.
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

set(work "${POISE_PACKAGING_WORK_DIR}/subdir")
file(REMOVE_RECURSE "${work}")
file(MAKE_DIRECTORY "${work}")
# The consumer's source tree as README.md shows it: poise vendored in external/poise (here a
# link to this source tree), next to the consumer's main.cpp.
file(COPY "${POISE_PACKAGING_SOURCE_DIR}/subdir_consumer/CMakeLists.txt"
          "${POISE_PACKAGING_SOURCE_DIR}/consumer/main.cpp"
     DESTINATION "${work}/src")
file(MAKE_DIRECTORY "${work}/src/external")
file(CREATE_LINK "${POISE_SOURCE_DIR}" "${work}/src/external/poise" SYMBOLIC)
poise_configure_build_run(subdir_consumer "${work}/src" "${work}/build" "")
