// Tier 1: Earth orientation and aberration against ERFA reference values.
#include <gtest/gtest.h>

#include <erfa.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "nightsky/core/units.hpp"
#include "nightsky/earth/aberration.hpp"
#include "nightsky/earth/earth_orientation.hpp"
#include "support/two_pass.hpp"
#include "support/utc.hpp"

using namespace nightsky;
using nightsky::test::utc;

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

// method.md section 2: DUT1 is UT1 - UTC at the first sample; after it UT1 - TAI is constant, so
// UT1 runs smoothly through the leap second inserted at the end of 2016-12-31.
namespace {
double seconds(const JulianDate& a, const JulianDate& b) {
  return ((b.jd1 - a.jd1) + (b.jd2 - a.jd2)) * 86400.0;
}
}  // namespace

TEST(TimeScales, Ut1RunsThroughAnInsertedLeapSecond) {
  TimeScales ts(0.3);
  const UtcNs before = utc("2016-12-31T23:59:58.500Z"), after = utc("2017-01-01T00:00:00.500Z");
  const JulianDate u0 = ts.ut1(before);  // the first query: DUT1 holds here
  EXPECT_EQ(ts.reference()->ns, before.ns);
  EXPECT_NEAR(seconds(TimeScales::utc(before), u0), 0.3, 1e-6);
  // 2 s of POSIX time, 3 s of real time (23:59:60 between): UT1 advances 3 s.
  EXPECT_NEAR(seconds(u0, ts.ut1(after)), 3.0, 1e-6);
  EXPECT_NEAR(seconds(TimeScales::utc(after), ts.ut1(after)), 1.3, 1e-6);  // UT1 - UTC stepped +1 s
  // TT is TAI + 32.184 s: it advances 3 s as well.
  EXPECT_NEAR(seconds(ts.tt(before), ts.tt(after)), 3.0, 1e-6);
}

