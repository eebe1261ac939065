// nightsky-sim capture --trackers N and nightsky-replay --joint, the real binaries: the
// nightsky-joint/1 document on standard output against the simulator's mount truth, and the
// command line's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/cut_capture.hpp"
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

TEST(JointReplayCli, CampaignGroupsTheNightsThatOverlap) {
  // Two trackers' state directories over three nights: two nights seen by both, one by the first
  // tracker only. Each joint night's figures are those of --joint over that night's captures.
  TempDir dir("nightsky-joint-campaign");
  const auto sim = [&](const std::string& args) {
    const auto r = run(dir, "nightsky-sim", "capture --rate-hz 1 --duration-s 1800 " + args);
    ASSERT_EQ(r.status, 0) << r.err;
  };
  sim("--trackers 2 --seed 3 --start 2026-12-18T19:00:00Z -o " + (dir / "n1.cap").string());
  sim("--trackers 2 --seed 4 --start 2026-12-19T19:30:00Z -o " + (dir / "n2.cap").string());
  sim("--seed 5 --start 2026-12-21T19:00:00Z -o " + (dir / "lone.cap").string());
  namespace fs = std::filesystem;
  const auto place = [&](const std::string& state, const std::string& session,
                         const std::string& cap) {
    fs::create_directories(dir / state / session);
    fs::copy_file(dir / cap, dir / state / session / "capture");
  };
  place("a", "night-1", "n1.1.cap");
  place("a", "night-2", "n2.1.cap");
  place("a", "night-3", "lone.cap");
  place("b", "night-1", "n1.2.cap");
  place("b", "night-2", "n2.2.cap");
  const auto r =
      run(dir, "nightsky-replay",
          "--campaign --joint --json " + (dir / "a").string() + " " + (dir / "b").string());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["schema"], "nightsky-joint-campaign/1");
  ASSERT_EQ(doc["nights"].size(), 2u);
  ASSERT_EQ(doc["unpaired"].size(), 1u);
  EXPECT_EQ(doc["unpaired"][0]["session"], "night-3");
  EXPECT_EQ(doc["unpaired"][0]["tracker"], 0);
  for (std::size_t n = 0; n < 2; ++n) {
    const auto& night = doc["nights"][n];
    ASSERT_EQ(night["members"].size(), 2u);
    EXPECT_EQ(night["members"][0]["session"], "night-" + std::to_string(n + 1));
    EXPECT_EQ(night["members"][1]["tracker"], 1);
    const std::string base = (dir / ("n" + std::to_string(n + 1))).string();
    const auto direct =
        run(dir, "nightsky-replay", "--joint --json " + base + ".1.cap " + base + ".2.cap");
    ASSERT_EQ(direct.status, 0) << direct.err;
    const auto want = nlohmann::json::parse(direct.out);
    const auto& got = night["joint"];
    ASSERT_TRUE(got.is_object()) << night.dump();
    EXPECT_EQ(got["epochs"], want["epochs"]);
    EXPECT_GT(got["epochs"].get<int>(), 1700);
    EXPECT_EQ(got["pairs"], want["pairs"]);
    EXPECT_EQ(got["common"], want["common"]);
    for (std::size_t k = 0; k < 2; ++k) {
      EXPECT_EQ(got["trackers"][k]["own"], want["trackers"][k]["own"]) << n << k;
      EXPECT_EQ(got["trackers"][k]["single"], want["trackers"][k]["single"]) << n << k;
    }
  }
  // The text names every night and the unpaired one.
  const auto text = run(dir, "nightsky-replay",
                        "--campaign --joint " + (dir / "a").string() + " " + (dir / "b").string());
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("2 joint nights, 1 unpaired"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("night-3"), std::string::npos);
  // A missing state directory: the others are still analysed, the status says so (66).
  const auto missing = run(dir, "nightsky-replay",
                           "--campaign --joint " + (dir / "a").string() + " " +
                               (dir / "b").string() + " " + (dir / "nope").string());
  EXPECT_EQ(missing.status, 66) << missing.err;
  EXPECT_NE(missing.out.find("2 joint nights"), std::string::npos) << missing.out;
}

