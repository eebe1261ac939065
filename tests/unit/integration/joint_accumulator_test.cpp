// The joint estimator (docs/method.md section 11) against an exact two-pass computation, and its
// accuracy and interval coverage on simulated mounts (in memory, tests/support/mount_night.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "nightsky/core/units.hpp"
#include "nightsky/joint/epoch_pairing.hpp"
#include "nightsky/joint/joint_accumulator.hpp"
#include "nightsky/joint/joint_replay.hpp"
#include "support/mount_night.hpp"

namespace nightsky {
namespace {

// Method section 4's tolerance for every figure: 0.001" or 0.01 %, whichever is larger.
double tolerance(double v) {
  return std::max(1e-3, 1e-4 * std::abs(v));
}

using test::MountNightSpec;

constexpr double kAs2 = kArcsecPerRad * kArcsecPerRad;

// Every figure equals the two-pass computation over stored samples: errors about the final
// frames (polar factor of the sum), u_k = R_k^T e_k, covariances from the explicit series.
TEST(JointAccumulator, MatchesExactTwoPass) {
  MountNightSpec spec = test::coaligned_three();
  // Far apart and noisy, so that the anchor offsets (the first sample's error) are large.
  spec.mountings = {{0.0, 90.0, 0.0}, {90.0, 50.0, 10.0}, {200.0, 70.0, -60.0}};
  spec.sigma_arcsec = {Vec3(20, 10, 150), Vec3(3, 3, 30), Vec3(60, 60, 60)};
  spec.motion.tilt_arcsec = Vec3(30, 20, 10);
  spec.motion.walk_arcsec_per_sqrt_h = 10.0;
  spec.duration_s = 3000.0;
  JointAccumulator acc(3, 16);  // small: many block merges
  std::vector<std::vector<Mat3>> kept(3);
  std::vector<double> times;
  test::simulate_mount_night(spec, [&](const std::vector<Mat3>& M, const std::vector<UtcNs>& t) {
    acc.add(M, t);
    for (std::size_t k = 0; k < 3; ++k) kept[k].push_back(M[k]);
    times.push_back(seconds_between(UtcNs{1797620400000000000}, t[0]) + 0.001);  // mean offset
  });
  const std::size_t n = times.size();
  std::vector<Mat3> R(3);
  for (std::size_t k = 0; k < 3; ++k) {
    Mat3 B = Mat3::Zero();
    for (const Mat3& M : kept[k]) B += M;
    R[k] = test::polar_factor(B);
  }
  // Two pass: u per epoch, the 9 x 9 covariance.
  std::vector<Eigen::Matrix<double, 9, 1>> u(n);
  Eigen::Matrix<double, 9, 1> mean = Eigen::Matrix<double, 9, 1>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < 3; ++k)
      u[i].segment<3>(static_cast<Eigen::Index>(3 * k)) =
          R[k].transpose() * (-so3_log(kept[k][i] * R[k].transpose()));
    mean += u[i];
  }
  mean /= static_cast<double>(n);
  Eigen::Matrix<double, 9, 9> cov = Eigen::Matrix<double, 9, 9>::Zero();
  for (const auto& v : u) cov += (v - mean) * (v - mean).transpose();
  cov /= static_cast<double>(n - 1);
  const auto block = [&](std::size_t j, std::size_t k) {
    return Mat3(
        cov.block<3, 3>(static_cast<Eigen::Index>(3 * j), static_cast<Eigen::Index>(3 * k)));
  };
  const auto D = [&](std::size_t j, std::size_t k) {
    return Mat3(block(j, j) + block(k, k) - block(j, k) - block(k, j));
  };
  const Mat3 S[3] = {(D(0, 1) + D(0, 2) - D(1, 2)) / 2, (D(0, 1) + D(1, 2) - D(0, 2)) / 2,
                     (D(0, 2) + D(1, 2) - D(0, 1)) / 2};
  const JointFigures f = acc.result(R);
  ASSERT_EQ(f.epochs, n);
  for (std::size_t k = 0; k < 3; ++k) {
    const Mat3 Sigma = R[k] * S[k] * R[k].transpose();
    for (std::size_t a = 0; a < 3; ++a) {
      // A variance: the std-equivalent tolerance 2 sigma d_sigma, sigma the single tracker's.
      const double sv = std::sqrt((R[k] * block(k, k) * R[k].transpose())(
                            static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(a))) *
                        kArcsecPerRad;
      EXPECT_NEAR(f.own[k][a].variance * kAs2,
                  Sigma(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(a)) * kAs2,
                  2.0 * sv * tolerance(sv))
          << k << a;
      const Mat3 single = R[k] * block(k, k) * R[k].transpose();
      EXPECT_NEAR(f.single_paired_std_rad[k][static_cast<int>(a)] * kArcsecPerRad,
                  std::sqrt(single(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(a))) *
                      kArcsecPerRad,
                  1e-5);
    }
  }
  // Common: for three trackers the inverse-variance weights are data-dependent; its unweighted
  // form is the mean cross-covariance, which must lie within the spread of the three pair values.
  for (int a = 0; a < 3; ++a) {
    double lo = 1e300, hi = -1e300;
    for (auto [j, k] : {std::pair{0, 1}, std::pair{0, 2}, std::pair{1, 2}}) {
      const double c = block(static_cast<std::size_t>(j), static_cast<std::size_t>(k))(a, a);
      lo = std::min(lo, c);
      hi = std::max(hi, c);
    }
    EXPECT_GE(f.common_itrs[static_cast<std::size_t>(a)].variance, lo - 1e-15);
    EXPECT_LE(f.common_itrs[static_cast<std::size_t>(a)].variance, hi + 1e-15);
  }
  // Pairs: relative std per ITRS axis, the inter-boresight angle, the drift slope.
  ASSERT_EQ(f.pairs.size(), 3u);
  for (const PairFigures& p : f.pairs) {
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(p.relative_std_rad[a] * kArcsecPerRad,
                  std::sqrt(D(p.a, p.b)(a, a)) * kArcsecPerRad, 1e-5);
    double s = 0, ss = 0, mx = -1e9, mn = 1e9;
    std::vector<double> ang(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 bj = kept[p.a][i].row(2).transpose(), bk = kept[p.b][i].row(2).transpose();
      ang[i] = std::atan2(bj.cross(bk).norm(), bj.dot(bk));
      s += ang[i];
    }
    const double m = s / static_cast<double>(n);
    for (double v : ang) {
      ss += (v - m) * (v - m);
      mx = std::max(mx, v - m);
      mn = std::min(mn, v - m);
    }
    EXPECT_NEAR(p.angle_mean_rad * kArcsecPerRad, m * kArcsecPerRad, 1e-6);
    EXPECT_NEAR(p.angle_std_rad * kArcsecPerRad,
                std::sqrt(ss / static_cast<double>(n - 1)) * kArcsecPerRad, 1e-6);
    EXPECT_NEAR(p.angle_max_abs_dev_rad * kArcsecPerRad, std::max(mx, -mn) * kArcsecPerRad, 1e-6);
    // Least-squares slope of u_a - u_b against time.
    double tm = 0;
    for (double t : times) tm += t;
    tm /= static_cast<double>(n);
    Vec3 num = Vec3::Zero();
    double den = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 dv = u[i].segment<3>(static_cast<Eigen::Index>(3 * p.a)) -
                      u[i].segment<3>(static_cast<Eigen::Index>(3 * p.b));
      num += (times[i] - tm) * dv;
      den += (times[i] - tm) * (times[i] - tm);
    }
    EXPECT_NEAR(p.drift_rad_per_s * kArcsecPerRad * 3600.0,
                (num / den).norm() * kArcsecPerRad * 3600.0, 1e-6);
  }
}

