// UTC (POSIX ns) -> the two-part Julian dates ERFA takes, for TT and UT1 (method.md section 2).
// Leap seconds come from ERFA's eraDat (cached per UTC day, since TAI-UTC only changes at 0h UTC).
//
// UT1 runs smoothly through a leap second while UTC is held back, so the configured DUT1 is
// UT1 - UTC at a reference instant, the first sample (method.md section 2), and after it UT1 - TAI
// is held constant:  UT1(t) = UTC(t) + DUT1 + [TAI-UTC](t) - [TAI-UTC](t_ref). The reference is
// the first instant ut1() is asked for (the pipeline asks in time order, from the first sample,
// live and in replay alike), unless set_reference() names it. On a night without a leap second
// the formula is UTC + DUT1, bit for bit.
//
// Time tags are POSIX (CLOCK_REALTIME), which cannot name 23:59:60: Linux, when a leap second is
// inserted (STA_INS), reports that second as a repeat of 23:59:59 (the tag steps back by 1 s, with
// TIME_OOP). A tag that steps back within the last second of a day that ends with an inserted leap
// second is therefore taken as the leap second itself (one more second of TAI) until the tags
// leave that second. This needs the samples in time order (as the pipeline feeds them) and at
// least two in that second; a single sample tagged in the repeated second is ambiguous from its
// tag alone and is taken as 23:59:59 (1 s of UT1 = 15" about the pole, for that sample only).
// TT is not affected: a 1 s error in TT moves precession-nutation by < 1 micro-arcsecond.
#pragma once

#include "nightsky/earth/layer.hpp"

#include <cstdint>
#include <optional>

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
  /// UT1 = UTC + DUT1 + leap seconds since the reference (see above). The first call fixes the
  /// reference unless set_reference() did; calls are expected in time order. Not thread-safe.
  JulianDate ut1(UtcNs t) const;
  /// TAI - UTC in seconds for the UTC day of t (eraDat).
  double tai_minus_utc_s(UtcNs t) const;
  double dut1_s() const { return dut1_s_; }

  /// Names the instant at which DUT1 = UT1 - UTC (instead of the first ut1() query).
  void set_reference(UtcNs t);
  std::optional<UtcNs> reference() const { return ref_; }

 private:
  /// 1 while the tags repeat the last second of a day ending with an inserted leap second.
  double leap_second_in_progress(UtcNs t) const;

  double dut1_s_;
  mutable std::int64_t cached_day_ = INT64_MIN;  ///< POSIX day number of cached_dat_s_
  mutable double cached_dat_s_ = 0.0;
  mutable double cached_next_dat_s_ = 0.0;  ///< TAI - UTC of the following day
  mutable std::optional<UtcNs> ref_;
  mutable double ref_tai_minus_utc_s_ = 0.0;  ///< TAI - UTC at ref_ (incl. a leap in progress)
  mutable std::int64_t last_ut1_ns_ = INT64_MIN;
  mutable bool repeating_ = false;
};

}  // namespace nightsky
