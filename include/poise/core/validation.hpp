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
    for (std::size_t i = 0; i < other.size(); ++i) add(other[i].field, other[i].reason);
  }
  /// True when some issue names exactly this field.
  bool mentions(const char* field) const noexcept {
    for (std::size_t i = 0; i < size(); ++i) {
      const char* a = issues_[i].field;
      const char* b = field;
      while (*a != '\0' && *a == *b) { ++a; ++b; }
      if (*a == *b) return true;
    }
    return false;
  }
  /// Human-readable text, one "field: reason" per line (allocates; not for the hot path).
  std::string to_string() const {
    std::string s;
    for (std::size_t i = 0; i < size(); ++i) {
      s += issues_[i].field;
      s += ": ";
      s += issues_[i].reason;
      s += '\n';
    }
    return s;
  }

 private:
  ValidationIssue issues_[capacity]{};
  std::size_t count_ = 0;
};

}  // namespace poise
