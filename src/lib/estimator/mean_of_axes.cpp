#include "nightsky/estimator/mean_of_axes.hpp"

#include <cassert>

#include "nightsky/core/units.hpp"

namespace nightsky {

Mat3 mean_of_axes_frame(const Mat3& B) {
  const Vec3 z = B.row(2).transpose().normalized();   // eq. 23
  const Vec3 r1 = B.row(0).transpose().normalized();  // eq. 24
  const Vec3 x_perp = r1 - r1.dot(z) * z;             // eq. 25 (corrected, header)
  assert(x_perp.norm() > 1e-6);
  const Vec3 x = x_perp.normalized();
  const Vec3 y = z.cross(x);  // eq. 26
  Mat3 C;
  C.row(0) = x.transpose();  // eq. 27: the axes are the rows
  C.row(1) = y.transpose();
  C.row(2) = z.transpose();
  return C;
}

double mean_of_axes_vs_polar_arcsec(const Mat3& B) {
  const Mat3 D = mean_of_axes_frame(B) * nearest_rotation(B).transpose();
  return rad_to_arcsec(so3_log(D).norm());
}

}  // namespace nightsky
