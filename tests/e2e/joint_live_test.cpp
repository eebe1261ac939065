// Three nightskyd daemons on three simulated trackers of one rigid mount (three `nightsky-sim
// pty` processes: boresights within 3 deg, rolls 40 deg apart, their own white noise, no common
// motion), each daemon with [acquisition] align_to_utc at 10 Hz; then `nightsky-replay --joint`
// of their session directories. The UTC grid makes the three daemons' samples pair within 20 ms
// (a fifth of the period: daemons at independent phases would pair at about 40 %), and the joint
// figures hold the simulators' truth. Event-driven: the daemons' own counts end the run; the
// bounds only end a test that has already failed (ctest TIMEOUT 240, tests/CMakeLists.txt).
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
    rig.write_config(0.1, 1.0, 2.0);
    {
      // The acquisition table is write_config's first: re-open the file and add the key there.
      std::string text = read_file(rig.config);
      text.insert(text.find('\n') + 1, "align_to_utc = true\n");
      std::ofstream(rig.config) << text;
    }
    const LiveTracker& t = trackers[k];
    ASSERT_TRUE(rig.start_sim({"--rate-hz", "10", "--elevation-deg", t.elevation, "--azimuth-deg",
                               t.azimuth, "--roll-deg", t.roll, "--noise-arcsec",
                               std::to_string(t.sigma[0]), std::to_string(t.sigma[1]),
                               std::to_string(t.sigma[2]), "--seed", t.seed}))
        << k;
  }
  for (auto& rig : rigs) ASSERT_TRUE(rig->start_daemon()) << rig->daemon_log();
  // A few hundred samples each, by the daemons' own counts.
  ASSERT_TRUE(wait_until(
      [&] {
        return std::all_of(rigs.begin(), rigs.end(), [](const auto& r) {
          return !r->daemon.running() || r->accepted() >= 400;
        });
      },
      200s));
  for (auto& rig : rigs) {
    ASSERT_TRUE(rig->daemon.running()) << rig->daemon_log();
    rig->daemon.signal(SIGTERM);
  }
  for (auto& rig : rigs) ASSERT_EQ(rig->daemon.wait_exit(60s), 0) << rig->daemon_log();

  std::string inputs;
  for (auto& rig : rigs) inputs += " " + current_target(rig->state);
  const auto r = run_command(bin("nightsky-replay") + " --joint --json --max-skew-s 0.02" + inputs,
                             tmp.path + "/replay.err");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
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
      // The own std: the injected sigma within twice the half-width of its 95 % interval (a
      // few hundred epochs leave the hat's figures loose), or below its upper bound.
      const auto& own = t["own"][axis];
      if (own["std"].is_number()) {
        const double half =
            0.5 * (own["std_ci95"][1].get<double>() - own["std_ci95"][0].get<double>());
        EXPECT_LE(std::abs(own["std"].get<double>() - sigma), 2.0 * half) << k << axis;
      } else {
        EXPECT_GE(own["upper_bound"].get<double>(), 0.85 * sigma) << k << axis;
      }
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

}  // namespace
}  // namespace nightsky::test
