// Tier 1: the incremental estimator against the independent exact two-pass computation
// (method.md section 4: every figure to 0.001" or 0.01 %, whichever is larger), and the paper's
// claims about what the result must not depend on.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>

#include "nightsky/core/units.hpp"
#include "nightsky/estimator/estimator.hpp"
#include "support/sim_night.hpp"
#include "support/two_pass.hpp"

using namespace nightsky;
using namespace nightsky::test;

namespace {

struct NightRun {
  EstimatorSummary summary;
  EstimatorSummary summary_without_windows;
  RefResult ref;
  RefAxes ref_axes;  ///< Dec scatter and RA rates of the reference's inliers
  std::size_t ref_outliers = 0;
};

/// Runs the estimator and the two-pass reference (with its own iterative gate about its final R).
/// dat_ref: TAI - UTC at the first sample for the reference's UT1 (method.md section 2); < 0:
/// each sample's own (a night without a leap second).
NightRun run_both(const std::vector<NightSample>& night, const EstimatorConfig& ecfg,
                  const EarthConfig& earth = {}, double dat_ref = -1.0) {
  Estimator est(ecfg, earth);
  for (const auto& s : night) est.add(s.t, s.C_body_gcrs);
  NightRun r;
  r.summary = est.summary();
  r.summary_without_windows = est.summary(Estimator::Scope::without_windows);
  std::vector<M3> all;
  for (const auto& s : night)
    all.push_back(ref_M({s.t.ns, s.C_body_gcrs, s.leap_extra_s},
                        ecfg.aberration == AberrationMode::annual, earth.dut1_s, earth.xp_arcsec,
                        earth.yp_arcsec, dat_ref));
  std::vector<std::size_t> kept(all.size());
  for (std::size_t i = 0; i < kept.size(); ++i) kept[i] = i;
  const auto matrices = [&](const std::vector<std::size_t>& idx) {
    std::vector<M3> Ms;
    for (std::size_t i : idx) Ms.push_back(all[i]);
    return Ms;
  };
  for (int iter = 0; iter < 10; ++iter) {
    const RefResult rr = ref_two_pass(matrices(kept));
    std::vector<std::size_t> next;
    for (std::size_t i = 0; i < all.size(); ++i)
      if (ref_log(all[i] * rr.R.transpose()).norm() * kAs <= ecfg.outlier_gate_arcsec)
        next.push_back(i);
    const bool stable = next.size() == kept.size();
    kept = std::move(next);
    if (stable) break;
  }
  r.ref = ref_two_pass(matrices(kept));
  r.ref_outliers = all.size() - kept.size();
  std::vector<std::int64_t> t;
  std::vector<M3> cirs;
  for (std::size_t i : kept) {
    t.push_back(night[i].t.ns);
    cirs.push_back(ref_body_cirs(night[i].t.ns, all[i], earth.dut1_s, earth.xp_arcsec,
                                 earth.yp_arcsec, dat_ref, night[i].leap_extra_s));
  }
  r.ref_axes = ref_axes(t, cirs);
  return r;
}

/// Worst |estimate - reference| per figure over the checks of one test, printed at its end (the
/// agreement the method promises, method.md section 4, as measured).
std::map<std::string, double>& worst() {
  static std::map<std::string, double> w;
  return w;
}
void note(const std::string& figure, double got, double want) {
  double& w = worst()[figure];
  w = std::max(w, std::abs(got - want));
}
void print_worst(const char* night) {
  std::printf("[agreement] %s:", night);
  for (const auto& [figure, dev] : worst()) std::printf(" %s=%.2e\"", figure.c_str(), dev);
  std::printf("\n");
  worst().clear();
}

void expect_stats(const std::optional<SeriesStats>& got, const RefStats& want, const char* what) {
  ASSERT_TRUE(got.has_value()) << what;
  const std::string w(what);
  note(w + ".mean", got->mean_arcsec, want.mean);
  note(w + ".rms", got->rms_arcsec, want.rms);
  note(w + ".std", got->std_arcsec, want.std);
  note(w + ".3s", got->three_sigma_arcsec, want.three_sigma);
  note(w + ".max", got->max_abs_arcsec, want.max_abs);
  EXPECT_NEAR(got->mean_arcsec, want.mean, tolerance(want.mean)) << what << " mean";
  EXPECT_NEAR(got->rms_arcsec, want.rms, tolerance(want.rms)) << what << " rms";
  EXPECT_NEAR(got->std_arcsec, want.std, tolerance(want.std)) << what << " std";
  EXPECT_NEAR(got->three_sigma_arcsec, want.three_sigma, tolerance(want.three_sigma))
      << what << " 3sigma";
  EXPECT_NEAR(got->max_abs_arcsec, want.max_abs, tolerance(want.max_abs)) << what << " max";
}

void expect_agree(const NightRun& r) {
  const ErrorFigures& f = r.summary.figures;
  ASSERT_EQ(f.count, r.ref.n);
  EXPECT_EQ(r.summary.rejected[Rejection::outlier], r.ref_outliers);
  const char* names[3] = {"x", "y", "z"};
  const char* angle_names[3] = {"alpha", "beta", "epsilon"};
  for (int k = 0; k < 3; ++k) {
    expect_stats(f.error[static_cast<std::size_t>(k)], r.ref.err[static_cast<std::size_t>(k)],
                 names[k]);
    expect_stats(f.axis_angle[static_cast<std::size_t>(k)], r.ref.ang[static_cast<std::size_t>(k)],
                 angle_names[k]);
  }
  ASSERT_TRUE(f.cross_boresight);
  note("cross.rms", f.cross_boresight->rms_arcsec, r.ref.cross_rms);
  note("cross.3s", f.cross_boresight->three_sigma_arcsec, r.ref.cross_3s);
  EXPECT_NEAR(f.cross_boresight->rms_arcsec, r.ref.cross_rms, tolerance(r.ref.cross_rms));
  EXPECT_NEAR(f.cross_boresight->three_sigma_arcsec, r.ref.cross_3s, tolerance(r.ref.cross_3s));
  EXPECT_LT(rad_to_arcsec(so3_log(f.C_body_itrs_opt * r.ref.R.transpose()).norm()), 0.001);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& axis = r.summary.axes[k];
    ASSERT_TRUE(axis.dec_std_arcsec && axis.ra_rate_rad_s) << names[k];
    const double dec_ref = r.ref_axes.dec_std_arcsec[k];
    EXPECT_NEAR(*axis.dec_std_arcsec, dec_ref, tolerance(dec_ref)) << names[k] << " dec std";
    note(std::string("dec_std.") + names[k], *axis.dec_std_arcsec, dec_ref);
    const double rate_ref = r.ref_axes.ra_rate_rad_s[k];
    EXPECT_NEAR(*axis.ra_rate_rad_s, rate_ref, 1e-4 * std::abs(rate_ref)) << names[k] << " RA rate";
  }
  ASSERT_TRUE(r.summary.earth_rate.measured_rad_s);
  EXPECT_EQ(*r.summary.earth_rate.measured_rad_s, *r.summary.axes[2].ra_rate_rad_s);
  // Without windows: the same global figures, and no window computed.
  const EstimatorSummary& g = r.summary_without_windows;
  EXPECT_TRUE(g.windows.empty());
  ASSERT_TRUE(g.figures.cross_boresight);
  EXPECT_EQ(g.figures.cross_boresight->rms_arcsec, f.cross_boresight->rms_arcsec);
  EXPECT_EQ(g.figures.error[2]->std_arcsec, f.error[2]->std_arcsec);
  EXPECT_EQ(g.accepted, r.summary.accepted);
}

