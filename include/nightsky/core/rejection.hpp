// Why a sample (one COMBINATION request) produced no accepted attitude: method.md section 7,
// stats-json.md `samples.rejected`. Every rejection is counted; none is silently dropped.
#pragma once

#include "nightsky/core/layer.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace nightsky {

enum class Rejection : std::uint8_t {
  crc,      ///< no complete valid reply, a CRC failure seen while the request was pending
  timeout,  ///< no complete reply, no CRC failure
  nack,     ///< the tracker answered with A clear (NACK)
  invalid,  ///< solution not flagged consistent, or quaternion non-finite / non-unit
  outlier,  ///< error magnitude above the gate relative to the fixed frame
  clock,    ///< time tag taken while the system clock was unsynchronised or too uncertain
};

inline constexpr std::size_t kRejectionCount = 6;
inline constexpr std::array<std::string_view, kRejectionCount> kRejectionNames = {
    "crc", "timeout", "nack", "invalid", "outlier", "clock"};

constexpr std::string_view to_string(Rejection r) {
  return kRejectionNames[static_cast<std::size_t>(r)];
}

/// Counters by reason, indexed by Rejection.
struct RejectionCounts {
  std::array<std::uint64_t, kRejectionCount> n{};
  void add(Rejection r) { ++n[static_cast<std::size_t>(r)]; }
  std::uint64_t operator[](Rejection r) const { return n[static_cast<std::size_t>(r)]; }
  std::uint64_t total() const {
    std::uint64_t s = 0;
    for (auto v : n) s += v;
    return s;
  }
};

}  // namespace nightsky
