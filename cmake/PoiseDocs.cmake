# SPDX-License-Identifier: MIT
# API reference of the public headers (include/poise) with Doxygen.
#
# Included by the top-level CMakeLists.txt when POISE_BUILD_DOCS is ON:
#   if(POISE_BUILD_DOCS)
#     include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/PoiseDocs.cmake)
#   endif()
#
# When Doxygen (>= 1.9) is found it defines
#   - the target poise_docs (not part of ALL): HTML into <build>/docs/html, configured from
#     docs/Doxyfile.in; every Doxygen warning fails it (WARN_AS_ERROR = FAIL_ON_WARNINGS);
#   - the CTest entry docs_doxygen (label docs), which builds poise_docs, so a broken doc
#     comment in a header fails the test suite.
# Without Doxygen it says so and defines neither.
include_guard(GLOBAL)

find_package(Doxygen 1.9)
if(NOT DOXYGEN_FOUND)
  message(WARNING "POISE_BUILD_DOCS is ON but Doxygen (>= 1.9) was not found: "
    "no poise_docs target and no docs_doxygen test (Debian: apt-get install doxygen)")
  return()
endif()

get_filename_component(POISE_DOCS_SOURCE_DIR "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
set(POISE_DOCS_OUTPUT_DIR "${CMAKE_CURRENT_BINARY_DIR}/docs")
set(POISE_DOCS_VERSION "${poise_VERSION}")
configure_file("${POISE_DOCS_SOURCE_DIR}/docs/Doxyfile.in" "${POISE_DOCS_OUTPUT_DIR}/Doxyfile" @ONLY)

# The headers are the inputs; CONFIGURE_DEPENDS picks up a new header without a re-run of
# CMake. The stamp is written only after a warning-free run, so a failed run is retried by
# the next build even though Doxygen may have written part of the HTML.
file(GLOB_RECURSE POISE_DOCS_HEADERS CONFIGURE_DEPENDS "${POISE_DOCS_SOURCE_DIR}/include/poise/*.hpp")
set(POISE_DOCS_STAMP "${POISE_DOCS_OUTPUT_DIR}/poise_docs.stamp")
add_custom_command(
  OUTPUT "${POISE_DOCS_STAMP}"
  COMMAND Doxygen::doxygen "${POISE_DOCS_OUTPUT_DIR}/Doxyfile"
  COMMAND "${CMAKE_COMMAND}" -E touch "${POISE_DOCS_STAMP}"
  DEPENDS "${POISE_DOCS_OUTPUT_DIR}/Doxyfile" ${POISE_DOCS_HEADERS}
  WORKING_DIRECTORY "${POISE_DOCS_OUTPUT_DIR}"
  COMMENT "Doxygen: API reference in ${POISE_DOCS_OUTPUT_DIR}/html (warnings are errors)"
  VERBATIM)
add_custom_target(poise_docs DEPENDS "${POISE_DOCS_STAMP}")

# The test builds the target in this build tree (like headers_self_contained_cxx*); the lock
# keeps two such builds of one tree from running at the same time under ctest -j.
enable_testing()
add_test(NAME docs_doxygen
  COMMAND "${CMAKE_COMMAND}" --build "${CMAKE_BINARY_DIR}" --target poise_docs)
set_tests_properties(docs_doxygen PROPERTIES
  LABELS docs
  RESOURCE_LOCK poise_build_tree)
