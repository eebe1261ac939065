// Tier 2: the simulator's error-class injection (docs/method.md section 10): each component as
// configured, the detector temperature in the telemetry's unit, the command-line options, and
// the leap-second tags of --leap-midnight.
#include <gtest/gtest.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/estimator/estimator.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "nightsky/protocol/protocol_config.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "nightsky/sim/responder.hpp"
#include "nightsky/sim/sim_options.hpp"
#include "nightsky/sim/sky_model.hpp"
#include "support/sim_night.hpp"
#include "support/temp_files.hpp"

using namespace nightsky;
using nightsky::test::utc;

namespace {
/// The injected error n of the attitude reported for t (reported = exp(-[n x]) true), arcsec.
Vec3 injected_arcsec(sim::SkyModel& sky, UtcNs t) {
  const Mat3 reported = sky.reported_C_body_inertial(t);
  return -so3_log(reported * sky.true_C_body_gcrs(t).transpose()) * kArcsecPerRad;
}
}  // namespace

TEST(SimClasses, PeriodicAndThermalComponentsAsConfigured) {
  sim::SkyConfig c;
  c.noise.white_arcsec = Vec3::Zero();
  c.aberration = false;
  c.noise.pixel_arcsec = Vec3(1.0, 2.0, 20.0);
  c.noise.pixel_period_s = 8.0;
  c.noise.fov_arcsec = Vec3(3.0, 0.0, 30.0);
  c.noise.fov_period_s = 1200.0;
  c.noise.thermal_arcsec_per_degC = Vec3(0.5, -0.25, 5.0);
  c.temperature.kind = sim::TemperatureProfile::Kind::ramp;
  c.temperature.start_degC = 10.0;
  c.temperature.rate_degC_per_h = -2.0;
  sim::SkyModel sky(c);
  const UtcNs t0 = utc("2026-12-18T19:00:00Z");
  for (double s : {0.0, 2.0, 150.0, 1000.0, 7300.0}) {
    const UtcNs t{t0.ns + static_cast<std::int64_t>(s * 1e9)};
    const Vec3 want = c.noise.pixel_arcsec * std::sin(2.0 * kPi * s / 8.0) +
                      c.noise.fov_arcsec * std::sin(2.0 * kPi * s / 1200.0) +
                      c.noise.thermal_arcsec_per_degC * (-2.0 * s / 3600.0);
    EXPECT_LT((injected_arcsec(sky, t) - want).norm(), 1e-6) << s;
    EXPECT_NEAR(sky.detector_temp_degC(t), 10.0 - 2.0 * s / 3600.0, 1e-12);
  }
  const sim::InjectedClassStats st = sky.injected_class_stats();
  EXPECT_EQ(st.count, 5u);
  EXPECT_EQ(st.std_arcsec[0], Vec3::Zero());  // no white noise configured
  const nlohmann::json j = sky.truth_json();
  EXPECT_EQ(j["noise_arcsec"]["pixel"]["period_s"], 8.0);
  EXPECT_EQ(j["detector_temperature"]["profile"], "ramp");
  EXPECT_EQ(j["injected_std_arcsec"]["samples"], 5);
}

TEST(SimClasses, TelemetryCarriesTheTemperatureInTenthsOfADegree) {
  sim::SkyConfig c;
  c.temperature.kind = sim::TemperatureProfile::Kind::sine;
  c.temperature.start_degC = -5.0;
  c.temperature.amplitude_degC = 10.0;
  c.temperature.period_s = 7200.0;
  sim::TrackerResponder r(c, {}, nsp::ProtocolConfig{});
  const UtcNs t0 = utc("2026-12-18T19:00:00Z");
  EXPECT_EQ(r.detector_temp_raw(t0), -50);  // -5.0 deg C at the first sample
  const UtcNs quarter{t0.ns + 1800 * kNsPerSecond};
  EXPECT_EQ(r.detector_temp_raw(quarter), 50);  // -5 + 10
  EXPECT_DOUBLE_EQ(nsp::kDetectorTempDegCPerCount, 0.1);
  // The default profile is the simulator's night cooling: 12 deg C toward 2, 3 h time constant.
  sim::TrackerResponder d(sim::SkyConfig{}, {}, nsp::ProtocolConfig{});
  EXPECT_EQ(d.detector_temp_raw(t0), 120);
  EXPECT_EQ(d.detector_temp_raw(UtcNs{t0.ns + 3 * 3600 * kNsPerSecond}),
            std::lround(10.0 * (2.0 + 10.0 * std::exp(-1.0))));
}

namespace {
sim::SimOptions parse(std::vector<std::string> args) {
  CLI::App app;
  sim::SimOptions o;
  sim::add_model_options(app, o);
  std::reverse(args.begin(), args.end());
  app.parse(args);
  sim::finish_model_options(o);
  return o;
}
}  // namespace