// A tracker with no noise of its own beside noisy ones: its hat variance scatters about zero, and
// is published as an upper bound, never as a negative or imaginary std.
TEST(JointAccumulator, InsignificantVarianceIsAnUpperBound) {
  MountNightSpec spec = test::coaligned_three();
  spec.sigma_arcsec = {Vec3(0, 0, 0), Vec3(5, 5, 50), Vec3(5, 5, 50)};
  spec.duration_s = 3600.0;
  JointAccumulator acc(3);
  std::vector<Vec3> sum(3, Vec3::Zero());
  std::vector<std::vector<Mat3>> kept(3);
  test::simulate_mount_night(spec, [&](const std::vector<Mat3>& M, const std::vector<UtcNs>& t) {
    acc.add(M, t);
    for (std::size_t k = 0; k < 3; ++k) kept[k].push_back(M[k]);
  });
  std::vector<Mat3> R(3);
  for (std::size_t k = 0; k < 3; ++k) {
    Mat3 B = Mat3::Zero();
    for (const Mat3& M : kept[k]) B += M;
    R[k] = test::polar_factor(B);
  }
  const JointFigures f = acc.result(R);
  for (std::size_t a = 0; a < 3; ++a) {
    const HatFigure& h = f.own[0][a];
    EXPECT_FALSE(h.significant) << a;
    EXPECT_FALSE(h.std_rad.has_value());
    ASSERT_TRUE(h.upper_bound_rad.has_value());
    EXPECT_GT(*h.upper_bound_rad, 0.0);
    // The bound is tight enough to say something: below the others' own noise on that axis.
    EXPECT_LT(*h.upper_bound_rad * kArcsecPerRad, a == 2 ? 15.0 : 1.5);
    EXPECT_TRUE(f.own[1][a].significant);
  }
}

