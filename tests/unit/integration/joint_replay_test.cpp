// nightsky-replay --joint's path (run_joint) over the simulator's captures of one mount: the
// figures against the simulator's truth (sim::generate_mount_captures' sidecars).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/config/config.hpp"
#include "nightsky/core/rotation.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/joint/joint_json.hpp"
#include "nightsky/joint/joint_replay.hpp"
#include "nightsky/sim/mount_model.hpp"
#include "support/cut_capture.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

sim::MountConfig acceptance_mount(double hours, std::size_t trackers) {
  sim::SimOptions model;
  model.gen.duration_s = hours * 3600.0;
  model.gen.rate_hz = 1.0;
  model.gen.sky.seed = 11;
  sim::MountOptions mo;
  mo.trackers = trackers;
  mo.noise = {5, 5, 55, 3, 3, 30, 8, 8, 80};
  mo.noise.resize(3 * trackers);
  return sim::make_mount_config(model, mo);
}

std::vector<std::string> paths_of(const test::TempDir& dir, std::size_t n) {
  std::vector<std::string> p;
  for (std::size_t k = 0; k < n; ++k)
    p.push_back(sim::tracker_capture_path((dir / "night.cap").string(), k + 1));
  return p;
}

// The acceptance plate through captures: 8 h at 1 Hz, three co-aligned trackers, every sample
// through the real decoder and estimator. Own std within 5 % of the realised own noise per body
// axis, the common part about east and north within 10 % of its realised std, the document's
// shape as docs/joint-json.md.
TEST(JointReplay, ThreeTrackersFromCapturesMatchTheSimulatorsTruth) {
  test::TempDir dir("nightsky-joint");
  const auto cfg = acceptance_mount(8.0, 3);
  const auto paths = paths_of(dir, 3);
  const auto truth = sim::generate_mount_captures(cfg, paths);
  const auto run = run_joint(paths, JointOptions{});
  ASSERT_TRUE(run) << run.error();
  ASSERT_TRUE(run->figures);
  const JointFigures& f = *run->figures;
  EXPECT_NEAR(run->max_skew_s, 0.5, 1e-12);  // half the 1 s period recorded in the captures
  EXPECT_GE(f.epochs, 28700u);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto own_truth = truth.truth["trackers"][k]["own_std_arcsec"];
    for (std::size_t a = 0; a < 3; ++a) {
      ASSERT_TRUE(f.own[k][a].std_rad) << k << a;
      const double est = *f.own[k][a].std_rad * kArcsecPerRad, t = own_truth[a].get<double>();
      EXPECT_NEAR(est / t, 1.0, 0.05) << "tracker " << k << " axis " << a;
    }
  }
  ASSERT_TRUE(f.common_enu.has_value() == false);  // no [site] recorded: ITRS axes only
  const auto doc = make_joint_json(*run);
  EXPECT_EQ(doc["schema"], "nightsky-joint/1");
  EXPECT_EQ(doc["trackers"].size(), 3u);
  EXPECT_EQ(doc["pairs"].size(), 3u);
  EXPECT_EQ(doc["assumption"], "three or more trackers: N-cornered hat");
  EXPECT_TRUE(doc["checks"]["single_equals_own_plus_common"].get<bool>())
      << doc["checks"]["reasons"].dump();
  for (const auto& t : doc["trackers"]) {
    EXPECT_TRUE(t["own"]["x"]["std"].is_number());
    EXPECT_EQ(t["own"]["x"]["std_ci95"].size(), 2u);
    EXPECT_TRUE(t["single"]["x"]["std"].is_number());
    EXPECT_EQ(t["boresight_itrs"].size(), 3u);
  }
  // With the site given ([site] of a configuration), east/north/up: the horizontal axes carry
  // the tilt, where the trackers' roll noise does not reach: within 10 % of the truth.
  const std::string toml = (dir / "site.toml").string();
  {
    std::ofstream o(toml);
    o << "[site]\nlatitude_deg = " << cfg.base.sky.site.latitude_deg
      << "\nlongitude_deg = " << cfg.base.sky.site.longitude_deg << "\n";
  }
  const auto with_site = run_joint(paths, JointOptions{toml, {}, std::nullopt, {}});
  ASSERT_TRUE(with_site) << with_site.error();
  ASSERT_TRUE(with_site->figures && with_site->figures->common_enu);
  const auto& enu = *with_site->figures->common_enu;
  for (std::size_t a = 0; a < 2; ++a) {
    const char* key = a == 0 ? "east" : "north";
    ASSERT_TRUE(enu[a].std_rad) << key;
    EXPECT_NEAR(
        *enu[a].std_rad * kArcsecPerRad / truth.truth["common_std_arcsec"][key].get<double>(), 1.0,
        0.10)
        << key;
  }
}

