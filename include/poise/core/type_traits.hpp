// SPDX-License-Identifier: MIT
#pragma once

/// @file type_traits.hpp
/// Detection helpers shared by the compile-time policy checks (contact/concepts.hpp,
/// control/guard_concepts.hpp, control/allocator_concepts.hpp, control/stepping_policies.hpp).

namespace poise {
namespace detail {

/// std::void_t of C++17, for detecting members in partial specializations.
template <typename...>
using void_t = void;

}  // namespace detail
}  // namespace poise
