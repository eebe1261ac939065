#include "nightsky/core/time.hpp"

#include "nightsky/core/date_range.hpp"
#include "nightsky/core/floor_div.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>

namespace nightsky {

std::string format_utc_iso(UtcNs t) {
  using namespace std::chrono;
  const std::int64_t day = floor_div(t.ns, 86400 * kNsPerSecond);
  const std::int64_t in_day_ns = t.ns - day * 86400 * kNsPerSecond;
  const year_month_day ymd{sys_days{days{day}}};
  const std::int64_t secs = in_day_ns / kNsPerSecond;
  const std::int64_t ms = (in_day_ns % kNsPerSecond) / 1'000'000;
  char buf[40];
  std::snprintf(buf, sizeof buf, "%04d-%02u-%02uT%02lld:%02lld:%02lld.%03lldZ",
                static_cast<int>(ymd.year()), static_cast<unsigned>(ymd.month()),
                static_cast<unsigned>(ymd.day()), static_cast<long long>(secs / 3600),
                static_cast<long long>((secs / 60) % 60), static_cast<long long>(secs % 60),
                static_cast<long long>(ms));
  return buf;
}

long long utc_year_of(std::int64_t unix_s) {
  using namespace std::chrono;
  // Clamped to +-8000 years, where std::chrono::year still holds it.
  const std::int64_t d =
      std::clamp<std::int64_t>(floor_div(unix_s, std::int64_t{86400}), -3'650'000, 2'200'000);
  const year_month_day ymd{sys_days{days{d}}};
  return static_cast<int>(ymd.year());
}

std::optional<std::string> unsupported_date(std::int64_t unix_s) {
  if (unix_s >= kFirstSupportedUnixS && unix_s < kEndSupportedUnixS) return std::nullopt;
  return "year " + std::to_string(utc_year_of(unix_s)) +
         " is outside the dates nightsky handles (" + kSupportedDates + ")";
}

std::optional<UtcNs> parse_utc_iso(std::string_view s) {
  using namespace std::chrono;
  auto num = [&](std::size_t pos, std::size_t len) -> std::optional<int> {
    if (pos + len > s.size()) return std::nullopt;
    int v = 0;
    for (std::size_t i = pos; i < pos + len; ++i) {
      if (!std::isdigit(static_cast<unsigned char>(s[i]))) return std::nullopt;
      v = v * 10 + (s[i] - '0');
    }
    return v;
  };
  if (s.size() < 19 || s[4] != '-' || s[7] != '-' || (s[10] != 'T' && s[10] != ' ') ||
      s[13] != ':' || s[16] != ':')
    return std::nullopt;
  const auto Y = num(0, 4), M = num(5, 2), D = num(8, 2), h = num(11, 2), m = num(14, 2),
             sec = num(17, 2);
  if (!Y || !M || !D || !h || !m || !sec) return std::nullopt;
  const year_month_day ymd{year{*Y}, month{static_cast<unsigned>(*M)},
                           day{static_cast<unsigned>(*D)}};
  if (!ymd.ok() || *h > 23 || *m > 59 || *sec > 59) return std::nullopt;
  if (*Y < 1970 || *Y >= 2200) return std::nullopt;  // kSupportedDates
  std::size_t pos = 19;
  std::int64_t frac_ns = 0;
  if (pos < s.size() && s[pos] == '.') {
    ++pos;
    std::int64_t scale = 100'000'000;
    const std::size_t start = pos;
    while (pos < s.size() && std::isdigit(static_cast<unsigned char>(s[pos]))) {
      frac_ns += (s[pos] - '0') * scale;
      scale /= 10;
      ++pos;
    }
    if (pos == start) return std::nullopt;
  }
  if (pos < s.size() && s[pos] == 'Z') ++pos;
  if (pos != s.size()) return std::nullopt;
  const std::int64_t d = sys_days{ymd}.time_since_epoch().count();
  return UtcNs{((d * 24 + *h) * 60 + *m) * 60 * kNsPerSecond + *sec * kNsPerSecond + frac_ns};
}

}  // namespace nightsky
