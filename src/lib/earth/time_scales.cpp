#include "nightsky/earth/time_scales.hpp"

#include "nightsky/core/floor_div.hpp"

#include <erfa.h>
#include <erfam.h>

#include <chrono>
#include <stdexcept>

namespace nightsky {

namespace {
constexpr std::int64_t kNsPerDay = 86400 * kNsPerSecond;
constexpr double kJdUnixEpoch = 2440587.5;  ///< JD of 1970-01-01T00:00:00 UTC

std::int64_t posix_day(UtcNs t) {
  return floor_div(t.ns, kNsPerDay);
}
}  // namespace

JulianDate TimeScales::utc(UtcNs t) {
  const std::int64_t day = posix_day(t);
  const std::int64_t in_day_ns = t.ns - day * kNsPerDay;
  return {kJdUnixEpoch + static_cast<double>(day), static_cast<double>(in_day_ns) / 86400e9};
}

double TimeScales::tai_minus_utc_s(UtcNs t) const {
  const std::int64_t day = posix_day(t);
  if (day != cached_day_) {
    using namespace std::chrono;
    const year_month_day ymd{sys_days{days{day}}};
    double dat = 0.0;
    // Status > 0 is "dubious year" (beyond the table's horizon): the last known value is used,
    // which is what ERFA returns. Status < 0 is a bug (bad calendar date).
    const int status = eraDat(static_cast<int>(ymd.year()), static_cast<int>(unsigned(ymd.month())),
                              static_cast<int>(unsigned(ymd.day())), 0.0, &dat);
    if (status < 0) throw std::logic_error("eraDat rejected a calendar date");
    cached_day_ = day;
    cached_dat_s_ = dat;
  }
  return cached_dat_s_;
}

JulianDate TimeScales::tt(UtcNs t) const {
  JulianDate d = utc(t);
  d.jd2 += (tai_minus_utc_s(t) + ERFA_TTMTAI) / ERFA_DAYSEC;
  return d;
}

JulianDate TimeScales::ut1(UtcNs t) const {
  JulianDate d = utc(t);
  d.jd2 += dut1_s_ / ERFA_DAYSEC;
  return d;
}

}  // namespace nightsky
