// nightsky-sim capture --trackers N and nightsky-replay --joint, the real binaries: the
// nightsky-joint/1 document on standard output against the simulator's mount truth, and the
// command line's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "support/temp_files.hpp"

namespace {

using nightsky::test::CommandResult;
using nightsky::test::TempDir;

CommandResult run(const TempDir& dir, const std::string& program, const std::string& args) {
  return nightsky::test::run_command(std::string(NIGHTSKY_BIN_DIR) + "/" + program + " " + args,
                                     (dir / "stderr.txt").string());
}

TEST(JointReplayCli, ThreeSimulatedTrackersGiveTheirOwnNoise) {
  TempDir dir("nightsky-joint-cli");
  const std::string night = (dir / "night.cap").string();
  const auto sim = run(dir, "nightsky-sim",
                       "capture --trackers 3 --tracker-noise-arcsec 5 5 55 3 3 30 8 8 80 "
                       "--rate-hz 1 --duration-s 7200 --seed 5 -o " +
                           night);
  ASSERT_EQ(sim.status, 0) << sim.err;
  const auto truth = nlohmann::json::parse(nightsky::test::read_file(night + ".truth.json"));
  ASSERT_EQ(truth["schema"], "nightsky-sim-mount/1");
  const std::string inputs = (dir / "night.1.cap").string() + " " + (dir / "night.2.cap").string() +
                             " " + (dir / "night.3.cap").string();
  const auto r = run(dir, "nightsky-replay", "--joint --json " + inputs);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["schema"], "nightsky-joint/1");
  ASSERT_EQ(doc["trackers"].size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& own = doc["trackers"][k]["own"];
    const auto& t = truth["trackers"][k]["own_std_arcsec"];
    std::size_t a = 0;
    for (const char* axis : {"x", "y", "z"}) {
      ASSERT_TRUE(own[axis]["std"].is_number()) << k << axis;
      // 2 h: 7200 epochs, the std of a std ~ 1 %, the hat's leakage a few %.
      EXPECT_NEAR(own[axis]["std"].get<double>() / t[a].get<double>(), 1.0, 0.06) << k << axis;
      const auto& ci = own[axis]["std_ci95"];
      EXPECT_LT(ci[0].get<double>(), own[axis]["std"].get<double>());
      EXPECT_GT(ci[1].get<double>(), own[axis]["std"].get<double>());
      ++a;
    }
  }
  // The text summary names every tracker.
  const auto text = run(dir, "nightsky-replay", "--joint " + inputs);
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("night.2.cap"), std::string::npos);
  EXPECT_NE(text.out.find("three or more trackers"), std::string::npos);
}

TEST(JointReplayCli, BadCommandLines) {
  TempDir dir("nightsky-joint-cli-bad");
  const std::string night = (dir / "night.cap").string();
  ASSERT_EQ(run(dir, "nightsky-sim", "capture --duration-s 60 -o " + night).status, 0);
  EXPECT_EQ(run(dir, "nightsky-replay", "--joint " + night).status, 64);  // one tracker
  EXPECT_EQ(run(dir, "nightsky-replay", "--joint --campaign " + night + " " + night).status, 64);
  const auto bad =
      run(dir, "nightsky-sim", "capture --trackers 2 --tracker-noise-arcsec 1 2 3 -o " + night);
  EXPECT_EQ(bad.status, 64);
  EXPECT_NE(bad.err.find("--tracker-noise-arcsec"), std::string::npos) << bad.err;
  // A mount option without --trackers would be silently ignored: refused.
  EXPECT_EQ(run(dir, "nightsky-sim", "capture --clock-rate-ppm 1 -o " + night).status, 64);
}

}  // namespace
