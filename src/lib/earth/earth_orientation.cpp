#include "nightsky/earth/earth_orientation.hpp"

#include "nightsky/core/floor_div.hpp"

#include <erfa.h>
#include <erfam.h>

#include <cmath>
#include <numbers>

#include "nightsky/core/units.hpp"

namespace nightsky {

namespace {
Mat3 from_erfa(const double r[3][3]) {
  Mat3 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r[i][j];
  return m;
}

}  // namespace

EarthOrientation::EarthOrientation(const EarthConfig& cfg)
    : ts_(cfg.dut1_s),
      node_interval_ns_(static_cast<std::int64_t>(std::llround(cfg.bpn_node_interval_s * 1e9))) {
  if (node_interval_ns_ <= 0) node_interval_ns_ = 600 * kNsPerSecond;
  // s' (TIO locator) is -47 uas per century: over any decade it moves by < 5 uas, so one value
  // (at 2026.0) serves; W is then a constant matrix.
  const double sp = eraSp00(2451545.0, 26.0 * 365.25);
  double rpom[3][3];
  eraPom00(arcsec_to_rad(cfg.xp_arcsec), arcsec_to_rad(cfg.yp_arcsec), sp, rpom);
  W_ = from_erfa(rpom);
}

double EarthOrientation::era_rad(UtcNs t) const {
  const double d_rad = era_increment(t);
  double era = era_ref_rad_ + d_rad;
  if (era >= ERFA_D2PI) era -= ERFA_D2PI;
  return era;
}

double EarthOrientation::era_increment(UtcNs t) const {
  const JulianDate u = ts_.ut1(t);
  // The reference is on a fixed grid of the UT1 day (jd2 = k * span), so the result does not
  // depend on the order or the set of queries (live == replay). Within a cell jd2 - jd2_ref is
  // exact (Sterbenz: jd2_ref <= jd2 < 2 jd2_ref, or jd2_ref = 0), and so is, to < 1e-17 rad,
  // the increment.
  const double k = std::floor(u.jd2 / kEraReferenceSpanDays);
  if (era_ref_rad_ < 0.0 || u.jd1 != era_ref_jd1_ || k != era_ref_k_) {
    era_ref_jd1_ = u.jd1;
    era_ref_k_ = k;
    era_ref_jd2_ = k * kEraReferenceSpanDays;
    era_ref_rad_ = eraEra00(u.jd1, era_ref_jd2_);
    era_ref_sin_ = std::sin(era_ref_rad_);
    era_ref_cos_ = std::cos(era_ref_rad_);
  }
  // dERA/dUT1 = 2 pi * 1.00273781191135448 per day (eraEra00: 2 pi (f + 0.7790572732640 +
  // 0.00273781191135448 Tu), f the fractional part of the date).
  constexpr double kEraRadPerDay = 2.0 * std::numbers::pi * 1.00273781191135448;
  return kEraRadPerDay * (u.jd2 - era_ref_jd2_);
}

double EarthOrientation::era_rad_erfa(UtcNs t) const {
  const JulianDate u = ts_.ut1(t);
  return eraEra00(u.jd1, u.jd2);
}

Mat3 EarthOrientation::C_cirs_gcrs_full(UtcNs t) const {
  const JulianDate tt = ts_.tt(t);
  double rc2i[3][3];
  eraC2i06a(tt.jd1, tt.jd2, rc2i);
  return from_erfa(rc2i);
}

Mat3 EarthOrientation::C_itrs_gcrs_full(UtcNs t) const {
  const JulianDate tt = ts_.tt(t);
  const JulianDate ut = ts_.ut1(t);
  double rc2i[3][3];
  eraC2i06a(tt.jd1, tt.jd2, rc2i);
  const double era = eraEra00(ut.jd1, ut.jd2);
  double rpom[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rpom[i][j] = W_(i, j);
  double rc2t[3][3];
  eraC2tcio(rc2i, era, rpom, rc2t);
  return from_erfa(rc2t);
}

Mat3 EarthOrientation::node(std::int64_t k) {
  return C_cirs_gcrs_full(UtcNs{k * node_interval_ns_});
}

Mat3 EarthOrientation::C_cirs_gcrs(UtcNs t) {
  const std::int64_t k = floor_div(t.ns, node_interval_ns_);
  if (k != node_k_) {
    if (k == node_k_ + 1) {
      node_a_ = node_b_;
    } else {
      node_a_ = node(k);
    }
    node_b_ = node(k + 1);
    node_k_ = k;
  }
  const double f =
      static_cast<double>(t.ns - k * node_interval_ns_) / static_cast<double>(node_interval_ns_);
  // Linear interpolation of the matrix: the rotation between nodes is < 2 mas, so the result is
  // orthonormal to < 1e-17 and within 0.01 mas of eraC2i06a (see tests/unit/earth).
  return node_a_ + f * (node_b_ - node_a_);
}

Mat3 EarthOrientation::C_body_itrs(const Mat3& C_body_cirs, UtcNs t) const {
  // C_body_cirs (W R3(ERA))^T = (C_body_cirs R3(ERA)^T) W^T; R3^T mixes two columns only.
  double s = 0.0, c = 1.0;
  era_sin_cos(t, s, c);
  Mat3 tirs;
  tirs.col(0) = c * C_body_cirs.col(0) + s * C_body_cirs.col(1);
  tirs.col(1) = c * C_body_cirs.col(1) - s * C_body_cirs.col(0);
  tirs.col(2) = C_body_cirs.col(2);
  return tirs * W_.transpose();
}

Mat3 EarthOrientation::C_itrs_cirs(UtcNs t) const {
  double s = 0.0, c = 1.0;
  era_sin_cos(t, s, c);
  return W_ * rot_z_passive(s, c);
}

void EarthOrientation::era_sin_cos(UtcNs t, double& s, double& c) const {
  // From the reference's sine and cosine and the increment d (0 <= d < 0.064 rad, the
  // span of a reference cell) by the angle-addition formulas, sin d and cos d by their series
  // (first omitted terms d^11/11! < 2e-21 and d^12/12! < 1e-23): no sincos per sample.
  const double d = era_increment(t);
  const double d2 = d * d;
  const double sd =
      d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0))));
  const double cd =
      1.0 -
      d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0 * (1.0 - d2 / 90.0))));
  s = era_ref_sin_ * cd + era_ref_cos_ * sd;
  c = era_ref_cos_ * cd - era_ref_sin_ * sd;
}

Mat3 EarthOrientation::C_itrs_gcrs(UtcNs t) {
  return C_itrs_cirs(t) * C_cirs_gcrs(t);
}

}  // namespace nightsky
