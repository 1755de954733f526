# SPDX-License-Identifier: MIT
# Every code block of README.md is real:
#  - each ```cpp block is extracted at configure time into its own translation unit, built
#    with the project's warnings (as C++17 and as C++20) and run as a CTest test
#    (readme_cpp_<n>_cxx<std>): the README's snippets are complete programs;
#  - each ```cmake block must stand word for word in one of the consumer projects that the
#    packaging tests build (readme_cmake_blocks);
#  - the ```sh blocks are what .ci/run runs (the README's set-up commands).
set(readme ${PROJECT_SOURCE_DIR}/README.md)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${readme})
file(STRINGS ${readme} lines)

set(block_lang "")
set(block_text "")
set(cpp_count 0)
foreach(line IN LISTS lines)
  if(block_lang STREQUAL "")
    if(line MATCHES "^```(cpp|cmake)$")
      set(block_lang ${CMAKE_MATCH_1})
      set(block_text "")
    endif()
  elseif(line STREQUAL "```")
    if(block_lang STREQUAL "cpp")
      math(EXPR cpp_count "${cpp_count} + 1")
      set(src ${CMAKE_CURRENT_BINARY_DIR}/readme_block_${cpp_count}.cpp)
      file(CONFIGURE OUTPUT ${src} CONTENT "${block_text}" @ONLY)
      foreach(std 17 20)
        set(target poise_readme_cpp_${cpp_count}_cxx${std})
        add_executable(${target} ${src})
        target_link_libraries(${target} PRIVATE poise::poise)
        set_target_properties(${target} PROPERTIES CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
        poise_target_warnings(${target})
        add_test(NAME readme_cpp_${cpp_count}_cxx${std} COMMAND ${target})
        set_tests_properties(readme_cpp_${cpp_count}_cxx${std} PROPERTIES LABELS example)
      endforeach()
    else()
      list(APPEND cmake_blocks "${block_text}")
    endif()
    set(block_lang "")
  else()
    string(APPEND block_text "${line}\n")
  endif()
endforeach()
if(cpp_count EQUAL 0)
  message(FATAL_ERROR "README.md has no ```cpp block: tests/readme has nothing to check")
endif()

# The cmake blocks, one file each, checked against the consumers at test time.
set(index 0)
set(block_files)
foreach(block IN LISTS cmake_blocks)
  math(EXPR index "${index} + 1")
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/readme_block_${index}.cmake.txt CONTENT "${block}" @ONLY)
  list(APPEND block_files ${CMAKE_CURRENT_BINARY_DIR}/readme_block_${index}.cmake.txt)
endforeach()
add_test(NAME readme_cmake_blocks
  COMMAND ${CMAKE_COMMAND}
    "-DBLOCKS=${block_files}"
    "-DCONSUMERS=${PROJECT_SOURCE_DIR}/tests/packaging/consumer/CMakeLists.txt;${PROJECT_SOURCE_DIR}/tests/packaging/subdir_consumer/CMakeLists.txt"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cmake_blocks.cmake)
set_tests_properties(readme_cmake_blocks PROPERTIES LABELS packaging)