// Two trackers: the pair's relative std per ITRS axis within 3 % of the truth (the sum of both
// trackers' realised own variances, carried into ITRS by their mountings), and the document says
// that the split is the equal-trackers assumption.
TEST(JointReplay, TwoTrackersPairRelativeStdMatchesTruth) {
  test::TempDir dir("nightsky-joint2");
  const auto cfg = acceptance_mount(2.0, 2);
  const auto paths = paths_of(dir, 2);
  const auto truth = sim::generate_mount_captures(cfg, paths);
  const auto run = run_joint(paths, JointOptions{});
  ASSERT_TRUE(run) << run.error();
  ASSERT_TRUE(run->figures);
  Mat3 D = Mat3::Zero();
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& q = truth.trackers[k].truth["q_body_itrs"];
    const Mat3 R = dcm_from_quat(
        Quat{q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>()});
    Vec3 s2;
    for (int a = 0; a < 3; ++a) {
      const double s =
          truth.truth["trackers"][k]["own_std_arcsec"][static_cast<std::size_t>(a)].get<double>();
      s2[a] = s * s;
    }
    D += R.transpose() * s2.asDiagonal() * R;
  }
  const PairFigures& p = run->figures->pairs.at(0);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(p.relative_std_rad[a] * kArcsecPerRad / std::sqrt(D(a, a)), 1.0, 0.03) << a;
  const auto doc = make_joint_json(*run);
  EXPECT_EQ(doc["assumption"], "two trackers: equal trackers assumed");
}

// The clock's part of the common motion: a host clock running fast turns every tracker about the
// Earth's axis (ITRS z) by -w r t; with a tilt about north (which has an ITRS z component) the
// truth's z std depends on that sign. Quiet trackers, so that the common part is measured well.
TEST(JointReplay, ClockRateAndTiltAddUpAsTheTruthSays) {
  test::TempDir dir("nightsky-joint-clock");
  sim::SimOptions model;
  model.gen.duration_s = 3600.0;
  model.gen.rate_hz = 1.0;
  sim::MountOptions mo;
  mo.trackers = 3;
  mo.noise = {1, 1, 1, 1, 1, 1, 1, 1, 1};
  mo.tilt = {0.0, 20.0, 0.0};
  mo.tilt_period_s = 7200.0;
  mo.walk_arcsec_per_sqrt_h = 0.0;
  mo.clock_rate_ppm = 300.0;
  const auto paths = paths_of(dir, 3);
  const auto truth = sim::generate_mount_captures(sim::make_mount_config(model, mo), paths);
  const auto run = run_joint(paths, JointOptions{});
  ASSERT_TRUE(run && run->figures);
  for (std::size_t a = 0; a < 3; ++a) {
    const char* key[] = {"x", "y", "z"};
    const auto& h = run->figures->common_itrs[a];
    ASSERT_TRUE(h.std_rad) << key[a];
    EXPECT_NEAR(*h.std_rad * kArcsecPerRad / truth.truth["common_std_arcsec"][key[a]].get<double>(),
                1.0, 0.02)
        << key[a];
  }
}

