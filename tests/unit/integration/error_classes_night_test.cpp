// Tier 2-3: the error budget by time scale (docs/method.md section 10) recovered from simulated
// nights through the real path: the simulator's sky model (ERFA, annual aberration) injects each
// class, the capture generator writes what nightskyd would have recorded (NSP frames, the
// detector temperature in the hardware telemetry), and the pipeline replays it (decoder,
// estimator). A 6 h night at 4 Hz, the boresight 3 deg north of the zenith (Dec 38.7 deg at
// 35.7 deg latitude): 86,400 samples, generated in-process.
//
// The truth of each class is the sample std of the injected component over the drawn samples
// (the simulator's injected_std_arcsec); the assertions are on the published figures.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "nightsky/core/units.hpp"
#include "nightsky/estimator/error_classes.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "support/temp_files.hpp"

using namespace nightsky;
using nlohmann::json;

namespace {

constexpr double kLatitudeDeg = 35.7;
constexpr double kOffZenithDeg = 3.0;  // north: Dec = latitude + 3 deg
constexpr double kNightS = 6.0 * 3600.0;
constexpr double kRateHz = 4.0;
const char* const kAxis[3] = {"x", "y", "z"};

ErrorClassTimescales night_tau() {
  return tau_scales((kLatitudeDeg + kOffZenithDeg) * kRadPerDeg);
}

sim::GeneratorConfig night_config(std::uint64_t seed) {
  sim::GeneratorConfig g;
  g.sky.site.latitude_deg = kLatitudeDeg;
  g.sky.mounting.azimuth_deg = 0.0;
  g.sky.mounting.elevation_deg = 90.0 - kOffZenithDeg;
  g.sky.noise.white_arcsec = Vec3(3.0, 3.0, 30.0);
  g.sky.seed = seed;
  g.duration_s = kNightS;
  g.rate_hz = kRateHz;
  g.split_reads = false;  // one read per reply: the same samples, fewer records to replay
  return g;
}

struct NightResult {
  json truth;  ///< the generator's sidecar (injected_std_arcsec: per class, per axis)
  json stats;  ///< the stats document
};

NightResult run_night(const sim::GeneratorConfig& g) {
  const test::TempDir dir("nightsky-classes");
  const std::string path = (dir / "night.cap").string();
  NightResult out;
  out.truth = sim::generate_capture(g, path).truth;
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  const auto r = replay_captures({path}, p);
  EXPECT_TRUE(r) << (r ? "" : r.error().to_string());
  p.finish();
  out.stats = p.stats_json();
  return out;
}

double truth_of(const NightResult& n, const char* key, int axis) {
  return n.truth["injected_std_arcsec"][key][axis].get<double>();
}

/// sum over the published classes (and the unresolved part) of std^2, over total^2.
double additivity(const json& a) {
  double sum = a["unresolved"].get<double>() * a["unresolved"].get<double>();
  for (const char* c : {"temporal_noise", "pixel_spatial", "fov_spatial", "slow"})
    if (a[c].is_number()) sum += a[c].get<double>() * a[c].get<double>();
  return sum / (a["total"].get<double>() * a["total"].get<double>());
}

}  // namespace