TEST(EpochPairer, PairsWithinTheSkewAndCountsTheRest) {
  std::vector<std::vector<std::int64_t>> got;
  EpochPairer p(3, 0.25, [&](std::span<const Mat3>, std::span<const UtcNs> t) {
    got.push_back({t[0].ns, t[1].ns, t[2].ns});
  });
  const Mat3 I = Mat3::Identity();
  const std::int64_t s = 1'000'000'000;
  // Tracker 1 misses the sample at 1 s; tracker 2 is 0.3 s late at 3 s (beyond the skew).
  for (std::int64_t i = 0; i < 5; ++i) {
    p.add(0, UtcNs{i * s}, I);
    if (i != 1) p.add(1, UtcNs{i * s + 10'000'000}, I);
    p.add(2, UtcNs{i * s + (i == 3 ? 300'000'000 : 1'000'000)}, I);
  }
  p.finish();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0][0], 0);
  EXPECT_EQ(got[1][0], 2 * s);
  EXPECT_EQ(got[2][0], 4 * s);
  EXPECT_EQ(p.epochs(), 3u);
  EXPECT_EQ(p.unpaired(0), 2u);  // 1 s (no partner in 1) and 3 s (2 too late)
  EXPECT_EQ(p.unpaired(1), 1u);  // 3 s
  EXPECT_EQ(p.unpaired(2), 2u);  // 1 s and 3.3 s
}

struct CoverageResult {
  double worst_own_rel = 0.0;
  std::array<std::array<int, 3>, 3> own_covered{};
  std::array<double, 3> single_over_own_xy{};  ///< mean over seeds of single/own (x, y averaged)
  double worst_common_rel = 0.0;               ///< east, north
  std::array<int, 2> common_covered{};
};

