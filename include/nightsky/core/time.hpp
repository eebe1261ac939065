// Time tags. A sample's time is a UTC instant in integer nanoseconds since 1970-01-01T00:00:00
// UTC, POSIX count (leap seconds not counted, exactly as CLOCK_REALTIME): method.md section 2,
// capture-format.md. Other time scales (TT, UT1) are derived with ERFA in earth/time_scales.hpp.
#pragma once

#include "nightsky/core/layer.hpp"

#include <compare>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace nightsky {

/// A UTC instant as POSIX nanoseconds (CLOCK_REALTIME). Distinct from any other clock's type.
struct UtcNs {
  std::int64_t ns = 0;  ///< nanoseconds since 1970-01-01T00:00:00 UTC, POSIX count
  friend constexpr auto operator<=>(const UtcNs&, const UtcNs&) = default;
};

inline constexpr std::int64_t kNsPerSecond = 1'000'000'000;

/// Seconds from a to b (b - a), double; exact to 1 ns for spans below ~100 days.
constexpr double seconds_between(UtcNs a, UtcNs b) {
  return static_cast<double>(b.ns - a.ns) * 1e-9;
}

/// ISO 8601 with milliseconds and Z, e.g. "2026-12-18T19:00:00.001Z" (truncated, not rounded).
std::string format_utc_iso(UtcNs t);

/// Parses "YYYY-MM-DDTHH:MM:SS[.fff...][Z]" (UTC). nullopt when malformed.
std::optional<UtcNs> parse_utc_iso(std::string_view text);

}  // namespace nightsky
