// Tier 1: rotation conventions (method.md section 2) over edge cases.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "nightsky/core/date_range.hpp"
#include "nightsky/core/linalg.hpp"
#include "nightsky/core/rotation.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/core/units.hpp"

using namespace nightsky;

namespace {
double angle_of(const Mat3& A, const Mat3& B) {
  return so3_log(A * B.transpose()).norm();
}
}  // namespace

TEST(Rotation, QuaternionFormulaOfMethodDoc) {
  // C(q) = (q0^2 - v.v) I + 2 v v^T - 2 q0 [v x]: a rotation of +30 deg about z is passive, so
  // it maps the x axis to (cos, -sin, 0).
  const double h = 15.0 * kRadPerDeg;
  const Mat3 C = dcm_from_quat({std::cos(h), 0.0, 0.0, std::sin(h)});
  const Vec3 x = C * Vec3::UnitX();
  EXPECT_NEAR(x.x(), std::cos(2 * h), 1e-15);
  EXPECT_NEAR(x.y(), -std::sin(2 * h), 1e-15);
  EXPECT_NEAR((C - rot_z_passive(2 * h)).norm(), 0.0, 1e-15);
}

TEST(Rotation, QAndMinusQAreTheSameRotation) {
  const Quat q{0.5, -0.5, 0.5, 0.5};
  EXPECT_LT((dcm_from_quat(q) - dcm_from_quat({-0.5, 0.5, -0.5, -0.5})).norm(), 1e-15);
}

TEST(Rotation, RoundTripsOverEdgeCases) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  std::vector<Vec3> phis = {Vec3::Zero(),
                            Vec3(1e-12, 0, 0),
                            Vec3(0, 1e-7, 0),
                            Vec3(0, 0, kPi),
                            Vec3(kPi, 0, 0),
                            Vec3(0, kPi - 1e-9, 0),
                            Vec3(1, 1, 1).normalized() * (kPi - 1e-6)};
  for (int i = 0; i < 200; ++i) phis.emplace_back(g(rng), g(rng), g(rng));
  for (const Vec3& phi0 : phis) {
    Vec3 phi = phi0;
    if (phi.norm() > kPi) phi *= (kPi - 1e-3) / phi.norm();
    const Mat3 R = so3_exp(phi);
    EXPECT_LT((R * R.transpose() - Mat3::Identity()).norm(), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
    const Mat3 R2 = so3_exp(so3_log(R));
    EXPECT_LT(angle_of(R, R2), 1e-12) << phi.transpose();
    const Quat q = quat_from_dcm(R);
    EXPECT_GE(q.q0, 0.0);
    EXPECT_LT(angle_of(dcm_from_quat(q), R), 1e-12);
  }
}

TEST(Rotation, LogIsExactForTinyAngles) {
  // 1 micro-arcsecond must come back to 1e-6 relative: no acos floor (method.md section 4).
  const Vec3 phi(arcsec_to_rad(1e-6), 0.0, 0.0);
  EXPECT_NEAR(so3_log(so3_exp(phi)).x() / phi.x(), 1.0, 1e-6);
  EXPECT_NEAR(angle_between(Vec3::UnitZ(), so3_exp(phi) * Vec3::UnitZ()) / phi.x(), 1.0, 1e-6);
}

TEST(Rotation, TrackerConventionsConvertOnlyAtTheBoundary) {
  const Mat3 C = so3_exp(Vec3(0.3, -1.2, 2.0));
  for (auto order : {QuatOrder::scalar_first, QuatOrder::scalar_last}) {
    for (auto dir : {QuatDirection::inertial_to_body, QuatDirection::body_to_inertial}) {
      const TrackerConvention conv{order, dir};
      const auto raw = C_body_gcrs_to_tracker(C, conv);
      const auto back = tracker_to_C_body_gcrs(raw, conv);
      ASSERT_TRUE(back.has_value());
      EXPECT_LT(angle_of(*back, C), 1e-14);
    }
  }
  // Scalar-last numbers for the same rotation are the scalar-first ones rotated left.
  const auto f =
      C_body_gcrs_to_tracker(C, {QuatOrder::scalar_first, QuatDirection::inertial_to_body});
  const auto l =
      C_body_gcrs_to_tracker(C, {QuatOrder::scalar_last, QuatDirection::inertial_to_body});
  EXPECT_EQ(f[0], l[3]);
  EXPECT_EQ(f[1], l[0]);
}