TEST(SimClasses, CommandLineOptions) {
  const sim::SimOptions o = parse({"--pixel-arcsec",
                                   "2",
                                   "2",
                                   "20",
                                   "--pixel-period-s",
                                   "7.5",
                                   "--fov-arcsec",
                                   "1",
                                   "1",
                                   "10",
                                   "--fov-period-s",
                                   "1500",
                                   "--thermal-arcsec-per-degC",
                                   "0.5",
                                   "0.5",
                                   "5",
                                   "--temp-profile",
                                   "sine",
                                   "--temp-amplitude-degC",
                                   "8",
                                   "--temp-period-s",
                                   "3600",
                                   "--leap-midnight",
                                   "2017-01-01T00:00:00Z"});
  EXPECT_EQ(o.gen.sky.noise.pixel_arcsec, Vec3(2.0, 2.0, 20.0));
  EXPECT_EQ(o.gen.sky.noise.pixel_period_s, 7.5);
  EXPECT_EQ(o.gen.sky.noise.fov_arcsec, Vec3(1.0, 1.0, 10.0));
  EXPECT_EQ(o.gen.sky.noise.thermal_arcsec_per_degC, Vec3(0.5, 0.5, 5.0));
  EXPECT_TRUE(o.gen.telemetry);  // implied by the thermal coefficient
  EXPECT_EQ(o.gen.sky.temperature.kind, sim::TemperatureProfile::Kind::sine);
  EXPECT_EQ(o.gen.sky.temperature.amplitude_degC, 8.0);
  ASSERT_TRUE(o.gen.leap_midnight);
  EXPECT_EQ(o.gen.leap_midnight->ns, utc("2017-01-01T00:00:00Z").ns);
  EXPECT_FALSE(parse({}).gen.telemetry);
  EXPECT_THROW(parse({"--temp-profile", "warm"}), CLI::ValidationError);
  EXPECT_THROW(parse({"--pixel-period-s", "0"}), CLI::ValidationError);
  // Not midnight, and a midnight after which no leap second was inserted.
  EXPECT_THROW(parse({"--leap-midnight", "2017-01-01T00:00:01Z"}), CLI::ValidationError);
  EXPECT_THROW(parse({"--leap-midnight", "2026-01-01T00:00:00Z"}), CLI::ValidationError);
}

TEST(SimClasses, LeapMidnightRepeatsTheLastSecondsTags) {
  nightsky::test::TempDir dir;
  sim::GeneratorConfig g;
  g.start = utc("2016-12-31T23:50:00Z");
  g.duration_s = 1200.0;
  g.rate_hz = 2.0;
  g.leap_midnight = utc("2017-01-01T00:00:00Z");
  g.sky.noise.white_arcsec = Vec3(1.0, 1.0, 1.0);
  const std::string path = (dir / "leap.cap").string();
  const auto res = sim::generate_capture(g, path);
  EXPECT_EQ(res.truth["leap_midnight_utc"], "2017-01-01T00:00:00.000Z");
  // Requests (tx records) tagged in 23:59:59: two before midnight and two during 23:59:60.
  auto reader = CaptureReader::open(path);
  ASSERT_TRUE(reader) << reader.error().to_string();
  const std::int64_t last_second = utc("2016-12-31T23:59:59Z").ns;
  int in_last_second = 0, after = 0;
  CaptureRecord r;
  for (;;) {
    const auto more = reader.value().next(r);
    ASSERT_TRUE(more) << more.error().to_string();
    if (!more.value()) break;
    if (r.dir != CaptureRecord::Dir::tx) continue;
    if (r.t_ns >= last_second && r.t_ns < last_second + kNsPerSecond) ++in_last_second;
    if (r.t_ns >= utc("2017-01-01T00:00:00Z").ns) ++after;
  }
  EXPECT_EQ(in_last_second, 4);
  EXPECT_EQ(after, 2 * 599);  // 600 s after midnight, the first second's tags moved back
  // Replayed, the repeated second is read as the leap second (method.md section 2): no 15"
  // step about the pole, the injected 1" comes back.
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  ASSERT_TRUE(replay_captures({path}, p));
  p.finish();
  const nlohmann::json s = p.stats_json();
  EXPECT_EQ(s["samples"]["accepted"], 2400);
  for (const char* axis : {"x", "y", "z"})
    EXPECT_NEAR(s["error_arcsec"][axis]["std"].get<double>(), 1.0, 0.05) << axis;
}

TEST(SimClasses, NightPlanCarriesTheTemperatureTheEstimatorFits) {
  // 2 h at 1 Hz, white 1", 0.5 "/deg C against a +-5 deg C cycle of 40 min: the estimator's
  // thermal slope from the NightPlan's temperatures.
  sim::SkyConfig c;
  c.noise.white_arcsec = Vec3(1.0, 1.0, 1.0);
  c.noise.thermal_arcsec_per_degC = Vec3(0.5, 0.5, 0.5);
  c.temperature.kind = sim::TemperatureProfile::Kind::sine;
  c.temperature.amplitude_degC = 5.0;
  c.temperature.period_s = 2400.0;
  nightsky::test::NightPlan plan;
  plan.start = utc("2026-12-18T19:00:00Z");
  plan.n = 7200;
  plan.period_s = 1.0;
  const auto night = nightsky::test::simulate_night(c, plan);
  Estimator est(EstimatorConfig{}, EarthConfig{});
  for (const auto& s : night) est.add(s.t, s.C_body_gcrs, s.detector_temp_degC);
  const EstimatorSummary sum = est.summary(Estimator::Scope::without_windows);
  ASSERT_TRUE(sum.thermal);
  for (std::size_t a = 0; a < 3; ++a) {
    const double b = sum.thermal->axis[a].slope_rad_per_degC * kArcsecPerRad;
    std::printf("NightPlan thermal slope axis %zu: %.4f \"/degC (injected 0.5)\n", a, b);
    EXPECT_NEAR(b, 0.5, 0.02);
  }
}
