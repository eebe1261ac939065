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

namespace {
double dat_of_day(std::int64_t day) {
  using namespace std::chrono;
  const year_month_day ymd{sys_days{days{day}}};
  double dat = 0.0;
  // Status > 0 is "dubious year" (beyond the table's horizon): the last known value is used,
  // which is what ERFA returns. Status < 0 is a bug (bad calendar date).
  const int status = eraDat(static_cast<int>(ymd.year()), static_cast<int>(unsigned(ymd.month())),
                            static_cast<int>(unsigned(ymd.day())), 0.0, &dat);
  if (status < 0) throw std::logic_error("eraDat rejected a calendar date");
  return dat;
}
}  // namespace

double TimeScales::tai_minus_utc_s(UtcNs t) const {
  const std::int64_t day = posix_day(t);
  if (day != cached_day_) {
    cached_dat_s_ = dat_of_day(day);
    cached_next_dat_s_ = dat_of_day(day + 1);
    cached_day_ = day;
  }
  return cached_dat_s_;
}

double TimeScales::leap_second_in_progress(UtcNs t) const {
  const std::int64_t day_end = (posix_day(t) + 1) * kNsPerDay;
  const std::int64_t last_second = day_end - kNsPerSecond;
  // Called for a day that ends with an inserted leap second (after tai_minus_utc_s(t)).
  if (t.ns < last_second) {
    repeating_ = false;
  } else if (last_ut1_ns_ >= last_second && last_ut1_ns_ < day_end) {
    if (t.ns < last_ut1_ns_) repeating_ = true;  // the tag stepped back: 23:59:60
  } else {
    repeating_ = false;  // entering the last second: 23:59:59
  }
  last_ut1_ns_ = t.ns;
  return repeating_ ? 1.0 : 0.0;
}

void TimeScales::set_reference(UtcNs t) {
  ref_ = t;
  // The reference's own TAI - UTC; a reference inside the repeated second is taken as 23:59:59.
  ref_tai_minus_utc_s_ = tai_minus_utc_s(t);
}

JulianDate TimeScales::tt(UtcNs t) const {
  JulianDate d = utc(t);
  d.jd2 += (tai_minus_utc_s(t) + ERFA_TTMTAI) / ERFA_DAYSEC;
  return d;
}

JulianDate TimeScales::ut1(UtcNs t) const {
  JulianDate d = utc(t);
  double tai_minus_tag = tai_minus_utc_s(t);
  // Only a day that ends with an inserted leap second needs the repeated-second watch.
  if (cached_next_dat_s_ - cached_dat_s_ > 0.5) tai_minus_tag += leap_second_in_progress(t);
  if (!ref_) {
    ref_ = t;
    ref_tai_minus_utc_s_ = tai_minus_tag;
  }
  // UT1 - TAI held at its value at the reference (method.md section 2).
  const double leaps = tai_minus_tag - ref_tai_minus_utc_s_;
  d.jd2 += (leaps == 0.0 ? dut1_s_ : dut1_s_ + leaps) / ERFA_DAYSEC;
  return d;
}

}  // namespace nightsky
