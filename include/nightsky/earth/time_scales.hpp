// UTC (POSIX ns) -> the two-part Julian dates ERFA takes, for TT and UT1 (method.md section 2).
// Leap seconds come from ERFA's eraDat (cached per UTC day, since TAI-UTC only changes at 0h UTC);
// DUT1 = UT1 - UTC is configuration (default 0: constant over a night, irrelevant to the result).
#pragma once

#include "nightsky/earth/layer.hpp"

#include <cstdint>

#include "nightsky/core/time.hpp"

namespace nightsky {

/// A Julian date split as ERFA wants it: jd1 + jd2 (jd1 = the day's JD at 0h, jd2 = fraction).
struct JulianDate {
  double jd1 = 0.0;
  double jd2 = 0.0;
};

class TimeScales {
 public:
  explicit TimeScales(double dut1_s = 0.0) : dut1_s_(dut1_s) {}

  /// UTC as ERFA's quasi Julian date (POSIX day + fraction of 86400 s).
  static JulianDate utc(UtcNs t);
  /// TT = UTC + (TAI - UTC) + 32.184 s.
  JulianDate tt(UtcNs t) const;
  /// UT1 = UTC + DUT1.
  JulianDate ut1(UtcNs t) const;
  /// TAI - UTC in seconds for the UTC day of t (eraDat).
  double tai_minus_utc_s(UtcNs t) const;
  double dut1_s() const { return dut1_s_; }

 private:
  double dut1_s_;
  mutable std::int64_t cached_day_ = INT64_MIN;  ///< POSIX day number of cached_dat_s_
  mutable double cached_dat_s_ = 0.0;
};

}  // namespace nightsky
