// Tier 1: the paper's theorems as property tests (method.md section 1): no error figure may move by
// more than 0.001" when the mounting, site, date, a constant clock offset, DUT1, polar motion or
// the inertial frame (J2000 vs GCRS) change; plus recovery of injected noise and the numerical
// floor.
#include <gtest/gtest.h>

#include "nightsky/core/units.hpp"
#include "nightsky/estimator/estimator.hpp"
#include "support/sim_night.hpp"

using namespace nightsky;
using namespace nightsky::test;

namespace {

constexpr std::size_t kSamples = 6000;
constexpr double kPeriod = 5.0;  // 8.3 h night

EstimatorSummary run(const sim::SkyConfig& sky, UtcNs start, const EarthConfig& earth = {},
                     AberrationMode ab = AberrationMode::annual, std::size_t n = kSamples,
                     double period = kPeriod) {
  EstimatorConfig ecfg;
  ecfg.aberration = ab;
  Estimator est(ecfg, earth);
  for (const auto& s : simulate_night(sky, start, n, period)) est.add(s.t, s.C_body_gcrs);
  return est.summary();
}

sim::SkyConfig base() {
  sim::SkyConfig c;
  c.noise.white_arcsec = Vec3(5.0, 5.0, 55.0);
  c.seed = 2026;
  return c;
}

void expect_same_figures(const EstimatorSummary& a, const EstimatorSummary& b, const char* what) {
  ASSERT_EQ(a.accepted, b.accepted) << what;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto &ea = *a.figures.error[k], &eb = *b.figures.error[k];
    EXPECT_NEAR(ea.mean_arcsec, eb.mean_arcsec, 0.001) << what << " axis " << k;
    EXPECT_NEAR(ea.rms_arcsec, eb.rms_arcsec, 0.001) << what << " axis " << k;
    EXPECT_NEAR(ea.std_arcsec, eb.std_arcsec, 0.001) << what << " axis " << k;
    EXPECT_NEAR(ea.max_abs_arcsec, eb.max_abs_arcsec, 0.001) << what << " axis " << k;
    const auto &aa = *a.figures.axis_angle[k], &ab = *b.figures.axis_angle[k];
    EXPECT_NEAR(aa.mean_arcsec, ab.mean_arcsec, 0.001) << what << " angle " << k;
    EXPECT_NEAR(aa.std_arcsec, ab.std_arcsec, 0.001) << what << " angle " << k;
  }
  EXPECT_NEAR(a.figures.cross_boresight->rms_arcsec, b.figures.cross_boresight->rms_arcsec, 0.001);
}

const UtcNs kDusk = utc("2026-12-18T17:00:00Z");

}  // namespace

TEST(PaperClaims, IndependentOfMounting) {
  const auto ref = run(base(), kDusk);
  for (const sim::Mounting m :
       {sim::Mounting{0, 60, 0}, sim::Mounting{123, 45, 77}, sim::Mounting{270, 89, -30}}) {
    sim::SkyConfig c = base();
    c.mounting = m;
    expect_same_figures(ref, run(c, kDusk), "mounting");
  }
}

TEST(PaperClaims, IndependentOfSite) {
  const auto ref = run(base(), kDusk);
  for (const sim::Site s :
       {sim::Site{-33.9, 18.4, 10}, sim::Site{69.6, -139.0, 0}, sim::Site{0.1, 100.0, 4000}}) {
    sim::SkyConfig c = base();
    c.site = s;
    expect_same_figures(ref, run(c, kDusk), "site");
  }
}

TEST(PaperClaims, IndependentOfDate) {
  const auto ref = run(base(), kDusk);
  for (const char* d : {"2025-03-20T20:00:00Z", "2027-06-21T01:00:00Z", "2030-09-01T22:30:00Z"}) {
    expect_same_figures(ref, run(base(), utc(d)), d);
  }
}

TEST(PaperClaims, IndependentOfAConstantClockOffset) {
  const auto ref = run(base(), kDusk);
  for (double off : {10.0, -10.0, 0.37}) {
    sim::SkyConfig c = base();
    c.clock_offset_s = off;
    expect_same_figures(ref, run(c, kDusk), "clock offset");
  }
}

TEST(PaperClaims, IndependentOfDut1AndPolarMotion) {
  const auto ref = run(base(), kDusk);
  for (double dut1 : {0.5, -0.5}) {
    sim::SkyConfig c = base();
    c.dut1_true_s = dut1;  // the truth has DUT1, nightsky assumes 0
    expect_same_figures(ref, run(c, kDusk), "dut1");
  }
  sim::SkyConfig c = base();
  c.xp_true_arcsec = 0.25;
  c.yp_true_arcsec = 0.45;
  expect_same_figures(ref, run(c, kDusk), "polar motion");
  EarthConfig configured;  // or nightsky configured with values the truth does not have
  configured.xp_arcsec = -0.3;
  configured.dut1_s = 0.4;
  expect_same_figures(ref, run(base(), kDusk, configured), "configured EOP");
}

