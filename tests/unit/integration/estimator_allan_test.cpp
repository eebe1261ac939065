// The estimator publishes the Allan deviation of the error series: white noise
// must average down as tau^-1/2, a slow error must not.
#include <gtest/gtest.h>

#include <cmath>

#include "nightsky/estimator/estimator.hpp"
#include "support/sim_night.hpp"

using namespace nightsky;
using namespace nightsky::test;

TEST(EstimatorAllan, WhiteNoiseFallsAsTheSquareRootOfTau) {
  sim::SkyConfig c;
  c.noise.white_arcsec = Vec3(5.0, 5.0, 55.0);
  c.seed = 77;
  Estimator est(EstimatorConfig{}, EarthConfig{});
  for (const auto& s : simulate_night(c, utc("2026-12-18T19:00:00Z"), 16384, 2.0))
    est.add(s.t, s.C_body_gcrs);
  const AllanResult a = est.summary().allan;
  ASSERT_GE(a.tau_s.size(), 8u);
  EXPECT_DOUBLE_EQ(a.tau_s[0], 2.0);
  const double sigma[3] = {5.0, 5.0, 55.0};
  for (std::size_t i = 0; i < 6; ++i) {  // levels with >= 256 differences: ~5 % uncertainty
    const double m = a.tau_s[i] / 2.0;
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_NEAR(a.adev_arcsec[k][i] * std::sqrt(m) / sigma[k], 1.0, 0.15) << "tau " << a.tau_s[i];
  }
}

TEST(EstimatorAllan, ASlowErrorDoesNotAverageDown) {
  sim::SkyConfig c;
  c.noise.white_arcsec = Vec3(1.0, 1.0, 1.0);
  c.noise.slow_arcsec = Vec3(10.0, 0.0, 0.0);
  c.noise.slow_period_s = 4 * 3600.0;
  c.seed = 78;
  Estimator est(EstimatorConfig{}, EarthConfig{});
  for (const auto& s : simulate_night(c, utc("2026-12-18T19:00:00Z"), 8192, 2.0))
    est.add(s.t, s.C_body_gcrs);
  const AllanResult a = est.summary().allan;
  ASSERT_GE(a.tau_s.size(), 9u);
  // At tau = 512 s the white part is 1"/16; the slow sinusoid dominates x, not y.
  const std::size_t i = 8;
  EXPECT_DOUBLE_EQ(a.tau_s[i], 512.0);
  EXPECT_GT(a.adev_arcsec[0][i], 5.0 * a.adev_arcsec[1][i]);
}
