// Tier 1: the paper's mean-of-axes frame (eq. 23-27, mean_of_axes.hpp) against the polar factor
// (eq. 19, method.md section 4): identical for noise-free samples, second-order close for noisy
// ones, and not the quarter turn about the boresight that eq. 25 as printed would give.
#include "nightsky/estimator/mean_of_axes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "nightsky/core/units.hpp"

using namespace nightsky;

namespace {

Mat3 some_rotation(double seed_angle) {
  return so3_exp(Vec3(0.3 + seed_angle, -1.1, 2.0 * seed_angle)) * rot_z_passive(0.7);
}

TEST(MeanOfAxes, NoiseFreeSamplesGiveTheSameFrame) {
  for (double s : {0.0, 0.4, 1.3, 2.9}) {
    const Mat3 R = some_rotation(s);
    const Mat3 B = 1000.0 * R;  // B = sum of 1000 identical samples
    const Mat3 C = mean_of_axes_frame(B);
    EXPECT_LT((C - R).norm(), 1e-14);
    EXPECT_LT(rad_to_arcsec(so3_log(C * nearest_rotation(B).transpose()).norm()), 1e-9);
    EXPECT_LT(mean_of_axes_vs_polar_arcsec(B), 1e-9);
  }
}

TEST(MeanOfAxes, ResultIsARotationAlignedWithTheMeanBoresight) {
  const Mat3 R = some_rotation(0.2);
  Mat3 B = Mat3::Zero();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, arcsec_to_rad(30.0));
  for (int i = 0; i < 100; ++i) B += so3_exp(-Vec3(g(rng), g(rng), 10.0 * g(rng))) * R;
  const Mat3 C = mean_of_axes_frame(B);
  EXPECT_LT((C * C.transpose() - Mat3::Identity()).norm(), 1e-15);
  EXPECT_NEAR(C.determinant(), 1.0, 1e-15);
  // Row 3 is the normalised mean boresight (eq. 23); row 1 is in the plane of it and mean x.
  EXPECT_LT((C.row(2).transpose() - B.row(2).transpose().normalized()).norm(), 1e-15);
  EXPECT_NEAR(C.row(0).dot(B.row(2).cross(B.row(0))), 0.0, 1e-12 * B.norm() * B.norm());
  EXPECT_GT(C.row(0).dot(B.row(0)), 0.0);  // not the printed eq. 25's quarter turn
}

TEST(MeanOfAxes, NoisySamplesAgreeWithThePolarFactorToAFractionOfTheNoise) {
  // 5" cross-boresight, 50" roll, 5000 samples: both frames move with the mean error at first
  // order, so they differ by second-order terms only: the mean of rows of
  // (I - [e x] + [e x]^2 / 2) R turns with the off-diagonal sample covariance of e, which for
  // independent axes is ~ sigma_i sigma_j / sqrt(N) ~ 5 * 50 / 206265 / 70.7 = 1.7e-5".
  const Mat3 R = some_rotation(0.9);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const Vec3 sigma = arcsec_to_rad(1.0) * Vec3(5.0, 5.0, 50.0);
  double worst = 0.0, frame_move = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    Mat3 B = Mat3::Zero();
    for (int i = 0; i < 5000; ++i)
      B += so3_exp(-Vec3(g(rng), g(rng), g(rng)).cwiseProduct(sigma)) * R;
    worst = std::max(worst, mean_of_axes_vs_polar_arcsec(B));
    frame_move =
        std::max(frame_move, rad_to_arcsec(so3_log(nearest_rotation(B) * R.transpose()).norm()));
  }
  std::printf("mean-of-axes vs polar: worst %.3g\", polar frame vs truth up to %.3g\"\n", worst,
              frame_move);
  EXPECT_LT(worst, 5e-3);              // < 0.1 % of the 5" cross-boresight noise
  EXPECT_LT(worst, 0.1 * frame_move);  // far below the frame's own sampling error
}

}  // namespace