TEST(PaperClaims, IndependentOfJ2000VersusGcrs) {
  const auto ref = run(base(), kDusk);
  sim::SkyConfig c = base();
  c.convention.frame = InertialFrame::j2000;  // the tracker reports against mean J2000 ...
  sim::SkyModel sky(c);
  TrackerConvention told = c.convention;  // ... and nightsky is told so
  EstimatorConfig ecfg;
  Estimator est(ecfg, EarthConfig{});
  TrackerConvention ignored = c.convention;  // or treats J2000 as GCRS
  ignored.frame = InertialFrame::gcrs;
  Estimator naive(ecfg, EarthConfig{});
  for (std::size_t i = 0; i < kSamples; ++i) {
    const UtcNs t{kDusk.ns + static_cast<std::int64_t>(static_cast<double>(i) * kPeriod * 1e9)};
    const auto q = sky.reported_quaternion(t);
    est.add(t, *tracker_to_C_body_gcrs(q, told));
    naive.add(t, *tracker_to_C_body_gcrs(q, ignored));
  }
  expect_same_figures(ref, est.summary(), "j2000");
  // Ignoring the 23 mas frame bias leaves an 18 mas pole offset turning with the Earth: the
  // sigmas do not see it, single samples move by up to ~0.02".
  const auto n = naive.summary();
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(n.figures.error[k]->std_arcsec, ref.figures.error[k]->std_arcsec, 0.001);
    EXPECT_NEAR(n.figures.error[k]->max_abs_arcsec, ref.figures.error[k]->max_abs_arcsec, 0.025);
  }
}

TEST(PaperClaims, RecoversInjectedNoiseWithinTwoPercentWhenCorrected) {
  const auto s = run(base(), kDusk, {}, AberrationMode::annual, 24000, 1.5);  // 10 h
  ASSERT_EQ(s.accepted, 24000u);
  const double truth[3] = {5.0, 5.0, 55.0};
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_NEAR(s.figures.error[k]->std_arcsec / truth[k], 1.0, 0.02) << "axis " << k;
  EXPECT_NEAR(s.figures.cross_boresight->rms_arcsec / std::sqrt(50.0), 1.0, 0.02);
  // Left uncorrected, the annual aberration (turning with the Earth) inflates the cross-boresight
  // figure; docs/method-notes.md quotes this number.
  const auto u = run(base(), kDusk, {}, AberrationMode::none, 24000, 1.5);
  const double inflated = u.figures.cross_boresight->rms_arcsec;
  EXPECT_GT(inflated, 1.3 * s.figures.cross_boresight->rms_arcsec);
  std::printf("cross-boresight rms: corrected %.3f\", uncorrected %.3f\" (x %.2f)\n",
              s.figures.cross_boresight->rms_arcsec, inflated,
              inflated / s.figures.cross_boresight->rms_arcsec);
}

TEST(PaperClaims, NoiseFreeNightIsBelowTheNumericalFloor) {
  sim::SkyConfig c = base();
  c.noise.white_arcsec = Vec3::Zero();
  const auto s = run(c, kDusk, {}, AberrationMode::annual, 14 * 360, 10.0);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_LT(s.figures.error[k]->std_arcsec, 0.001);
    EXPECT_LT(s.figures.error[k]->max_abs_arcsec, 0.001);
    EXPECT_LT(s.figures.axis_angle[k]->max_abs_arcsec, 0.001);
    EXPECT_LT(*s.axes[k].dec_std_arcsec, 0.001);
  }
  EXPECT_EQ(s.earth_rate.verdict, EarthRateVerdict::pass);
  EXPECT_LT(std::abs(*s.earth_rate.relative_error), 1e-9);
}

TEST(PaperClaims, WrongQuaternionOrderFailsTheEarthRateCheckLoudly) {
  sim::SkyConfig c = base();
  c.convention.order = QuatOrder::scalar_last;  // the tracker sends scalar last ...
  sim::SkyModel sky(c);
  Estimator est(EstimatorConfig{}, EarthConfig{});
  const TrackerConvention assumed{};  // ... nightsky is told scalar first
  for (std::size_t i = 0; i < 4000; ++i) {
    const UtcNs t{kDusk.ns + static_cast<std::int64_t>(i) * 5 * kNsPerSecond};
    const auto C = tracker_to_C_body_gcrs(sky.reported_quaternion(t), assumed);
    ASSERT_TRUE(C);
    est.add(t, *C);
  }
  const auto s = est.summary();
  EXPECT_EQ(s.earth_rate.verdict, EarthRateVerdict::fail);
  EXPECT_GT(std::abs(*s.earth_rate.relative_error), 1e-2);
  EXPECT_NE(s.earth_rate.reason.find("quaternion order"), std::string::npos) << s.earth_rate.reason;
  // With the right convention, the same data pass.
  const auto good = run(base(), kDusk, {}, AberrationMode::annual, 4000, 5.0);
  EXPECT_EQ(good.earth_rate.verdict, EarthRateVerdict::pass);
  EXPECT_LT(std::abs(*good.earth_rate.relative_error), 1e-4);
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_NEAR(*good.axes[k].ra_rate_rad_s, kEraRateRadPerS, 1e-4 * kEraRateRadPerS);
}
