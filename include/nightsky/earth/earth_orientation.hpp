// GCRS -> ITRS (IAU 2006/2000A, CIO based) as ERFA computes it (method.md section 3):
//     C_itrs_gcrs = W(xp, yp, s') * R3(ERA(UT1)) * C_cirs_gcrs(TT)
// C_cirs_gcrs (bias-precession-nutation, eraC2i06a) changes by < 1 mas per 10 min, so the cached
// path interpolates it linearly between nodes on a fixed grid (multiples of bpn_node_interval_s
// since the POSIX epoch, so the result does not depend on the order of queries: live == replay);
// its error is < 0.01 mas for the default 600 s (tests/unit/earth). The Earth rotation angle is
// exact for every sample: eraEra00 at a reference UT1 (a fixed grid: every 0.01 day of UT1),
// advanced from it at the ERA's defining rate, ERA being by definition linear in UT1 (IAU 2000
// resolution B1.8; IERS Conventions 2010 eq. 5.15, the formula of eraEra00): the two agree to the
// rounding of eraEra00 itself (< 1e-13 rad, tests/unit/earth), without its two fmod calls per
// sample. Polar motion W is constant over a night.
// UT1 follows TimeScales' leap-second rule (DUT1 at the first sample, UT1 - TAI constant after
// it; time_scales.hpp): every path that takes the ERA advances that state, so query in time order.
#pragma once

#include "nightsky/earth/layer.hpp"

#include <cstdint>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/earth/earth_config.hpp"
#include "nightsky/earth/time_scales.hpp"

namespace nightsky {

class EarthOrientation {
 public:
  explicit EarthOrientation(const EarthConfig& cfg = {});

  /// Earth rotation angle, rad, in [0, 2 pi): eraEra00 at the UT1 grid point (multiples of
  /// kEraReferenceSpanDays in the day) before t, advanced linearly (exact: ERA is linear in UT1).
  double era_rad(UtcNs t) const;
  /// eraEra00 itself, every call (the reference the tests compare era_rad() with).
  double era_rad_erfa(UtcNs t) const;

  /// The grid of era_rad()'s eraEra00 references, UT1 days: 0.01 d = 864 s, so the increment
  /// (< 0.063 rad) adds no rounding beyond eraEra00's own.
  static constexpr double kEraReferenceSpanDays = 0.01;

  /// Full computation, every term, every call (the "naive path"): eraC2i06a + eraEra00 + W.
  Mat3 C_cirs_gcrs_full(UtcNs t) const;
  Mat3 C_itrs_gcrs_full(UtcNs t) const;

  /// Cached path: interpolated C_cirs_gcrs, exact ERA. Not thread-safe (owns a cache).
  Mat3 C_cirs_gcrs(UtcNs t);
  Mat3 C_itrs_gcrs(UtcNs t);
  /// C_itrs_cirs = W * R3(ERA): ITRS from CIRS.
  Mat3 C_itrs_cirs(UtcNs t) const;
  /// C_body_cirs * C_itrs_cirs(t)^T, in fewer operations than forming C_itrs_cirs.
  Mat3 C_body_itrs(const Mat3& C_body_cirs, UtcNs t) const;

  const TimeScales& time_scales() const { return ts_; }

 private:
  Mat3 node(std::int64_t k);

  TimeScales ts_;
  Mat3 W_;  ///< polar motion, C_itrs_tirs (eraPom00; s' ~ 47 uas/century: taken at J2000+26 y)
  std::int64_t node_interval_ns_;
  std::int64_t node_k_ = INT64_MIN;  ///< cached nodes k and k+1
  Mat3 node_a_, node_b_;
  // era_rad()'s reference: the UT1 date (jd1 + jd2) of the last eraEra00 call and its result.
  mutable double era_ref_jd1_ = 0.0;
  mutable double era_ref_k_ = 0.0;  ///< the reference's cell: jd2_ref = k * kEraReferenceSpanDays
  mutable double era_ref_jd2_ = 0.0;
  mutable double era_ref_rad_ = -1.0;  ///< < 0: no reference yet
  mutable double era_ref_sin_ = 0.0, era_ref_cos_ = 1.0;
  /// ERA(t) - era_ref_rad_, with the reference moved to t's cell first when t has left it.
  double era_increment(UtcNs t) const;
  /// sin and cos of era_rad(t), from the reference's (no sincos per sample).
  void era_sin_cos(UtcNs t, double& s, double& c) const;
};

}  // namespace nightsky