TEST(Rotation, InvalidQuaternionsAreRefused) {
  const TrackerConvention conv;
  EXPECT_FALSE(tracker_to_C_body_gcrs({NAN, 0, 0, 1}, conv));
  EXPECT_FALSE(tracker_to_C_body_gcrs({INFINITY, 0, 0, 0}, conv));
  EXPECT_FALSE(tracker_to_C_body_gcrs({0, 0, 0, 0}, conv));
  EXPECT_FALSE(tracker_to_C_body_gcrs({1.001, 0, 0, 0}, conv));
  EXPECT_TRUE(tracker_to_C_body_gcrs({1.0 + 5e-7, 0, 0, 0}, conv));
}

TEST(Rotation, NearestRotationIsThePolarFactor) {
  const Mat3 R = so3_exp(Vec3(0.1, 0.2, -0.3));
  Mat3 noisy = R;
  noisy(0, 1) += 1e-3;
  const Mat3 P = nearest_rotation(3.0 * noisy);
  EXPECT_NEAR(P.determinant(), 1.0, 1e-14);
  EXPECT_LT(angle_of(P, R), 1e-3);
  // A reflection-like input still yields a proper rotation.
  Mat3 refl = R;
  refl.col(2) *= -1.0;
  EXPECT_NEAR(nearest_rotation(refl).determinant(), 1.0, 1e-14);
}

TEST(Time, IsoFormatAndParse) {
  const auto t = parse_utc_iso("2026-12-18T19:00:00.001Z");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->ns, 1797620400001000000LL);
  EXPECT_EQ(format_utc_iso(*t), "2026-12-18T19:00:00.001Z");
  EXPECT_EQ(format_utc_iso(UtcNs{-1}), "1969-12-31T23:59:59.999Z");
  EXPECT_FALSE(parse_utc_iso("2026-13-18T19:00:00Z"));
  EXPECT_FALSE(parse_utc_iso("yesterday"));
}

// Issue 21: a clock in 2263 is past the end of int64 nanoseconds (2262-04-11) and named a
// session 1678-06-12. Dates outside 1970-01-01 .. 2200-01-01 are refused, with the year named.
TEST(Time, DatesOutsideTheSupportedSpanAreRefused) {
  EXPECT_TRUE(parse_utc_iso("1970-01-01T00:00:00Z"));
  EXPECT_TRUE(parse_utc_iso("2199-12-31T23:59:59.999Z"));
  EXPECT_FALSE(parse_utc_iso("1969-12-31T23:59:59Z"));
  EXPECT_FALSE(parse_utc_iso("2200-01-01T00:00:00Z"));
  EXPECT_FALSE(parse_utc_iso("2263-01-01T00:00:00Z"));
  EXPECT_FALSE(parse_utc_iso("9999-12-31T23:59:59Z"));

  EXPECT_EQ(utc_year_of(0), 1970);
  EXPECT_EQ(utc_year_of(-1), 1969);
  EXPECT_EQ(utc_year_of(kEndSupportedUnixS), 2200);
  EXPECT_EQ(utc_year_of(kEndSupportedUnixS - 1), 2199);
  EXPECT_EQ(utc_year_of(9'309'000'000), 2264);  // 2264-12-xx, past int64 ns
  EXPECT_FALSE(unsupported_date(0));
  EXPECT_FALSE(unsupported_date(1'797'620'400));  // 2026-12-18
  EXPECT_FALSE(unsupported_date(kEndSupportedUnixS - 1));
  const auto late = unsupported_date(9'309'000'000);
  ASSERT_TRUE(late);
  EXPECT_EQ(*late,
            "year 2264 is outside the dates nightsky handles (1970-01-01 to 2200-01-01 UTC)");
  ASSERT_TRUE(unsupported_date(-86400));
  EXPECT_NE(unsupported_date(-86400)->find("year 1969"), std::string::npos);
  ASSERT_TRUE(unsupported_date(kEndSupportedUnixS));
}
