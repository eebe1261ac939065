// Floor division of signed integers (rounds toward minus infinity), for mapping nanosecond
// instants before or after the epoch onto days and cache nodes.
#pragma once

#include "nightsky/core/layer.hpp"

#include <cstdint>

namespace nightsky {

constexpr std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

}  // namespace nightsky
