// SPDX-License-Identifier: MIT
#pragma once

/// @file validation.hpp
/// Allocation-free report of configuration errors. Every configuration struct has a
/// `validate()` that returns one of these, listing each bad field by name.

#include <cstddef>
#include <string>

namespace poise {

/// One rejected configuration field.
struct ValidationIssue {
  const char* field = "";   ///< dotted name of the field, e.g. "gains.kd"
  const char* reason = "";  ///< what is wrong, e.g. "must be finite and >= 0"
  /// Where the field sits in an enclosing configuration, e.g. "double_support." (empty when
  /// `field` is already the full name): the full name is group + field.
  const char* group = "";
};

/// Fixed-capacity list of rejected fields (no heap allocation).
class ValidationReport {
 public:
  static constexpr std::size_t capacity = 32;

  /// True when no field was rejected.
  bool ok() const noexcept { return count_ == 0; }
  explicit operator bool() const noexcept { return ok(); }

  /// Number of rejected fields (at most `capacity` are stored; `overflowed()` says if more).
  std::size_t size() const noexcept { return count_ < capacity ? count_ : capacity; }
  bool overflowed() const noexcept { return count_ > capacity; }
  const ValidationIssue& operator[](std::size_t i) const noexcept { return issues_[i]; }

  /// Record a rejected field (both strings must outlive the report: use literals).
  void add(const char* field, const char* reason) noexcept {
    if (count_ < capacity) issues_[count_] = ValidationIssue{field, reason};
    ++count_;
  }
  /// Record `field` when `condition` is false.
  void require(bool condition, const char* field, const char* reason) noexcept {
    if (!condition) add(field, reason);
  }
  /// Append another report, prefixing nothing (fields are already fully named).
  void merge(const ValidationReport& other) noexcept {
    for (std::size_t i = 0; i < other.size(); ++i) append(other[i], other[i].group);
  }
  /// Append a sub-configuration's report, placing its fields in `group` (a literal such as
  /// "double_support."): its "law.kd" is then reported as "double_support.law.kd". Fields
  /// that already have a group keep it.
  void merge(const ValidationReport& other, const char* group) noexcept {
    for (std::size_t i = 0; i < other.size(); ++i) append(other[i], *other[i].group != '\0' ? other[i].group : group);
  }
  /// True when some issue names this field, by its full name (group + field) or by the
  /// field's own name within its configuration ("law.kd").
  bool mentions(const char* field) const noexcept {
    for (std::size_t i = 0; i < size(); ++i) {
      if (equals(issues_[i].field, field)) return true;
      const char* g = issues_[i].group;
      const char* b = field;
      while (*g != '\0' && *g == *b) { ++g; ++b; }
      if (*g == '\0' && *issues_[i].group != '\0' && equals(issues_[i].field, b)) return true;
    }
    return false;
  }
  /// Human-readable text, one "group.field: reason" per line (allocates; not for the hot path).
  std::string to_string() const {
    std::string s;
    for (std::size_t i = 0; i < size(); ++i) {
      s += issues_[i].group;
      s += issues_[i].field;
      s += ": ";
      s += issues_[i].reason;
      s += '\n';
    }
    return s;
  }

 private:
  void append(const ValidationIssue& issue, const char* group) noexcept {
    if (count_ < capacity) issues_[count_] = ValidationIssue{issue.field, issue.reason, group};
    ++count_;
  }
  static bool equals(const char* a, const char* b) noexcept {
    while (*a != '\0' && *a == *b) { ++a; ++b; }
    return *a == *b;
  }

  ValidationIssue issues_[capacity]{};
  std::size_t count_ = 0;
};

}  // namespace poise
