#include "nightsky/earth/aberration.hpp"

#include "nightsky/core/floor_div.hpp"

#include <erfa.h>
#include <erfam.h>

#include <cmath>

namespace nightsky {

std::optional<AberrationMode> parse_aberration_mode(const std::string& s) {
  if (s == "annual") return AberrationMode::annual;
  if (s == "none") return AberrationMode::none;
  return std::nullopt;
}

std::string to_string(AberrationMode m) {
  return m == AberrationMode::annual ? "annual" : "none";
}

namespace {
constexpr std::int64_t kNodeIntervalNs = 3600 * kNsPerSecond;

}  // namespace

AberrationState AnnualAberration::state_full(UtcNs t) const {
  // TDB ~ TT to < 2 ms: irrelevant for a velocity (method.md 5; eraApcg takes TDB likewise).
  const JulianDate tt = ts_.tt(t);
  double pvh[2][3];
  double pvb[2][3];
  eraEpv00(tt.jd1, tt.jd2, pvh, pvb);
  // As eraApcs does for a geocentric observer: v = barycentric velocity in units of c.
  AberrationState s{};
  const double r = std::sqrt(pvh[0][0] * pvh[0][0] + pvh[0][1] * pvh[0][1] + pvh[0][2] * pvh[0][2]);
  s.sun_dist_au = r;
  for (int i = 0; i < 3; ++i) s.v_over_c[i] = pvb[1][i] * (ERFA_DAU / ERFA_DAYSEC) / ERFA_CMPS;
  s.bm1 = std::sqrt(1.0 - s.v_over_c.squaredNorm());
  return s;
}

AberrationState AnnualAberration::node(std::int64_t k) const {
  return state_full(UtcNs{k * kNodeIntervalNs});
}

AberrationState AnnualAberration::state(UtcNs t) {
  const std::int64_t k = floor_div(t.ns, kNodeIntervalNs);
  if (k != node_k_) {
    a_ = (k == node_k_ + 1) ? b_ : node(k);
    b_ = node(k + 1);
    node_k_ = k;
  }
  const double f =
      static_cast<double>(t.ns - k * kNodeIntervalNs) / static_cast<double>(kNodeIntervalNs);
  AberrationState s{};
  s.v_over_c = a_.v_over_c + f * (b_.v_over_c - a_.v_over_c);
  s.sun_dist_au = a_.sun_dist_au + f * (b_.sun_dist_au - a_.sun_dist_au);
  // sqrt(1 - |v|^2) ~ 1 - 5e-9 moves by ~1e-13 in an hour: interpolated like the rest (its
  // curvature between the nodes is ~1e-22), not a square root per sample.
  s.bm1 = a_.bm1 + f * (b_.bm1 - a_.bm1);
  return s;
}

Vec3 AnnualAberration::apply(const Vec3& p, const AberrationState& s) {
  double pnat[3] = {p.x(), p.y(), p.z()};
  double v[3] = {s.v_over_c.x(), s.v_over_c.y(), s.v_over_c.z()};
  double ppr[3];
  eraAb(pnat, v, s.sun_dist_au, s.bm1, ppr);  // a unit vector (eraAb normalises it)
  return Vec3(ppr[0], ppr[1], ppr[2]);
}

Vec3 AnnualAberration::unapply(const Vec3& p_apparent, const AberrationState& s) {
  Vec3 p = p_apparent;
  for (int i = 0; i < 4; ++i) p = (p - (apply(p, s) - p_apparent)).normalized();
  return p;
}

Mat3 AnnualAberration::boresight_rotation(const Vec3& b, const AberrationState& s) {
  const Vec3 b_ab = apply(b, s);
  // The minimal rotation taking unit a = b to unit b_ab (Rodrigues, no trigonometry):
  //   R = I + [v x] + [v x]^2 / (1 + c),  v = a x b_ab, c = a . b_ab,
  // exact for any angle below 180 degrees (here ~20").
  const Vec3 v = b.cross(b_ab);
  const double c = b.dot(b_ab);
  const Mat3 K = skew(v);
  return Mat3::Identity() + K + (K * K) / (1.0 + c);
}

Mat3 AnnualAberration::correct(const Mat3& C_body_gcrs_reported, UtcNs t) {
  return correct(C_body_gcrs_reported, state(t));
}

Mat3 AnnualAberration::correct(const Mat3& C_body_gcrs_reported, const AberrationState& s) {
  // C delta^T with delta = boresight_rotation(): row r of the result is delta r, and
  // delta r = r + v x r + v x (v x r) / (1 + c) -- two cross products a row instead of forming
  // delta and a matrix product.
  const Vec3 b = C_body_gcrs_reported.row(2).transpose();
  const Vec3 b_ab = apply(b, s);
  const Vec3 v = b.cross(b_ab);
  const double k = 1.0 / (1.0 + b.dot(b_ab));
  Mat3 out;
  for (Eigen::Index r = 0; r < 3; ++r) {
    const Vec3 row = C_body_gcrs_reported.row(r).transpose();
    const Vec3 vr = v.cross(row);
    out.row(r) = (row + vr + k * v.cross(vr)).transpose();
  }
  return out;
}

Mat3 AnnualAberration::inject(const Mat3& C_body_gcrs_true, UtcNs t) {
  return inject(C_body_gcrs_true, state(t));
}

Mat3 AnnualAberration::inject(const Mat3& C_body_gcrs_true, const AberrationState& s) {
  const Vec3 b_true = C_body_gcrs_true.row(2).transpose();
  const Vec3 b_cat = unapply(b_true, s);
  const Mat3 delta = boresight_rotation(b_cat, s);  // b_cat -> b_true
  return C_body_gcrs_true * delta;
}

}  // namespace nightsky
