// Tier 1: Earth orientation and aberration against ERFA reference values.
#include <gtest/gtest.h>

#include <erfa.h>

#include "nightsky/core/units.hpp"
#include "nightsky/earth/aberration.hpp"
#include "nightsky/earth/earth_orientation.hpp"
#include "support/sim_night.hpp"
#include "support/two_pass.hpp"

using namespace nightsky;
using nightsky::testing::utc;

TEST(TimeScales, LeapSecondsFromErfa) {
  TimeScales ts;
  EXPECT_DOUBLE_EQ(ts.tai_minus_utc_s(utc("2026-12-18T19:00:00Z")), 37.0);
  EXPECT_DOUBLE_EQ(ts.tai_minus_utc_s(utc("2016-12-31T12:00:00Z")), 36.0);
  EXPECT_DOUBLE_EQ(ts.tai_minus_utc_s(utc("2017-01-01T00:00:00Z")), 37.0);
  const JulianDate tt = ts.tt(utc("2026-12-18T00:00:00Z"));
  const JulianDate u = TimeScales::utc(utc("2026-12-18T00:00:00Z"));
  EXPECT_EQ(tt.jd1, u.jd1);
  EXPECT_NEAR((tt.jd2 - u.jd2) * 86400.0, 69.184, 1e-9);
}

TEST(EarthOrientation, CachedPathWithinPointOneMasOverFourteenHours) {
  EarthConfig cfg;
  cfg.xp_arcsec = 0.1;
  cfg.yp_arcsec = 0.35;
  cfg.dut1_s = 0.2;
  EarthOrientation eo(cfg);
  const UtcNs t0 = utc("2026-12-18T17:00:00Z");
  double worst_rad = 0.0;
  for (std::int64_t s = 0; s <= 14 * 3600; s += 37) {
    const UtcNs t{t0.ns + s * kNsPerSecond + 123456789};
    const Mat3 cached = eo.C_itrs_gcrs(t);
    const Mat3 full = eo.C_itrs_gcrs_full(t);
    worst_rad = std::max(worst_rad, so3_log(cached * full.transpose()).norm());
    EXPECT_LT((cached * cached.transpose() - Mat3::Identity()).norm(), 1e-14);
  }
  EXPECT_LT(rad_to_arcsec(worst_rad), 1e-4);  // 0.1 mas
  EXPECT_LT(rad_to_arcsec(worst_rad), 1e-5);  // in fact < 0.01 mas
}

TEST(EarthOrientation, MatchesErfaOneCallMatrix) {
  EarthConfig cfg;
  cfg.xp_arcsec = 0.12;
  cfg.yp_arcsec = 0.31;
  cfg.dut1_s = -0.3;
  EarthOrientation eo(cfg);
  const nightsky::testing::RefSample s{utc("2026-06-01T03:04:05.678Z").ns, Mat3::Identity()};
  const Mat3 ref = nightsky::testing::ref_M(s, false, cfg.dut1_s, cfg.xp_arcsec, cfg.yp_arcsec)
                       .transpose();  // C_itrs_gcrs
  EXPECT_LT(rad_to_arcsec(so3_log(eo.C_itrs_gcrs_full(UtcNs{s.t_ns}) * ref.transpose()).norm()),
            1e-6);
}

TEST(EarthOrientation, EraIsExactPerSampleAndAdvancesAtTheEraRate) {
  EarthOrientation eo;
  const UtcNs t = utc("2026-12-18T19:00:00Z");
  const JulianDate u = eo.time_scales().ut1(t);
  EXPECT_DOUBLE_EQ(eo.era_rad(t), eraEra00(u.jd1, u.jd2));
  const double d = eo.era_rad(UtcNs{t.ns + kNsPerSecond}) - eo.era_rad(t);
  EXPECT_NEAR(d, kEraRateRadPerS, 1e-13);  // ERA itself is exact to ~3e-14 rad
}

TEST(Aberration, InterpolatedStateMatchesFull) {
  AnnualAberration ab;
  const UtcNs t0 = utc("2026-12-18T17:00:00Z");
  for (std::int64_t s = 0; s <= 14 * 3600; s += 611) {
    const UtcNs t{t0.ns + s * kNsPerSecond};
    const AberrationState a = ab.state(t), f = ab.state_full(t);
    EXPECT_LT((a.v_over_c - f.v_over_c).norm(), 1e-11);  // 2 micro-arcseconds
  }
  const double v = ab.state_full(t0).v_over_c.norm();
  EXPECT_NEAR(rad_to_arcsec(v), 20.5, 0.4);  // the aberration constant
}

TEST(Aberration, InjectAndCorrectAreInverse) {
  AnnualAberration ab;
  const UtcNs t = utc("2026-12-18T22:00:00Z");
  const Mat3 C = so3_exp(Vec3(0.4, -2.1, 0.9));
  const Mat3 reported = ab.inject(C, t);
  // The displacement is of the order of 20" ...
  EXPECT_GT(rad_to_arcsec(so3_log(reported * C.transpose()).norm()), 5.0);
  // ... and the correction undoes it to micro-arcseconds.
  EXPECT_LT(rad_to_arcsec(so3_log(ab.correct(reported, t) * C.transpose()).norm()), 1e-6);
}
