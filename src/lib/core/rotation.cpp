#include "nightsky/core/rotation.hpp"

#include <erfa.h>

#include <cmath>

namespace nightsky {

Mat3 dcm_from_quat(const Quat& qin) {
  // C = ((q0^2 - v.v) I + 2 v v^T - 2 q0 [v x]) / |q|^2: every term is quadratic in q, so
  // dividing by the squared norm normalises q without a square root.
  const Vec4 q = qin.as_vec();
  const double q0 = q[0], q1 = q[1], q2 = q[2], q3 = q[3];
  const double s = 1.0 / q.squaredNorm();
  const double d = (q0 * q0 - q1 * q1 - q2 * q2 - q3 * q3) * s;
  const double t = 2.0 * s;
  Mat3 C;
  C << d + t * q1 * q1, t * (q1 * q2 + q0 * q3), t * (q1 * q3 - q0 * q2),  //
      t * (q1 * q2 - q0 * q3), d + t * q2 * q2, t * (q2 * q3 + q0 * q1),   //
      t * (q1 * q3 + q0 * q2), t * (q2 * q3 - q0 * q1), d + t * q3 * q3;
  return C;
}

Quat quat_from_dcm(const Mat3& C) {
  // Shepperd's method on C = (q0^2 - v.v) I + 2 v v^T - 2 q0 [v x]:
  //   C(1,2) - C(2,1) = 4 q0 q1 etc. (note the sign: passive convention).
  const double tr = C.trace();
  Vec4 q;
  const double d0 = tr, d1 = C(0, 0), d2 = C(1, 1), d3 = C(2, 2);
  if (d0 >= d1 && d0 >= d2 && d0 >= d3) {
    const double s = 2.0 * std::sqrt(1.0 + tr);  // 4 q0
    q << 0.25 * s, (C(1, 2) - C(2, 1)) / s, (C(2, 0) - C(0, 2)) / s, (C(0, 1) - C(1, 0)) / s;
  } else if (d1 >= d2 && d1 >= d3) {
    const double s = 2.0 * std::sqrt(1.0 + 2.0 * d1 - tr);  // 4 q1
    q << (C(1, 2) - C(2, 1)) / s, 0.25 * s, (C(0, 1) + C(1, 0)) / s, (C(0, 2) + C(2, 0)) / s;
  } else if (d2 >= d3) {
    const double s = 2.0 * std::sqrt(1.0 + 2.0 * d2 - tr);  // 4 q2
    q << (C(2, 0) - C(0, 2)) / s, (C(0, 1) + C(1, 0)) / s, 0.25 * s, (C(1, 2) + C(2, 1)) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + 2.0 * d3 - tr);  // 4 q3
    q << (C(0, 1) - C(1, 0)) / s, (C(0, 2) + C(2, 0)) / s, (C(1, 2) + C(2, 1)) / s, 0.25 * s;
  }
  if (q[0] < 0.0) q = -q;
  q.normalize();
  return {q[0], q[1], q[2], q[3]};
}

std::optional<QuatOrder> parse_quat_order(std::string_view s) {
  if (s == "scalar-first") return QuatOrder::scalar_first;
  if (s == "scalar-last") return QuatOrder::scalar_last;
  return std::nullopt;
}

std::optional<QuatDirection> parse_quat_direction(std::string_view s) {
  if (s == "inertial-to-body") return QuatDirection::inertial_to_body;
  if (s == "body-to-inertial") return QuatDirection::body_to_inertial;
  return std::nullopt;
}

std::optional<InertialFrame> parse_inertial_frame(std::string_view s) {
  if (s == "gcrs") return InertialFrame::gcrs;
  if (s == "j2000") return InertialFrame::j2000;
  return std::nullopt;
}

std::string to_string(InertialFrame f) {
  return f == InertialFrame::gcrs ? "gcrs" : "j2000";
}

const Mat3& frame_bias_j2000_gcrs() {
  static const Mat3 B = [] {
    double rb[3][3], rp[3][3], rbp[3][3];
    eraBp06(2451545.0, 0.0, rb, rp, rbp);  // the bias part is constant
    Mat3 m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m(i, j) = rb[i][j];
    return m;
  }();
  return B;
}

std::string to_string(QuatOrder o) {
  return o == QuatOrder::scalar_first ? "scalar-first" : "scalar-last";
}
std::string to_string(QuatDirection d) {
  return d == QuatDirection::inertial_to_body ? "inertial-to-body" : "body-to-inertial";
}

std::optional<Mat3> tracker_to_C_body_gcrs(const std::array<double, 4>& raw,
                                           const TrackerConvention& conv) {
  for (double x : raw)
    if (!std::isfinite(x)) return std::nullopt;
  const Quat q = conv.order == QuatOrder::scalar_first ? Quat{raw[0], raw[1], raw[2], raw[3]}
                                                       : Quat{raw[3], raw[0], raw[1], raw[2]};
  const double n = q.as_vec().norm();
  if (!(std::abs(n - 1.0) <= kUnitQuatTolerance)) return std::nullopt;
  const Mat3 C = dcm_from_quat(q);
  const Mat3 C_body_inertial =
      conv.direction == QuatDirection::inertial_to_body ? C : Mat3(C.transpose());
  // C_body_gcrs = C_body_j2000 * C_j2000_gcrs.
  return conv.frame == InertialFrame::j2000 ? Mat3(C_body_inertial * frame_bias_j2000_gcrs())
                                            : C_body_inertial;
}

std::array<double, 4> C_body_gcrs_to_tracker(const Mat3& C_body_gcrs,
                                             const TrackerConvention& conv) {
  const Mat3 C_body_inertial = conv.frame == InertialFrame::j2000
                                   ? Mat3(C_body_gcrs * frame_bias_j2000_gcrs().transpose())
                                   : C_body_gcrs;
  const Mat3 C = conv.direction == QuatDirection::inertial_to_body
                     ? C_body_inertial
                     : Mat3(C_body_inertial.transpose());
  const Quat q = quat_from_dcm(C);
  if (conv.order == QuatOrder::scalar_first) return {q.q0, q.q1, q.q2, q.q3};
  return {q.q1, q.q2, q.q3, q.q0};
}

}  // namespace nightsky