sim::SkyConfig base_sky() {
  sim::SkyConfig c;
  c.noise.white_arcsec = Vec3(5.0, 5.0, 55.0);
  c.seed = 42;
  return c;
}

const UtcNs kDusk = utc("2026-12-18T17:00:00Z");

}  // namespace

TEST(EstimatorVsTwoPass, NoisyNightWithOutliersAgreesOnEveryFigure) {
  const auto night = simulate_night(base_sky(), kDusk, 24000, 1.5, 997, 13);
  const NightRun r = run_both(night, EstimatorConfig{});
  EXPECT_GT(r.ref_outliers, 20u);
  expect_agree(r);
}

TEST(EstimatorVsTwoPass, SlowDriftAndFewSamplesStillAgree) {
  sim::SkyConfig c = base_sky();
  c.noise.slow_arcsec = Vec3(8.0, -6.0, 30.0);
  c.noise.slow_period_s = 4 * 3600.0;
  expect_agree(run_both(simulate_night(c, kDusk, 9000, 4.0), EstimatorConfig{}));
  // Still in the exact phase (fewer samples than its capacity).
  expect_agree(run_both(simulate_night(c, kDusk, 300, 10.0), EstimatorConfig{}));
}

TEST(EstimatorVsTwoPass, RollingWindowsUseTheirOwnFrame) {
  sim::SkyConfig c = base_sky();
  c.noise.slow_arcsec = Vec3(20.0, 0.0, 0.0);
  c.noise.slow_period_s = 3 * 3600.0;
  const auto night = simulate_night(c, kDusk, 7200, 1.0);
  EstimatorConfig ecfg;
  ecfg.windows_s = {600.0, 3600.0};
  const NightRun r = run_both(night, ecfg);
  ASSERT_EQ(r.summary.windows.size(), 2u);
  for (const auto& w : r.summary.windows) {
    std::vector<M3> Ms;
    for (const auto& s : night)
      if (s.t.ns > night.back().t.ns - static_cast<std::int64_t>(w.seconds * 1e9))
        Ms.push_back(ref_M({s.t.ns, s.C_body_gcrs}, true));
    const RefResult ref = ref_two_pass(Ms);
    ASSERT_EQ(w.figures.count, ref.n);
    for (std::size_t k = 0; k < 3; ++k) expect_stats(w.figures.error[k], ref.err[k], "window");
  }
  // The slow 20" error makes the hour's x sigma larger than the last ten minutes'.
  EXPECT_GT(r.summary.windows[1].figures.error[0]->std_arcsec,
            r.summary.windows[0].figures.error[0]->std_arcsec);
}