// A night split into two sessions (a daemon restart, new_session): tracker 0's capture cut before
// a request into two files, each with the header and its own recorded configuration (the second
// with another [spec]). The split night's figures are the unsplit night's, exactly (the same
// records through one pipeline, file after file), and the differing keys are named.
TEST(JointReplay, ATrackersNightSplitIntoSessionsGivesTheUnsplitFigures) {
  test::TempDir dir("nightsky-joint-split");
  sim::SimOptions model;
  model.gen.duration_s = 1200.0;
  model.gen.rate_hz = 1.0;
  sim::MountOptions mo;
  mo.trackers = 3;
  mo.noise = {5, 5, 55, 3, 3, 30, 8, 8, 80};
  const auto paths = paths_of(dir, 3);
  (void)sim::generate_mount_captures(sim::make_mount_config(model, mo), paths);
  // The recorded configuration of both halves: the defaults (what the whole night replays under),
  // the second half's [spec] differing.
  Config second;
  second.spec.cross_boresight_1sigma_arcsec = 7.0;
  const auto halves = test::cut_capture(paths[0]);
  ASSERT_FALSE(halves.cut_t.empty());
  const auto ev = [](const std::string& t, const ConfigEvent& c) {
    return t + " ev " + format_event(c) + "\n";
  };
  const std::string part1 =
      halves.header + ev(halves.first_t, ConfigEvent{"test", to_toml(Config{})}) + halves.first;
  const std::string part2 =
      halves.header + ev(halves.cut_t, ConfigEvent{"test", to_toml(second)}) + halves.second;
  const std::string s1 = (dir / "s1.cap").string(), s2 = (dir / "s2.cap").string();
  std::ofstream(s1) << part1;
  std::ofstream(s2) << part2;

  const auto whole = run_joint(paths, JointOptions{});
  const auto split = run_joint_nights({{s1, s2}, {paths[1]}, {paths[2]}}, JointOptions{});
  ASSERT_TRUE(whole && whole->figures);
  ASSERT_TRUE(split && split->figures) << (split ? "" : split.error());
  EXPECT_GT(split->figures->epochs, 1100u);
  EXPECT_EQ(split->figures->epochs, whole->figures->epochs);
  EXPECT_EQ(split->trackers[0].summary.accepted, whole->trackers[0].summary.accepted);
  EXPECT_EQ(split->trackers[0].inputs, (std::vector<std::string>{s1, s2}));
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t a = 0; a < 3; ++a) {
      EXPECT_EQ(split->figures->own[k][a].variance, whole->figures->own[k][a].variance) << k << a;
      EXPECT_EQ(split->trackers[k].summary.figures.error[a]->std_arcsec,
                whole->trackers[k].summary.figures.error[a]->std_arcsec)
          << k << a;
    }
  for (std::size_t a = 0; a < 3; ++a)
    EXPECT_EQ(split->figures->common_itrs[a].variance, whole->figures->common_itrs[a].variance);
  // The night is judged under the first session's [spec]; the second's is named.
  EXPECT_EQ(split->trackers[0].config.spec.cross_boresight_1sigma_arcsec,
            Config{}.spec.cross_boresight_1sigma_arcsec);
  std::ostringstream notes;
  for (const auto& n : split->trackers[0].notes) notes << n << "\n";
  EXPECT_NE(notes.str().find("s2.cap recorded another configuration"), std::string::npos)
      << notes.str();
  EXPECT_NE(notes.str().find("cross_boresight"), std::string::npos) << notes.str();
  ASSERT_EQ(split->trackers[0].session_notes.size(), 1u);
  EXPECT_NE(split->trackers[0].session_notes[0].find("s2.cap"), std::string::npos);
  EXPECT_TRUE(split->trackers[1].session_notes.empty());
}

TEST(JointReplay, NeedsTwoInputsAndNamesAnUnreadableOne) {
  EXPECT_FALSE(run_joint({"/nonexistent.cap"}, JointOptions{}));
  const auto r = run_joint({"/nonexistent-a.cap", "/nonexistent-b.cap"}, JointOptions{});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("nonexistent-a.cap"), std::string::npos) << r.error();
}

}  // namespace
}  // namespace nightsky