TEST(TimeScales, RepeatedPosixSecondIsTheLeapSecondItself) {
  // Linux reports 23:59:60 as a repeat of 23:59:59 (1483228799): the tags step back by 1 s.
  TimeScales ts;
  const std::int64_t s59 = 1483228799LL * kNsPerSecond;
  const JulianDate first = ts.ut1(UtcNs{s59 + 200'000'000});
  const JulianDate first_late = ts.ut1(UtcNs{s59 + 700'000'000});
  const JulianDate leap = ts.ut1(UtcNs{s59 + 200'000'000});  // stepped back: 23:59:60.2
  const JulianDate leap_late = ts.ut1(UtcNs{s59 + 900'000'000});
  const JulianDate next_day = ts.ut1(UtcNs{s59 + 1'100'000'000});  // 2017-01-01T00:00:00.1
  EXPECT_NEAR(seconds(first, first_late), 0.5, 1e-6);
  EXPECT_NEAR(seconds(first, leap), 1.0, 1e-6);
  EXPECT_NEAR(seconds(first, leap_late), 1.7, 1e-6);
  EXPECT_NEAR(seconds(first, next_day), 1.9, 1e-6);
}

TEST(TimeScales, WithoutALeapSecondUt1IsUtcPlusDut1BitForBit) {
  TimeScales ts(-0.25);
  for (const char* iso :
       {"2026-12-18T19:00:00.123Z", "2026-12-19T04:59:59.999Z", "2026-12-18T18:00:00Z"}) {
    const UtcNs t = utc(iso);
    JulianDate want = TimeScales::utc(t);
    want.jd2 += -0.25 / 86400.0;
    const JulianDate got = ts.ut1(t);
    EXPECT_EQ(got.jd1, want.jd1);
    EXPECT_EQ(got.jd2, want.jd2) << iso;
  }
}

TEST(TimeScales, ExplicitReferenceAndQueryOrder) {
  // With the reference after the leap, DUT1 holds there and UT1 - UTC is 1 s less before it.
  TimeScales late(0.1);
  late.set_reference(utc("2017-01-01T03:00:00Z"));
  const UtcNs t_before = utc("2016-12-31T22:00:00Z"), t_after = utc("2017-01-01T02:00:00Z");
  EXPECT_NEAR(seconds(TimeScales::utc(t_before), late.ut1(t_before)), -0.9, 1e-6);
  EXPECT_NEAR(seconds(TimeScales::utc(t_after), late.ut1(t_after)), 0.1, 1e-6);
  // Beyond the first query, the order of queries does not matter (outside the repeated second).
  TimeScales a, b;
  const std::vector<const char*> times = {"2016-12-31T20:00:00Z", "2017-01-01T01:00:00Z",
                                          "2016-12-31T23:59:59.500Z", "2017-01-01T00:00:00.250Z",
                                          "2016-12-31T21:30:00Z"};
  std::vector<JulianDate> in_order;
  for (const char* iso : times) in_order.push_back(a.ut1(utc(iso)));
  (void)b.ut1(utc(times[0]));
  for (std::size_t i = times.size(); i-- > 1;) {
    const JulianDate u = b.ut1(utc(times[i]));
    EXPECT_EQ(u.jd1, in_order[i].jd1);
    EXPECT_EQ(u.jd2, in_order[i].jd2) << times[i];
  }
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
  const nightsky::test::RefSample s{utc("2026-06-01T03:04:05.678Z").ns, Mat3::Identity()};
  const Mat3 ref = nightsky::test::ref_M(s, false, cfg.dut1_s, cfg.xp_arcsec, cfg.yp_arcsec)
                       .transpose();  // C_itrs_gcrs
  EXPECT_LT(rad_to_arcsec(so3_log(eo.C_itrs_gcrs_full(UtcNs{s.t_ns}) * ref.transpose()).norm()),
            1e-6);
}

TEST(EarthOrientation, EraIsExactPerSampleAndAdvancesAtTheEraRate) {
  EarthOrientation eo;
  const UtcNs t = utc("2026-12-18T19:00:00Z");
  const JulianDate u = eo.time_scales().ut1(t);
  EXPECT_NEAR(eo.era_rad(t), eraEra00(u.jd1, u.jd2), 1e-13);
  const double d = eo.era_rad(UtcNs{t.ns + kNsPerSecond}) - eo.era_rad(t);
  EXPECT_NEAR(d, kEraRateRadPerS, 1e-13);  // ERA itself is exact to ~3e-14 rad
}

TEST(EarthOrientation, EraFromItsGridReferenceEqualsEraEra00OverANightAndNotOnQueryOrder) {
  // A night across 0h UTC with a negative DUT1 (UT1 dates just below a day boundary), sampled at
  // 7.3 s: every value agrees with eraEra00 to its own rounding, stays in [0, 2 pi), and a fresh
  // instance asked once gives the same bits as the one that saw the whole night.
  EarthConfig cfg;
  cfg.dut1_s = -0.4;
  EarthOrientation night(cfg), reference(cfg);
  const UtcNs t0 = utc("2026-12-18T17:00:00Z");
  double worst_rad = 0.0;
  std::size_t n = 0;
  for (std::int64_t ms = 0; ms <= 14 * 3600 * 1000; ms += 7300, ++n) {
    const UtcNs t{t0.ns + ms * 1'000'000};
    const double era = night.era_rad(t);
    ASSERT_GE(era, 0.0);
    ASSERT_LT(era, 2.0 * std::numbers::pi);
    double diff = era - reference.era_rad_erfa(t);
    if (diff > std::numbers::pi) diff -= 2.0 * std::numbers::pi;
    if (diff < -std::numbers::pi) diff += 2.0 * std::numbers::pi;
    worst_rad = std::max(worst_rad, std::abs(diff));
    if (n % 997 == 0) {
      EarthOrientation fresh(cfg);
      ASSERT_EQ(fresh.era_rad(t), era) << "at " << ms << " ms";
    }
  }
  EXPECT_GT(n, 6000U);
  EXPECT_LT(worst_rad, 1e-13);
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
