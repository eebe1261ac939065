// The dates nightsky handles: from 1970-01-01 to 2200-01-01 UTC (exclusive). Nanoseconds since
// 1970 in an int64 (UtcNs, time.hpp) reach only 2262-04-11: a clock in 2263 wrapped to 1678 and
// named a session 1678-06-12. No star-tracker night is outside this span, so a date outside it
// is refused, never wrapped: parse_utc_iso (time.hpp) does not parse one, and nightskyd begins
// no session while the system clock reads one.
#pragma once

#include "nightsky/core/layer.hpp"

#include <cstdint>
#include <optional>
#include <string>

namespace nightsky {

inline constexpr std::int64_t kFirstSupportedUnixS = 0;
inline constexpr std::int64_t kEndSupportedUnixS = 7'258'118'400;  ///< 2200-01-01T00:00:00Z
inline constexpr const char* kSupportedDates = "1970-01-01 to 2200-01-01 UTC";

/// The proleptic Gregorian year of `unix_s` (any int64 seconds, no overflow).
long long utc_year_of(std::int64_t unix_s);

/// Nothing when `unix_s` is within the supported span; else what to tell the user, e.g.
/// "year 2263 is outside the dates nightsky handles (1970-01-01 to 2200-01-01 UTC)".
std::optional<std::string> unsupported_date(std::int64_t unix_s);

}  // namespace nightsky
