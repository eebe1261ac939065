// Tier 2: the simulator's mount drift and long gap (the nights tests/unit/estimator needs).
#include <gtest/gtest.h>

#include "nightsky/core/units.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "nightsky/sim/sky_model.hpp"
#include "support/sim_night.hpp"
#include "support/temp_files.hpp"

using namespace nightsky;
using nightsky::test::utc;

TEST(SimDrift, BodyTurnsAtTheConfiguredRateRelativeToItrs) {
  sim::SkyConfig c;
  c.noise.white_arcsec = Vec3::Zero();
  c.aberration = false;
  c.noise.drift_arcsec_per_h = Vec3(8.0, -3.0, 1.0);
  sim::SkyModel sky(c);
  const UtcNs t0 = utc("2026-12-18T19:00:00Z");
  for (int h = 0; h <= 10; ++h) {
    const UtcNs t{t0.ns + h * 3600 * kNsPerSecond};
    const Mat3 reported = sky.reported_C_body_inertial(t);
    // reported = exp(-[n x]) * true: n = drift * hours since the first sample.
    const Vec3 n = -so3_log(reported * sky.true_C_body_gcrs(t).transpose()) * kArcsecPerRad;
    EXPECT_LT((n - c.noise.drift_arcsec_per_h * h).norm(), 1e-6) << h;
  }
}

TEST(SimDrift, DefaultNoiseHasNoDrift) {
  sim::SkyConfig c;
  EXPECT_EQ(c.noise.drift_arcsec_per_h, Vec3::Zero());
  EXPECT_FALSE(sim::SkyModel(c).truth_json()["noise_arcsec"].contains("drift_per_h"));
}

TEST(SimGap, NoRequestsInsideTheGap) {
  nightsky::test::TempDir dir;
  sim::GeneratorConfig g;
  g.duration_s = 600.0;
  g.rate_hz = 2.0;
  const auto full = sim::generate_capture(g, dir.path + "/full.cap");
  g.gap_start_s = 100.0;
  g.gap_s = 250.0;
  const auto gap = sim::generate_capture(g, dir.path + "/gap.cap");
  // INIT and PING are requests too; the gap removes 250 s x 2 Hz COMBINATION requests.
  EXPECT_EQ(full.injected.requests - gap.injected.requests, 500u);
  EXPECT_EQ(gap.truth["gap"]["duration_s"], 250.0);
  EXPECT_FALSE(full.truth.contains("gap"));
}
