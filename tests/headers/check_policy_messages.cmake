# SPDX-License-Identifier: MIT
# A broken policy gives poise's readable message, not a template backtrace to decode: each
# snippet below plugs one broken policy into LateralSteppingController and must fail to
# compile with the message of stepping_policies.hpp / guard_concepts.hpp /
# allocator_concepts.hpp; the same snippet with the policy mended must compile (so the
# failure comes from the check, not from a broken command line).
#   cmake -DCXX=<compiler> -DINCLUDES=<dir;dir> -DWORK_DIR=<dir> -P check_policy_messages.cmake
set(include_flags)
foreach(dir IN LISTS INCLUDES)
  list(APPEND include_flags "-I${dir}")
endforeach()
file(MAKE_DIRECTORY ${WORK_DIR})

set(prelude [=[
#include <poise/runtime.hpp>
struct GoodTouchdown {
  struct Config { poise::ValidationReport validate() const noexcept { return {}; } };
  void reset() noexcept {}
  bool update(const poise::GuardInput<double>&, const Config&) noexcept { return false; }
  bool first_contact() const noexcept { return false; }
};
struct TouchdownWithoutFirstContact {
  struct Config { poise::ValidationReport validate() const noexcept { return {}; } };
  void reset() noexcept {}
  bool update(const poise::GuardInput<double>&, const Config&) noexcept { return false; }
};
struct NullSpaceWithoutValidate {
  poise::NullSpaceResult<double> null_space_vector(const poise::NullSpaceInput<double>&) const noexcept { return {}; }
};
]=])

# compile(name code result output)
function(compile name code out_result out_output)
  set(src ${WORK_DIR}/${name}.cpp)
  file(WRITE ${src} "${prelude}${code}\nint main() { Controller c; return c.valid() ? 0 : 1; }\n")
  execute_process(COMMAND ${CXX} -std=c++17 -fsyntax-only ${include_flags} ${src}
                  RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
  set(${out_result} ${result} PARENT_SCOPE)
  set(${out_output} "${output}" PARENT_SCOPE)
endfunction()

# check_case(name broken mended expected): the broken bundle is refused with the expected
# message, the mended one compiles.
function(check_case name broken mended expected)
  compile(${name}_mended "${mended}\nusing Controller = poise::LateralSteppingController<double, P>;" result output)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "${name}: the mended policy does not compile:\n${output}")
  endif()
  compile(${name}_broken "${broken}\nusing Controller = poise::LateralSteppingController<double, P>;" result output)
  if(result EQUAL 0)
    message(FATAL_ERROR "${name}: the broken policy compiled")
  endif()
  string(FIND "${output}" "${expected}" at)
  if(at LESS 0)
    message(FATAL_ERROR "${name}: the compiler's output does not carry poise's message \"${expected}\":\n${output}")
  endif()
  message(STATUS "${name}: refused with \"${expected}\"")
endfunction()

check_case(touchdown
  "struct P : poise::DefaultSteppingPolicies<double> { using TouchdownGuard = TouchdownWithoutFirstContact; };"
  "struct P : poise::DefaultSteppingPolicies<double> { using TouchdownGuard = GoodTouchdown; };"
  "poise touchdown guard: missing `bool first_contact() const noexcept`")
check_case(bundle
  "struct P { template <typename S> using Foot = poise::EdgePair<S>; using ShiftGuard = poise::CopThresholdGuard<double>; using TouchdownGuard = GoodTouchdown; using SafetyGuard = poise::DefaultSafetyGuard<double>; using Inverse = poise::MinimumNormInverse; };"
  "struct P : poise::DefaultSteppingPolicies<double> { };"
  "poise stepping policies: missing `using NullSpace = ...;`")
check_case(null_space
  "struct P : poise::DefaultSteppingPolicies<double> { using NullSpace = NullSpaceWithoutValidate; };"
  "struct P : poise::DefaultSteppingPolicies<double> { using NullSpace = poise::ZeroNullSpace; };"
  "poise null-space policy: missing `poise::ValidationReport validate() const noexcept`")
