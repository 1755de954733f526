# packaging_add_subdirectory: a consumer adds the poise source tree with add_subdirectory(),
# builds and runs; poise's own tests, examples, benchmarks and install rules stay off.
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

set(work "${POISE_PACKAGING_WORK_DIR}/subdir")
file(REMOVE_RECURSE "${work}")
file(MAKE_DIRECTORY "${work}")
poise_configure_build_run(subdir_consumer
  "${POISE_PACKAGING_SOURCE_DIR}/subdir_consumer" "${work}/build"
  "-DPOISE_SOURCE_DIR=${POISE_SOURCE_DIR}")
