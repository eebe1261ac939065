// Three nightskyd daemons on simulated trackers of one mount, each daemon with [acquisition]
// align_to_utc at 10 Hz, then `nightsky-replay --joint` of their session directories; the joint
// figures against the simulators' truth. Two plates:
// - a rigid mount: three `nightsky-sim pty` processes (boresights within 3 deg, rolls 40 deg
//   apart, their own white noise, no common motion). The UTC grid makes the three daemons'
//   samples pair within 20 ms (a fifth of the period: daemons at independent phases would pair
//   at about 40 %);
// - a moving mount: one `nightsky-sim pty --trackers 3` serving the same mount (common tilt of a
//   few arcseconds) on three pseudo-terminals, with the truth of the own and common parts.
// Event-driven: the daemons' own counts end the run; the bounds only end a test that has already
// failed (ctest TIMEOUT 240, tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

struct LiveTracker {
  const char* elevation;
  const char* azimuth;
  const char* roll;
  std::array<double, 3> sigma;
  const char* seed;
};

/// A daemon's configuration for the joint tests: 10 Hz on the UTC grid, the clock rules set here
/// (the test VM's clock is not disciplined), `extra` tables after them.
void write_joint_config(DaemonRig& rig, const std::string& extra = {}) {
  rig.write_config(0.1, 1.0, 2.0, extra);
  // The acquisition table is write_config's first: re-open the file and add the key there.
  std::string text = read_file(rig.config);
  text.insert(text.find('\n') + 1, "align_to_utc = true\n");
  std::ofstream(rig.config) << text;
}

/// Waits until every daemon has accepted `n` samples (by its own count), then stops them all.
void run_until_accepted(std::vector<std::unique_ptr<DaemonRig>>& rigs, std::uint64_t n) {
  ASSERT_TRUE(wait_until(
      [&] {
        return std::all_of(rigs.begin(), rigs.end(), [n](const auto& r) {
          return !r->daemon.running() || r->accepted() >= n;
        });
      },
      200s));
  for (auto& rig : rigs) {
    ASSERT_TRUE(rig->daemon.running()) << rig->daemon_log();
    rig->daemon.signal(SIGTERM);
  }
  for (auto& rig : rigs) ASSERT_EQ(rig->daemon.wait_exit(60s), 0) << rig->daemon_log();
}

/// `nightsky-replay --joint --json ARGS`, parsed (null on failure, with the reason in `err`).
nlohmann::json replay_joint(const TempDir& tmp, const std::string& args, std::string& err) {
  const auto r =
      run_command(bin("nightsky-replay") + " --joint --json " + args, tmp.path + "/replay.err");
  err = r.err;
  return r.status == 0 ? parse_or_null(r.out) : nlohmann::json();
}

/// The own std of `own` (a tracker's own.<axis>) holds the truth `sigma`: within twice the
/// half-width of its 95 % interval (a few hundred epochs leave the hat's figures loose), or
/// below its upper bound (`ub_fraction`: what a one-sided 95 % bound from a few hundred epochs
/// may undershoot by; over 30 seeds of the moving plate's captures the lowest was 0.82 of the
/// truth, so 0.7 leaves a margin for nine figures a run).
void expect_own_holds(const nlohmann::json& own, double sigma, const std::string& what,
                      double ub_fraction = 0.7) {
  if (own["std"].is_number()) {
    const double half = 0.5 * (own["std_ci95"][1].get<double>() - own["std_ci95"][0].get<double>());
    EXPECT_LE(std::abs(own["std"].get<double>() - sigma), 2.0 * half) << what << " " << own.dump();
  } else {
    EXPECT_GE(own["upper_bound"].get<double>(), ub_fraction * sigma) << what << " " << own.dump();
  }
}