TEST(ErrorClassesNight, RecoversEachInjectedClass) {
  const ErrorClassTimescales tau = night_tau();
  sim::GeneratorConfig g = night_config(21);
  // rms 2/2/20 " per periodic class (amplitude sqrt(2) times that); the pixel period is 3 tau_px
  // (inside tau_px / 4 .. 10 tau_px), the FOV period tau_fov / 3 (inside 10 tau_px .. tau_fov).
  g.sky.noise.pixel_arcsec = std::sqrt(2.0) * Vec3(2.0, 2.0, 20.0);
  g.sky.noise.pixel_period_s = 3.0 * tau.tau_px_s;
  g.sky.noise.fov_arcsec = std::sqrt(2.0) * Vec3(2.0, 2.0, 20.0);
  g.sky.noise.fov_period_s = tau.tau_fov_s / 3.0;
  g.sky.noise.drift_arcsec_per_h = Vec3(1.0, 1.0, 10.0);
  const NightResult n = run_night(g);
  const json& c = n.stats["error_classes_arcsec"];
  ASSERT_TRUE(c.is_object()) << n.stats.dump();
  EXPECT_EQ(n.stats["samples"]["accepted"].get<std::uint64_t>(), 86'400u);
  EXPECT_NEAR(c["tau_px_s"].get<double>(), tau.tau_px_s, 0.01 * tau.tau_px_s);
  EXPECT_NEAR(c["tau_fov_s"].get<double>(), tau.tau_fov_s, 0.01 * tau.tau_fov_s);
  std::printf("tau_px %.3f s, tau_fov %.0f s\n", c["tau_px_s"].get<double>(),
              c["tau_fov_s"].get<double>());
  for (int a = 0; a < 3; ++a) {
    const json& ax = c[kAxis[a]];
    for (const char* cls : {"temporal_noise", "pixel_spatial", "fov_spatial", "slow"}) {
      const double truth = truth_of(n, cls, a);
      ASSERT_TRUE(ax[cls].is_number()) << kAxis[a] << " " << cls;
      const double got = ax[cls].get<double>();
      std::printf("axis %s %-15s injected %7.3f recovered %7.3f (%+.1f %%)\n", kAxis[a], cls, truth,
                  got, 100.0 * (got / truth - 1.0));
      EXPECT_NEAR(got / truth, 1.0, 0.10) << kAxis[a] << " " << cls;
    }
    const double add = additivity(ax);
    std::printf("axis %s classes' variances / total variance %.5f (total %.3f, injected %.3f)\n",
                kAxis[a], add, ax["total"].get<double>(), truth_of(n, "total", a));
    EXPECT_NEAR(add, 1.0, 0.02) << kAxis[a];
    EXPECT_EQ(ax["unresolved"].get<double>(), 0.0);
    EXPECT_NEAR(ax["total"].get<double>() / truth_of(n, "total", a), 1.0, 0.02);
  }
  EXPECT_TRUE(c["reasons"].empty()) << c["reasons"].dump();

  // The last hour's window: temporal noise and pixel spatial error as injected (1 sigma of the
  // white noise, rms of the pixel-band sinusoid); an hour is shorter than tau_fov, so FOV and
  // slow are null with their reason, and their energy is in `unresolved`.
  const json& w = n.stats["windows"]["last_3600s"]["error_classes_arcsec"];
  ASSERT_TRUE(w.is_object()) << n.stats["windows"].dump();
  EXPECT_NE(w["reasons"]["fov_spatial"].get<std::string>().find("needs at least"),
            std::string::npos);
  EXPECT_NE(w["reasons"]["slow"].get<std::string>().find("needs at least"), std::string::npos);
  const Vec3 white(3.0, 3.0, 30.0), pixel_rms(2.0, 2.0, 20.0);
  for (int a = 0; a < 3; ++a) {
    const json& ax = w[kAxis[a]];
    const double temporal = ax["temporal_noise"].get<double>();
    const double pixel = ax["pixel_spatial"].get<double>();
    std::printf(
        "last hour, axis %s: temporal %.3f (injected %.1f), pixel %.3f (injected %.1f), "
        "unresolved %.3f, additivity %.5f\n",
        kAxis[a], temporal, white[a], pixel, pixel_rms[a], ax["unresolved"].get<double>(),
        additivity(ax));
    EXPECT_NEAR(temporal / white[a], 1.0, 0.10) << kAxis[a];
    EXPECT_NEAR(pixel / pixel_rms[a], 1.0, 0.10) << kAxis[a];
    EXPECT_TRUE(ax["fov_spatial"].is_null() && ax["slow"].is_null());
    EXPECT_GT(ax["unresolved"].get<double>(), 0.0);
    EXPECT_NEAR(additivity(ax), 1.0, 0.02) << kAxis[a];
  }
}

TEST(ErrorClassesNight, WhiteOnlyNightIsTemporalNoise) {
  const NightResult n = run_night(night_config(22));
  const json& c = n.stats["error_classes_arcsec"];
  ASSERT_TRUE(c.is_object());
  for (int a = 0; a < 3; ++a) {
    const json& ax = c[kAxis[a]];
    const double share =
        std::pow(ax["temporal_noise"].get<double>() / ax["total"].get<double>(), 2);
    std::printf(
        "axis %s white-only night: temporal noise %.3f of total %.3f (injected %.3f): "
        "%.2f %% of the variance\n",
        kAxis[a], ax["temporal_noise"].get<double>(), ax["total"].get<double>(),
        truth_of(n, "temporal_noise", a), 100.0 * share);
    EXPECT_GE(share, 0.95) << kAxis[a];
    EXPECT_NEAR(additivity(ax), 1.0, 0.02) << kAxis[a];
  }
}

TEST(ErrorClassesNight, RecoversTheThermalCoefficient) {
  // The detector temperature cycles by +-10 deg C every 2 h (a thermal control loop), reported in
  // the hardware telemetry at 0.1 deg C per count; the error follows it at 0.5 "/deg C on every
  // axis, on top of white 3/3/30 " and pixel- and FOV-band errors of 2/2/20 ".
  const ErrorClassTimescales tau = night_tau();
  sim::GeneratorConfig g = night_config(23);
  g.telemetry = true;
  g.sky.temperature.kind = sim::TemperatureProfile::Kind::sine;
  g.sky.temperature.start_degC = -5.0;
  g.sky.temperature.amplitude_degC = 10.0;
  g.sky.temperature.period_s = 7200.0;
  g.sky.noise.thermal_arcsec_per_degC = Vec3(0.5, 0.5, 0.5);
  g.sky.noise.pixel_arcsec = std::sqrt(2.0) * Vec3(2.0, 2.0, 20.0);
  g.sky.noise.pixel_period_s = 3.0 * tau.tau_px_s;
  g.sky.noise.fov_arcsec = std::sqrt(2.0) * Vec3(2.0, 2.0, 20.0);
  g.sky.noise.fov_period_s = tau.tau_fov_s / 3.0;
  const NightResult n = run_night(g);
  const json& t = n.stats["error_classes_arcsec"]["thermal"];
  ASSERT_TRUE(t.is_object()) << n.stats["error_classes_arcsec"].dump();
  EXPECT_EQ(t["samples"].get<std::uint64_t>(), 86'400u);
  EXPECT_NEAR(t["temperature_std_degC"].get<double>(), 10.0 / std::sqrt(2.0), 0.05);
  for (int a = 0; a < 3; ++a) {
    const json& ax = t[kAxis[a]];
    const double b = ax["slope_arcsec_per_degC"].get<double>();
    const double lo = ax["ci95"][0].get<double>(), hi = ax["ci95"][1].get<double>();
    std::printf(
        "axis %s thermal slope injected 0.500 recovered %.4f \"/degC [%.4f, %.4f] "
        "(%+.1f %%, n_eff %.0f)\n",
        kAxis[a], b, lo, hi, 100.0 * (b / 0.5 - 1.0), ax["n_eff"].get<double>());
    EXPECT_NEAR(b / 0.5, 1.0, 0.10) << kAxis[a];
    EXPECT_LE(lo, 0.5) << kAxis[a];
    EXPECT_GE(hi, 0.5) << kAxis[a];
  }
  // Where the budget puts the thermo-elastic error (a 2 h cycle straddles tau_fov, ~77 min, so
  // it is shared between fov_spatial and slow): printed, not asserted.
  for (int a = 0; a < 3; ++a) {
    const json& ax = n.stats["error_classes_arcsec"][kAxis[a]];
    std::printf("axis %s fov %.3f slow %.3f (injected fov %.3f, thermal %.3f)\n", kAxis[a],
                ax["fov_spatial"].get<double>(), ax["slow"].get<double>(),
                truth_of(n, "fov_spatial", a), truth_of(n, "thermal", a));
  }
}
