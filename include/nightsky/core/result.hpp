// Expected failures as values (style.md "Errors have three channels"): a small stand-in for
// C++23 std::expected, which the project's C++20 toolchain (GCC 12, clang 14) does not provide.
// Only the subset the project uses; swap for std::expected when the standard moves to C++23.
#pragma once

#include "nightsky/core/layer.hpp"

#include <cassert>
#include <type_traits>
#include <utility>
#include <variant>

namespace nightsky {

/// The error half of an Expected, so that `return Unexpected{e};` is unambiguous even when the
/// value and error types could convert into each other.
template <class E>
struct Unexpected {
  E error;
};
template <class E>
Unexpected(E) -> Unexpected<E>;

/// Either a value of T or an error of E. Accessing the wrong alternative is a bug (assertion).
template <class T, class E>
class [[nodiscard]] Expected {
 public:
  Expected(const T& value) : v_(std::in_place_index<0>, value) {}  // NOLINT: implicit by design
  Expected(T&& value) : v_(std::in_place_index<0>, std::move(value)) {}  // NOLINT
  template <class G>
  Expected(Unexpected<G> u) : v_(std::in_place_index<1>, std::move(u.error)) {}  // NOLINT

  bool has_value() const noexcept { return v_.index() == 0; }
  explicit operator bool() const noexcept { return has_value(); }

  T& value() & {
    assert(has_value());
    return *std::get_if<0>(&v_);
  }
  const T& value() const& {
    assert(has_value());
    return *std::get_if<0>(&v_);
  }
  T&& value() && {
    assert(has_value());
    return std::move(*std::get_if<0>(&v_));
  }
  E& error() & {
    assert(!has_value());
    return *std::get_if<1>(&v_);
  }
  const E& error() const& {
    assert(!has_value());
    return *std::get_if<1>(&v_);
  }
  E&& error() && {
    assert(!has_value());
    return std::move(*std::get_if<1>(&v_));
  }

  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<T, E> v_;
};

/// Success or an error: Expected<void, E>.
template <class E>
class [[nodiscard]] Expected<void, E> {
 public:
  Expected() = default;
  template <class G>
  Expected(Unexpected<G> u) : err_(std::move(u.error)), ok_(false) {}  // NOLINT

  bool has_value() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  const E& error() const& {
    assert(!ok_);
    return err_;
  }

 private:
  E err_{};
  bool ok_ = true;
};

}  // namespace nightsky