TEST(EstimatorStartup, SurvivesAnOutlierAsTheVeryFirstSample) {
  // Samples 0, 7, 14, ... are misidentifications: the very first one among them.
  const auto night = simulate_night(base_sky(), kDusk, 3000, 2.0, 7, 0);
  const NightRun r = run_both(night, EstimatorConfig{});
  EXPECT_EQ(r.summary.rejected[Rejection::outlier], 429u);
  expect_agree(r);
  EXPECT_NEAR(r.summary.figures.error[0]->std_arcsec, 5.0, 0.3);
}

// Nights on which the final frame moves far from where early samples first met it: a mount
// drift, slow periodic errors (20-60" over tens of minutes to hours), a long gap, and all of
// them together (method.md section 4: every figure about the final R, to 0.001" / 0.01 %).
namespace {

void expect_night(const char* name, const sim::SkyConfig& c, const NightPlan& plan,
                  std::size_t outlier_every = 0) {
  auto night = simulate_night(c, plan);
  if (outlier_every > 0) {
    // Misidentifications among them: the gate must reject the same ones as the reference's.
    sim::SkyModel sky(c);
    for (std::size_t i = outlier_every / 2; i < night.size(); i += outlier_every)
      night[i].C_body_gcrs =
          *tracker_to_C_body_gcrs(sky.outlier_quaternion(night[i].t), c.convention);
  }
  const NightRun r = run_both(night, EstimatorConfig{});
  expect_agree(r);
  print_worst(name);
}

NightPlan plan(std::size_t n, double period_s) {
  NightPlan p;
  p.start = kDusk;
  p.n = n;
  p.period_s = period_s;
  return p;
}

}  // namespace

TEST(EstimatorVsTwoPass, MountDriftOneArcsecPerHour) {
  sim::SkyConfig c = base_sky();
  c.noise.drift_arcsec_per_h = Vec3(1.0, -0.7, 1.0);
  expect_night("drift 1\"/h", c, plan(14400, 2.5));
}

TEST(EstimatorVsTwoPass, MountDriftEightArcsecPerHour) {
  sim::SkyConfig c = base_sky();
  c.noise.drift_arcsec_per_h = Vec3(8.0, -6.0, 8.0);
  expect_night("drift 8\"/h", c, plan(14400, 2.5));
  // A quieter sensor: the drift is many sigma.
  c.noise.white_arcsec = Vec3(1.5, 1.5, 12.0);
  c.seed = 7;
  expect_night("drift 8\"/h, 1.5\" noise", c, plan(12000, 3.0));
}