TEST(JointReplayCli, CampaignJoinsATrackersSessionsOfOneNight) {
  // Three trackers; the first's night is split into two sessions (cut before a request, as a
  // daemon restart or new_session leaves it). The joint night is the unsplit night's: the same
  // figures as --joint over the three whole captures. Beside it: a night only the second tracker
  // recorded, and an evening where the first two recorded one after the other (no overlap).
  TempDir dir("nightsky-joint-campaign-split");
  const auto sim = [&](const std::string& args) {
    const auto r = run(dir, "nightsky-sim", "capture --rate-hz 1 " + args);
    ASSERT_EQ(r.status, 0) << r.err;
  };
  sim("--duration-s 1800 --trackers 3 --seed 7 --start 2026-12-18T19:00:00Z -o " +
      (dir / "n.cap").string());
  sim("--duration-s 300 --seed 8 --start 2026-12-20T19:00:00Z -o " + (dir / "lone.cap").string());
  sim("--duration-s 300 --seed 9 --start 2026-12-22T19:00:00Z -o " + (dir / "early.cap").string());
  sim("--duration-s 300 --seed 10 --start 2026-12-22T21:00:00Z -o " + (dir / "late.cap").string());
  namespace fs = std::filesystem;
  const auto place = [&](const std::string& state, const std::string& session,
                         const std::string& text) {
    fs::create_directories(dir / state / session);
    std::ofstream(dir / state / session / "capture") << text;
  };
  const auto halves = nightsky::test::cut_capture((dir / "n.1.cap").string(), 1.0 / 3.0);
  place("a", "s1", halves.header + halves.first);
  place("a", "s2", halves.header + halves.second);
  place("a", "s5", nightsky::test::read_file((dir / "early.cap").string()));
  place("b", "s1", nightsky::test::read_file((dir / "n.2.cap").string()));
  place("b", "s3", nightsky::test::read_file((dir / "lone.cap").string()));
  place("b", "s5", nightsky::test::read_file((dir / "late.cap").string()));
  place("c", "s1", nightsky::test::read_file((dir / "n.3.cap").string()));
  const std::string dirs =
      (dir / "a").string() + " " + (dir / "b").string() + " " + (dir / "c").string();
  const auto r = run(dir, "nightsky-replay", "--campaign --joint --json " + dirs);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  ASSERT_EQ(doc["nights"].size(), 1u) << doc.dump(1);
  const auto& night = doc["nights"][0];
  ASSERT_EQ(night["members"].size(), 3u);
  const auto& a = night["members"][0];
  EXPECT_EQ(a["session"], "s1");
  ASSERT_EQ(a["sessions"].size(), 2u);
  EXPECT_EQ(a["sessions"][1]["session"], "s2");
  EXPECT_EQ(a["sessions"][1]["inputs"][0], (dir / "a" / "s2" / "capture").string());
  EXPECT_EQ(a["last_utc"], a["sessions"][1]["last_utc"]);
  EXPECT_EQ(night["joint"]["trackers"][0]["inputs"].size(), 2u);
  const auto direct = run(dir, "nightsky-replay",
                          "--joint --json " + (dir / "n.1.cap").string() + " " +
                              (dir / "n.2.cap").string() + " " + (dir / "n.3.cap").string());
  ASSERT_EQ(direct.status, 0) << direct.err;
  const auto want = nlohmann::json::parse(direct.out);
  const auto& got = night["joint"];
  EXPECT_GT(got["epochs"].get<int>(), 1700);
  EXPECT_EQ(got["epochs"], want["epochs"]);
  EXPECT_EQ(got["pairs"], want["pairs"]);
  EXPECT_EQ(got["common"], want["common"]);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(got["trackers"][k]["own"], want["trackers"][k]["own"]) << k;
    EXPECT_EQ(got["trackers"][k]["single"], want["trackers"][k]["single"]) << k;
    EXPECT_EQ(got["trackers"][k]["verdict"], want["trackers"][k]["verdict"]) << k;
  }
  // The others are listed with the reason, in time order.
  ASSERT_EQ(doc["unpaired"].size(), 3u) << doc["unpaired"].dump(1);
  EXPECT_EQ(doc["unpaired"][0]["session"], "s3");
  EXPECT_NE(doc["unpaired"][0]["reason"].get<std::string>().find("only "), std::string::npos);
  for (std::size_t i = 1; i < 3; ++i) {
    EXPECT_EQ(doc["unpaired"][i]["session"], "s5");
    EXPECT_NE(doc["unpaired"][i]["reason"].get<std::string>().find("no overlap: "),
              std::string::npos)
        << doc["unpaired"][i].dump();
  }
  const auto text = run(dir, "nightsky-replay", "--campaign --joint " + dirs);
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("1 joint nights, 3 unpaired"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("/a/s1+s2"), std::string::npos) << text.out;
}

TEST(JointReplayCli, BadCommandLines) {
  TempDir dir("nightsky-joint-cli-bad");
  const std::string night = (dir / "night.cap").string();
  ASSERT_EQ(run(dir, "nightsky-sim", "capture --duration-s 60 -o " + night).status, 0);
  EXPECT_EQ(run(dir, "nightsky-replay", "--joint " + night).status, 64);             // one tracker
  EXPECT_EQ(run(dir, "nightsky-replay", "--joint --campaign " + night).status, 64);  // one
  const auto bad =
      run(dir, "nightsky-sim", "capture --trackers 2 --tracker-noise-arcsec 1 2 3 -o " + night);
  EXPECT_EQ(bad.status, 64);
  EXPECT_NE(bad.err.find("--tracker-noise-arcsec"), std::string::npos) << bad.err;
  // A mount option without --trackers would be silently ignored: refused.
  EXPECT_EQ(run(dir, "nightsky-sim", "capture --clock-rate-ppm 1 -o " + night).status, 64);
}

}  // namespace