TEST(JointLive, ThreeDaemonsOnOneMountPairOnTheUtcGrid) {
  TempDir tmp;
  const std::array<LiveTracker, 3> trackers = {{{"90", "0", "0", {5, 5, 55}, "1"},
                                                {"88.5", "120", "40", {3, 3, 30}, "2"},
                                                {"87", "240", "80", {8, 8, 80}, "3"}}};
  std::vector<std::unique_ptr<DaemonRig>> rigs;
  for (std::size_t k = 0; k < trackers.size(); ++k) {
    const std::string dir = tmp.path + "/t" + std::to_string(k);
    std::filesystem::create_directories(dir);
    rigs.push_back(std::make_unique<DaemonRig>(dir));
    DaemonRig& rig = *rigs.back();
    write_joint_config(rig);
    const LiveTracker& t = trackers[k];
    ASSERT_TRUE(rig.start_sim({"--rate-hz", "10", "--elevation-deg", t.elevation, "--azimuth-deg",
                               t.azimuth, "--roll-deg", t.roll, "--noise-arcsec",
                               std::to_string(t.sigma[0]), std::to_string(t.sigma[1]),
                               std::to_string(t.sigma[2]), "--seed", t.seed}))
        << k;
  }
  for (auto& rig : rigs) ASSERT_TRUE(rig->start_daemon()) << rig->daemon_log();
  // A few hundred samples each, by the daemons' own counts.
  run_until_accepted(rigs, 400);
  if (HasFatalFailure()) return;

  std::string inputs, err;
  for (auto& rig : rigs) inputs += " " + current_target(rig->state);
  const auto doc = replay_joint(tmp, "--max-skew-s 0.02" + inputs, err);
  ASSERT_TRUE(doc.is_object()) << err;
  ASSERT_EQ(doc["trackers"].size(), 3u);
  EXPECT_EQ(doc["assumption"], "three or more trackers: N-cornered hat");

  // Pairing: the daemons started a moment apart, so the first and last samples of each do not
  // overlap the others'; of the rest, nearly every one pairs within 20 ms.
  std::uint64_t fewest = ~std::uint64_t{0};
  for (const auto& t : doc["trackers"])
    fewest = std::min(fewest, t["samples"]["accepted"].get<std::uint64_t>());
  const auto epochs = doc["epochs"].get<std::uint64_t>();
  EXPECT_GE(fewest, 400u);
  EXPECT_GE(epochs * 10, fewest * 9) << epochs << " paired of " << fewest;

  for (std::size_t k = 0; k < 3; ++k) {
    const auto& t = doc["trackers"][k];
    std::size_t a = 0;
    for (const char* axis : {"x", "y", "z"}) {
      const double sigma = trackers[k].sigma[a++];
      // The single-tracker std: ~400 samples, a std of a std ~ 3.5 %.
      EXPECT_NEAR(t["single"][axis]["std"].get<double>() / sigma, 1.0, 0.15) << k << axis;
      expect_own_holds(t["own"][axis], sigma, std::to_string(k) + axis);
    }
  }
  // A rigid mount: no common motion. Nothing of the common part is clearly above zero.
  for (const char* axis : {"x", "y", "z"}) {
    const auto& c = doc["common"][axis];
    const double lower = c["std"].is_number() ? c["std_ci95"][0].get<double>() : 0.0;
    EXPECT_LT(lower, 2.0) << axis;
  }
  EXPECT_TRUE(doc["checks"]["single_equals_own_plus_common"].get<bool>()) << doc["checks"].dump();
}

