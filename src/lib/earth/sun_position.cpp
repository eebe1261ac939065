#include "nightsky/earth/sun_position.hpp"

#include <erfa.h>
#include <erfam.h>

#include <algorithm>
#include <cmath>

#include "nightsky/earth/aberration.hpp"

namespace nightsky {

namespace {
// Precession-nutation interpolated over an hour instead of the samples' 10 min: its error is then
// < 0.01" (the largest short-period nutation term, 13.7 d, bends by (2 pi h / 13.7 d)^2 / 8 of its
// 0.2" over an hour), and a Sun evaluation every minute needs eraC2i06a once an hour.
EarthConfig hourly_nodes(EarthConfig cfg) {
  cfg.bpn_node_interval_s = 3600.0;
  return cfg;
}
}  // namespace

SunPosition::SunPosition(const EarthConfig& cfg) : eo_(hourly_nodes(cfg)) {}

Vec3 SunPosition::direction_gcrs(UtcNs t) const {
  // TDB ~ TT to < 2 ms (as aberration.cpp): 2 ms moves the Sun by 1e-7 deg.
  const JulianDate tt = eo_.time_scales().tt(t);
  double pvh[2][3];
  double pvb[2][3];
  eraEpv00(tt.jd1, tt.jd2, pvh, pvb);
  const Vec3 earth_helio(pvh[0][0], pvh[0][1], pvh[0][2]);
  AberrationState s{};
  s.sun_dist_au = earth_helio.norm();
  for (int i = 0; i < 3; ++i) s.v_over_c[i] = pvb[1][i] * (ERFA_DAU / ERFA_DAYSEC) / ERFA_CMPS;
  s.bm1 = std::sqrt(1.0 - s.v_over_c.squaredNorm());
  return AnnualAberration::apply(-earth_helio / s.sun_dist_au, s);
}

double SunPosition::altitude_rad(UtcNs t, double latitude_rad, double longitude_rad) {
  ++evaluations_;
  const Vec3 s_itrs = eo_.C_itrs_gcrs(t) * direction_gcrs(t);
  const double c = std::cos(latitude_rad);
  const Vec3 up(c * std::cos(longitude_rad), c * std::sin(longitude_rad), std::sin(latitude_rad));
  return std::asin(std::clamp(up.dot(s_itrs), -1.0, 1.0));
}

}  // namespace nightsky
