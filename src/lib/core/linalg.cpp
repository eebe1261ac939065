#include "nightsky/core/linalg.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace nightsky {

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Mat3 so3_exp(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  double a;  // sin(theta)/theta
  double b;  // (1 - cos(theta))/theta^2
  if (theta < 1e-4) {
    // Taylor series; the next terms are below 1e-20 relative at theta = 1e-4.
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  const Mat3 K = skew(phi);
  return Mat3::Identity() + a * K + b * (K * K);
}

Vec3 so3_log_general(const Mat3& R) {
  const Vec3 w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double ww = w.squaredNorm();  // 4 sin^2(theta)
  const double c2 = R.trace() - 1.0;  // 2 cos(theta)
  const double s2 = std::sqrt(ww);    // 2 sin(theta)
  const double theta = std::atan2(s2, c2);
  if (theta < 1e-4) {
    // theta / sin(theta) by series: exact to < 1e-20 relative here.
    const double t2 = theta * theta;
    return 0.5 * (1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0) * w;
  }
  if (theta < 3.0) {
    return (theta / s2) * w;
  }
  // Near pi the antisymmetric part vanishes: take the axis from the symmetric part.
  const Mat3 S = 0.5 * (R + R.transpose()) - std::cos(theta) * Mat3::Identity();
  // S = (1 - cos theta) u u^T; pick the best-conditioned column.
  Eigen::Index k = 0;
  S.diagonal().maxCoeff(&k);
  Vec3 u = S.col(k) / std::sqrt(S(k, k) * (1.0 - std::cos(theta)));
  u.normalize();
  if (u.dot(w) < 0.0) u = -u;
  return theta * u;
}

Mat3 nearest_rotation(const Mat3& A) {
  const Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3& U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  Mat3 D = Mat3::Identity();
  D(2, 2) = (U * V.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return U * D * V.transpose();
}

double angle_between(const Vec3& a, const Vec3& b) {
  const double s = a.cross(b).norm();
  const double c = a.dot(b);
  const double n2 = a.squaredNorm() * b.squaredNorm();
  if (c > 0.0 && s * s < 1e-6 * n2) {
    // asin(x) series for x = sin(angle) < 1e-3 (first omitted term < 1e-25 relative): exact.
    return asin_small(s / std::sqrt(n2));
  }
  return std::atan2(s, c);
}

Mat3 rot_z_passive(double angle_rad) {
  return rot_z_passive(std::sin(angle_rad), std::cos(angle_rad));
}

Mat3 rot_z_passive(double s, double c) {
  Mat3 m;
  m << c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0;
  return m;
}

}  // namespace nightsky
