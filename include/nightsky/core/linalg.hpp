// Fixed-size linear algebra aliases and SO(3) helpers used everywhere in nightsky.
//
// Rotations are passive direction-cosine matrices: C_b_a maps coordinates in frame a to frame b
// (v_b = C_b_a * v_a), so compositions chain visibly: C_c_a = C_c_b * C_b_a (method.md section 2).
#pragma once

#include "nightsky/core/layer.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace nightsky {

using Vec3 = Eigen::Matrix<double, 3, 1>;
using Mat3 = Eigen::Matrix<double, 3, 3>;
using Vec4 = Eigen::Matrix<double, 4, 1>;

/// Cross-product matrix [v x]: skew(v) * w == v.cross(w).
Mat3 skew(const Vec3& v);

/// Rotation matrix exp([phi x]) (Rodrigues), exact for every angle, well conditioned near 0.
Mat3 so3_exp(const Vec3& phi_rad);

/// Rotation vector phi with so3_exp(phi) == R, |phi| <= pi. Accurate to machine precision for
/// small angles (no acos of a number near 1): the angle comes from atan2(|axis|, trace term).
/// so3_log_general is its out-of-line part, for any angle.
Vec3 so3_log_general(const Mat3& R);
inline Vec3 so3_log(const Mat3& R) {
  // Axis vector w = 2 sin(theta) * u from the antisymmetric part; cos from the trace.
  const Vec3 w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double ww = w.squaredNorm();  // 4 sin^2(theta)
  if (ww < 4e-6 && R.trace() > 1.0) {
    // The per-sample case, inline: theta / sin(theta) = asin(s)/s by its series in
    // s = sin(theta) < 1e-3 (q = s^2 = |w|^2 / 4): the first omitted term is 35 s^8 / 1152
    // < 1e-25 -- exact, with neither atan2 nor a square root.
    const double q = 0.25 * ww;
    return 0.5 * (1.0 + q * (1.0 / 6.0 + q * (3.0 / 40.0 + q * (5.0 / 112.0)))) * w;
  }
  return so3_log_general(R);
}

/// Nearest rotation matrix to A in the Frobenius sense (orthogonal polar factor with det +1):
/// A = U S V^T, R = U diag(1, 1, det(U V^T)) V^T. This is the exact Wahba solution (method.md 4).
Mat3 nearest_rotation(const Mat3& A);

/// asin(x) by its series, for |x| < 1e-3 only: the first omitted term, 35 x^9 / 1152, is below
/// 1e-25 relative, so this is exact in double precision (and much cheaper than asin or atan2).
inline double asin_small(double x) {
  const double q = x * x;
  return x * (1.0 + q * (1.0 / 6.0 + q * (3.0 / 40.0 + q * (5.0 / 112.0))));
}

/// Angle between two vectors, atan2(|a x b|, a.b): exact down to zero (method.md section 4).
double angle_between(const Vec3& a, const Vec3& b);

/// Rotation about the body z axis by angle: the passive R3 of ERFA (eraRz convention).
Mat3 rot_z_passive(double angle_rad);
/// The same from the angle's sine and cosine.
Mat3 rot_z_passive(double sin_angle, double cos_angle);

}  // namespace nightsky