// One simulator serves one moving mount to three daemons: tracker k's own noise (5/5/55",
// 3/3/30", 8/8/80", co-aligned, rolls 40 deg apart) and a common tilt of 5" about east and 4"
// about north (in quadrature, a 20 s period: two cycles in the run) plus the random walk and the
// clock rate error of `capture --trackers`, evaluated at each request's true time. The joint
// replay of the daemons' sessions gives the simulator's truth: the own std per tracker and axis,
// the common std about east and north, and the single-tracker std inflated by the common part;
// and `capture --trackers 3` of the same model gives the same figures.
TEST(JointLive, OneSimulatedMountServedOnThreePtysGivesItsTruth) {
  TempDir tmp;
  const std::string link = tmp.path + "/mount", truth_path = tmp.path + "/mount.truth.json";
  const std::vector<std::string> model = {"--trackers",
                                          "3",
                                          "--rate-hz",
                                          "10",
                                          "--tracker-noise-arcsec",
                                          "5",
                                          "5",
                                          "55",
                                          "3",
                                          "3",
                                          "30",
                                          "8",
                                          "8",
                                          "80",
                                          "--mount-tilt-arcsec",
                                          "5",
                                          "4",
                                          "0",
                                          "--mount-tilt-period-s",
                                          "20",
                                          "--seed",
                                          "7"};
  Child sim;
  std::vector<std::string> argv = {bin("nightsky-sim"), "pty",     "--link", link,
                                   "--truth",           truth_path};
  argv.insert(argv.end(), model.begin(), model.end());
  ASSERT_TRUE(sim.start(argv, tmp.path + "/sim.log"));
  std::vector<std::string> ptys;
  for (int k = 0; k < 3; ++k) {
    const auto line = sim.read_line(120s);
    ASSERT_TRUE(line) << read_file(tmp.path + "/sim.log");
    ptys.push_back(*line);
  }
  EXPECT_NE(ptys[0], ptys[1]);
  EXPECT_NE(ptys[1], ptys[2]);

  const std::string site = "[site]\nlatitude_deg = 35.7\nlongitude_deg = 51.4\n";
  std::vector<std::unique_ptr<DaemonRig>> rigs;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string dir = tmp.path + "/t" + std::to_string(k);
    std::filesystem::create_directories(dir);
    rigs.push_back(std::make_unique<DaemonRig>(dir));
    rigs.back()->link = link + "." + std::to_string(k + 1);  // the simulator's LINK.K
    ASSERT_EQ(std::filesystem::canonical(rigs.back()->link).string(),
              std::filesystem::canonical(ptys[k]).string());
    write_joint_config(*rigs.back(), site);
  }
  for (auto& rig : rigs) ASSERT_TRUE(rig->start_daemon()) << rig->daemon_log();
  run_until_accepted(rigs, 400);
  if (HasFatalFailure()) return;
  // The daemons are gone: the simulator's truth covers exactly the requests they made.
  sim.signal(SIGTERM);
  ASSERT_EQ(sim.wait_exit(60s), 0) << read_file(tmp.path + "/sim.log");
  const auto truth = parse_or_null(read_file(truth_path));
  ASSERT_TRUE(truth.is_object()) << read_file(tmp.path + "/sim.log");
  EXPECT_EQ(truth["schema"], "nightsky-sim-mount/1");
  EXPECT_EQ(truth["mode"], "pty");
  ASSERT_EQ(truth["trackers"].size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(truth["trackers"][k]["pty"], ptys[k]);
    EXPECT_GE(truth["trackers"][k]["injected"]["good"].get<std::uint64_t>(), 400u);
  }
  EXPECT_FALSE(std::filesystem::exists(link + ".1"));  // the links go with the simulator

  std::string inputs, err;
  for (auto& rig : rigs) inputs += " " + current_target(rig->state);
  // The default skew (half the period): a busy machine may delay a request by more than 20 ms,
  // and the motion moves < 0.1" in 50 ms.
  const auto doc = replay_joint(tmp, inputs, err);
  ASSERT_TRUE(doc.is_object()) << err;
  ASSERT_EQ(doc["trackers"].size(), 3u);
  EXPECT_GE(doc["epochs"].get<std::uint64_t>(), 360u);

  const auto& ct = truth["common_std_arcsec"];
  const double ce = ct["east"].get<double>(), cn = ct["north"].get<double>();
  // The simulated common motion is what was asked: about 5 / sqrt 2 and 4 / sqrt 2 over whole
  // cycles (the run covers about two), the up axis nearly still (walk and clock only).
  EXPECT_NEAR(ce, 3.5, 0.8);
  EXPECT_NEAR(cn, 2.8, 0.8);
  EXPECT_LT(ct["up"].get<double>(), 0.5);

  // The common part's std about east and north: within 20 % of the truth. The hat subtracts
  // each tracker's own variance (25 to 64 arcsec^2 on these axes) from its single variance:
  // with ~400 epochs the sample covariances of own noise with the motion and between trackers
  // are ~ sigma^2 / sqrt(400), a few arcsec^2 against the common variance of 8 to 12 arcsec^2,
  // i.e. ~10 % in the std (1 sigma); over 30 seeds of this plate's captures (400 epochs) the
  // ratio's spread was 5 % (east) and 6 % (north), its extremes 0.86 and 1.15.
  const auto expect_common = [](const nlohmann::json& d, double ce_t, double cn_t,
                                const std::string& what) {
    ASSERT_TRUE(d["common"].contains("east")) << what << " (the [site] gives east/north/up)";
    ASSERT_TRUE(d["common"]["east"]["std"].is_number()) << what << d["common"].dump();
    ASSERT_TRUE(d["common"]["north"]["std"].is_number()) << what << d["common"].dump();
    EXPECT_NEAR(d["common"]["east"]["std"].get<double>() / ce_t, 1.0, 0.2) << what;
    EXPECT_NEAR(d["common"]["north"]["std"].get<double>() / cn_t, 1.0, 0.2) << what;
  };
  expect_common(doc, ce, cn, "live");

  for (std::size_t k = 0; k < 3; ++k) {
    const auto& t = doc["trackers"][k];
    const auto& own_t = truth["trackers"][k]["own_std_arcsec"];
    const char* axes[] = {"x", "y", "z"};
    // The quiet tracker's figures come out as upper bounds in about one run in four; over 30
    // seeds of this plate's captures (400 epochs) the lowest bound was 0.82 of the truth.
    for (std::size_t a = 0; a < 3; ++a)
      expect_own_holds(t["own"][axes[a]], own_t[a].get<double>(),
                       "tracker " + std::to_string(k) + " " + axes[a], 0.7);
    // Near the zenith the body x and y axes span the horizontal plane: the single variance on
    // them exceeds the own (the realised truth, over the same draws) by the common variance
    // about east and north, to within the sample cross-covariance of own noise and motion
    // (2 sigma c / sqrt(400) per axis, < 20 % of it at 1 sigma; 11 % over 30 seeds of this
    // plate's captures, extremes 0.77 and 1.30): between half and 1.5 times.
    double inflation = 0.0;
    for (std::size_t a = 0; a < 2; ++a) {
      const double single = t["single"][axes[a]]["std_paired"].get<double>();
      inflation += single * single - std::pow(own_t[a].get<double>(), 2);
    }
    EXPECT_GT(inflation, 0.5 * (ce * ce + cn * cn)) << "tracker " << k;
    EXPECT_LT(inflation, 1.5 * (ce * ce + cn * cn)) << "tracker " << k;
  }
  // The quietest tracker (3"): its single std on x and y visibly inflated, its own std not
  // (expect_own_holds above).
  for (const char* axis : {"x", "y"})
    EXPECT_GT(doc["trackers"][1]["single"][axis]["std"].get<double>(), 1.2 * 3.0) << axis;
  EXPECT_TRUE(doc["checks"]["single_equals_own_plus_common"].get<bool>()) << doc["checks"].dump();

  // The same model through `capture --trackers 3` for as many epochs: the same figures within
  // what two runs of ~400 epochs allow: each own std within the two runs' 95 % half-widths
  // combined, times 1.5 for the nine figures at once (Bonferroni: z 2.77 for 1.96); the common
  // part against the capture's own truth as above.
  const std::string cap = tmp.path + "/night.cap";
  std::string cap_args = " capture -o " + cap + " --duration-s " +
                         std::to_string(doc["epochs"].get<std::uint64_t>() / 10 + 1);
  for (const auto& m : model) cap_args += " " + m;
  const auto gen = run_command(bin("nightsky-sim") + cap_args, tmp.path + "/capture.err");
  ASSERT_EQ(gen.status, 0) << gen.err;
  const auto cap_truth = parse_or_null(read_file(cap + ".truth.json"));
  ASSERT_TRUE(cap_truth.is_object());
  { std::ofstream(tmp.path + "/site.toml") << site; }
  const auto cap_doc =
      replay_joint(tmp,
                   "--config " + tmp.path + "/site.toml " + tmp.path + "/night.1.cap " + tmp.path +
                       "/night.2.cap " + tmp.path + "/night.3.cap",
                   err);
  ASSERT_TRUE(cap_doc.is_object()) << err;
  expect_common(cap_doc, cap_truth["common_std_arcsec"]["east"].get<double>(),
                cap_truth["common_std_arcsec"]["north"].get<double>(), "capture");
  for (std::size_t k = 0; k < 3; ++k) {
    for (const char* axis : {"x", "y", "z"}) {
      const auto& live = doc["trackers"][k]["own"][axis];
      const auto& capd = cap_doc["trackers"][k]["own"][axis];
      if (!live["std"].is_number() || !capd["std"].is_number()) continue;  // an upper bound
      const auto half = [](const nlohmann::json& o) {
        return 0.5 * (o["std_ci95"][1].get<double>() - o["std_ci95"][0].get<double>());
      };
      EXPECT_LE(std::abs(live["std"].get<double>() - capd["std"].get<double>()),
                1.5 * std::hypot(half(live), half(capd)))
          << "tracker " << k << " " << axis << ": live " << live.dump() << ", capture "
          << capd.dump();
    }
  }
}

}  // namespace
}  // namespace nightsky::test