// The acceptance plate: 8 h at 1 Hz, three co-aligned trackers of 5/5/55", 3/3/30",
// 8/8/80", a common motion of a few arcsec (tilt 3"/2" + a 1"/sqrt(h) random walk + 0.5 ppm of
// clock rate), 20 seeds. Own std per axis within 5 % of the true sigma, its interval containing
// it in >= 18 of 20 seeds; the common part about the horizontal axes (east, north: where the
// trackers' roll noise does not reach) within 10 % of its realised std.
TEST(JointAccumulator, ThreeCoalignedTrackersOwnNoiseAndCoverageOver20Seeds) {
  CoverageResult res;
  constexpr int kSeeds = 20;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    MountNightSpec spec = test::coaligned_three();
    spec.seed = static_cast<std::uint64_t>(seed);
    JointAccumulator acc(3);
    std::vector<Mat3> B(3, Mat3::Zero());
    const auto common = test::simulate_mount_night(
        spec, [&](const std::vector<Mat3>& M, const std::vector<UtcNs>& t) {
          acc.add(M, t);
          for (std::size_t k = 0; k < 3; ++k) B[k] += M[k];
        });
    std::vector<Mat3> R(3);
    for (std::size_t k = 0; k < 3; ++k) R[k] = test::polar_factor(B[k]);
    const JointFigures f = acc.result(R, sim::site_C_enu_itrs(spec.site));
    for (std::size_t k = 0; k < 3; ++k) {
      for (std::size_t a = 0; a < 3; ++a) {
        const double truth = spec.sigma_arcsec[k][static_cast<int>(a)];
        const HatFigure& h = f.own[k][a];
        ASSERT_TRUE(h.std_rad) << "seed " << seed << " tracker " << k << " axis " << a;
        const double est = *h.std_rad * kArcsecPerRad;
        res.worst_own_rel = std::max(res.worst_own_rel, std::abs(est / truth - 1.0));
        if (h.ci95_rad->lower * kArcsecPerRad <= truth &&
            truth <= h.ci95_rad->upper * kArcsecPerRad)
          ++res.own_covered[k][a];
      }
      res.single_over_own_xy[k] += 0.5 *
                                   (f.single_paired_std_rad[k].x() / *f.own[k][0].std_rad +
                                    f.single_paired_std_rad[k].y() / *f.own[k][1].std_rad) /
                                   kSeeds;
    }
    ASSERT_TRUE(f.common_enu);
    for (std::size_t a = 0; a < 2; ++a) {
      const HatFigure& h = (*f.common_enu)[a];
      ASSERT_TRUE(h.std_rad) << "seed " << seed << " enu axis " << a;
      const double est = *h.std_rad * kArcsecPerRad, truth = common[3 + a];
      res.worst_common_rel = std::max(res.worst_common_rel, std::abs(est / truth - 1.0));
      if (h.ci95_rad->lower * kArcsecPerRad <= truth && truth <= h.ci95_rad->upper * kArcsecPerRad)
        ++res.common_covered[a];
    }
  }
  RecordProperty("worst_own_relative_error", std::to_string(res.worst_own_rel));
  RecordProperty("worst_common_relative_error", std::to_string(res.worst_common_rel));
  std::printf("worst own |est/truth - 1| = %.4f; worst common (east, north) = %.4f\n",
              res.worst_own_rel, res.worst_common_rel);
  for (std::size_t k = 0; k < 3; ++k)
    std::printf("tracker %zu: own covered x %d y %d z %d of %d; single/own (x, y) %.3f\n", k,
                res.own_covered[k][0], res.own_covered[k][1], res.own_covered[k][2], kSeeds,
                res.single_over_own_xy[k]);
  std::printf("common covered east %d north %d of %d\n", res.common_covered[0],
              res.common_covered[1], kSeeds);
  EXPECT_LT(res.worst_own_rel, 0.05);
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t a = 0; a < 3; ++a) EXPECT_GE(res.own_covered[k][a], 18) << k << a;
  // The single-tracker figure is inflated by the common part (visibly for the quietest tracker).
  EXPECT_GT(res.single_over_own_xy[1], 1.08);
  EXPECT_LT(res.worst_common_rel, 0.10);
}

// Two trackers: the pair's relative std per ITRS axis matches the truth (the sum of the two own
// covariances in ITRS) within 3 %, and the split is labelled as the equal-trackers assumption.
TEST(JointAccumulator, TwoTrackersPairRelativeStd) {
  MountNightSpec spec = test::coaligned_three();
  spec.mountings.resize(2);
  spec.sigma_arcsec = {Vec3(5, 5, 55), Vec3(3, 3, 30)};
  double worst = 0.0;
  for (int seed = 1; seed <= 3; ++seed) {
    spec.seed = static_cast<std::uint64_t>(seed);
    JointAccumulator acc(2);
    std::vector<Mat3> B(2, Mat3::Zero());
    test::simulate_mount_night(spec, [&](const std::vector<Mat3>& M, const std::vector<UtcNs>& t) {
      acc.add(M, t);
      for (std::size_t k = 0; k < 2; ++k) B[k] += M[k];
    });
    std::vector<Mat3> R(2);
    for (std::size_t k = 0; k < 2; ++k) R[k] = test::polar_factor(B[k]);
    const JointFigures f = acc.result(R);
    EXPECT_TRUE(f.equal_trackers_assumed);
    ASSERT_EQ(f.pairs.size(), 1u);
    Mat3 D = Mat3::Zero();
    for (std::size_t k = 0; k < 2; ++k) {
      const Vec3 s2 =
          (spec.sigma_arcsec[k] * kRadPerArcsec).cwiseProduct(spec.sigma_arcsec[k] * kRadPerArcsec);
      D += R[k].transpose() * s2.asDiagonal() * R[k];
    }
    for (int a = 0; a < 3; ++a)
      worst = std::max(worst, std::abs(f.pairs[0].relative_std_rad[a] / std::sqrt(D(a, a)) - 1.0));
  }
  std::printf("two trackers: worst relative std error %.4f\n", worst);
  EXPECT_LT(worst, 0.03);
}

}  // namespace
}  // namespace nightsky