TEST(EstimatorVsTwoPass, SlowPeriodicErrors) {
  sim::SkyConfig c = base_sky();
  c.noise.slow_arcsec = Vec3(60.0, -40.0, 20.0);
  c.noise.slow_period_s = 40 * 60.0;
  expect_night("periodic 60\" / 40 min", c, plan(12000, 2.0));
  c.noise.slow_arcsec = Vec3(20.0, 30.0, 60.0);
  c.noise.slow_period_s = 3 * 3600.0;
  c.seed = 3;
  expect_night("periodic 20-60\" / 3 h", c, plan(12000, 3.0));
}

TEST(EstimatorVsTwoPass, LongGap) {
  sim::SkyConfig c = base_sky();
  c.noise.drift_arcsec_per_h = Vec3(3.0, 2.0, 0.0);
  NightPlan p = plan(16000, 2.0);
  p.gap_start_s = 2 * 3600.0;
  p.gap_s = 2 * 3600.0;
  expect_night("2 h gap", c, p);
}

TEST(EstimatorVsTwoPass, DriftPeriodicGapAndOutliersTogether) {
  sim::SkyConfig c = base_sky();
  c.noise.drift_arcsec_per_h = Vec3(-8.0, 5.0, 4.0);
  c.noise.slow_arcsec = Vec3(30.0, 25.0, -50.0);
  c.noise.slow_period_s = 5400.0;
  c.seed = 11;
  NightPlan p = plan(15000, 2.4);
  p.gap_start_s = 3 * 3600.0;
  p.gap_s = 2 * 3600.0;
  expect_night("combined", c, p, 211);
}

// method.md section 2: a night across the leap second inserted at the end of 2016-12-31. The sky
// runs UT1 smoothly through 23:59:60; the tags are POSIX as Linux gives them (23:59:59 repeated).
// Holding UT1 - UTC constant instead would put a 15" step about the pole into the errors.
TEST(EstimatorVsTwoPass, NightAcrossAnInsertedLeapSecond) {
  sim::SkyConfig c = base_sky();
  c.dut1_true_s = 0.35;
  EarthConfig earth;
  earth.dut1_s = 0.35;  // UT1 - UTC at the first sample, as an IERS bulletin would give it
  NightPlan leap = plan(14400, 0.5);
  leap.start = utc("2016-12-31T23:00:00Z");
  leap.leap_midnight = utc("2017-01-01T00:00:00Z");
  const auto night = simulate_night(c, leap);
  std::size_t in_leap = 0;
  for (const auto& s : night) in_leap += s.leap_extra_s > 0.0 ? 1u : 0u;
  EXPECT_EQ(in_leap, 2u);  // two samples tagged 1483228799.0 and .5 a second time
  const double dat_ref = ref_dat(night.front().t.ns);
  EXPECT_EQ(dat_ref, 36.0);
  const NightRun r = run_both(night, EstimatorConfig{}, earth, dat_ref);
  expect_agree(r);
  print_worst("across 2016-12-31 23:59:60");

  // The same night a year later (no leap second), same noise: the same figures.
  NightPlan plain = plan(14400, 0.5);
  plain.start = utc("2017-12-31T23:00:00Z");
  const NightRun p = run_both(simulate_night(c, plain), EstimatorConfig{}, earth);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(r.summary.figures.error[k]->std_arcsec, p.summary.figures.error[k]->std_arcsec,
                0.001)
        << k;
    EXPECT_NEAR(r.summary.figures.error[k]->max_abs_arcsec,
                p.summary.figures.error[k]->max_abs_arcsec, 0.001)
        << k;
    EXPECT_NEAR(r.summary.figures.axis_angle[k]->mean_arcsec,
                p.summary.figures.axis_angle[k]->mean_arcsec, 0.001)
        << k;
    note("vs_no_leap.std", r.summary.figures.error[k]->std_arcsec,
         p.summary.figures.error[k]->std_arcsec);
  }
  EXPECT_NEAR(r.summary.figures.cross_boresight->rms_arcsec,
              p.summary.figures.cross_boresight->rms_arcsec, 0.001);
  print_worst("leap night vs the night without");

  // And the step the old rule (UT1 - UTC constant) would have left: the test can see it.
  std::vector<M3> step;
  for (const auto& s : night)
    step.push_back(ref_M({s.t.ns, s.C_body_gcrs, s.leap_extra_s}, true, earth.dut1_s));
  const RefResult old_rule = ref_two_pass(step);
  EXPECT_GT(std::hypot(old_rule.err[0].std, old_rule.err[1].std) -
                std::hypot(r.ref.err[0].std, r.ref.err[1].std),
            1.0);
}
