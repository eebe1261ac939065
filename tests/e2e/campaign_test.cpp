// The campaign through the real programs: nights simulated by nightsky-sim, one split over two
// captures of one session, one archived in a session directory, one a truncated archive;
// nightsky-replay --campaign --json gives each night the stats document `nightsky-replay --json`
// gives it alone (the same bytes), lists the truncated one with its reason and exits 65;
// nightsky-report --campaign writes the page all the same.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "nightsky/capture/capture_archive.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "support/temp_files.hpp"

namespace {

namespace fs = std::filesystem;
using nightsky::test::TempDir;

using Result = nightsky::test::CommandResult;

Result run(const TempDir& dir, const std::string& program, const std::string& args) {
  return nightsky::test::run_command(std::string(NIGHTSKY_BIN_DIR) + "/" + program + " " + args,
                                     dir / "stderr");
}

void sim(const TempDir& dir, const std::string& out, const std::string& args) {
  const Result r = run(dir, "nightsky-sim",
                       "capture --duration-s 600 --rate-hz 2 --telemetry -o " + out + " " + args);
  ASSERT_EQ(r.status, 0) << r.err;
}

struct Nights {
  TempDir dir{"nightsky-e2e-campaign"};
  std::string a1, a2, state, b_zst, c_zst;
  Nights() {
    a1 = dir / "a1.cap";
    a2 = dir / "a2.cap";
    sim(dir, a1, "--start 2026-12-18T19:00:00Z --session-id night-a --elevation-deg 80 --seed 1");
    sim(dir, a2, "--start 2026-12-18T19:15:00Z --session-id night-a --elevation-deg 80 --seed 2");
    state = dir / "state";
    const std::string b_dir = state + "/2026-12-19T19-00-00Z";
    fs::create_directories(b_dir);
    sim(dir, b_dir + "/capture", "--start 2026-12-19T19:00:00Z --elevation-deg 80.01 --seed 3");
    EXPECT_TRUE(nightsky::archive_capture(b_dir + "/capture"));
    b_zst = b_dir + "/capture.zst";
    const std::string c = dir / "c.cap";
    sim(dir, c, "--start 2026-12-20T19:00:00Z --seed 4");
    EXPECT_TRUE(nightsky::archive_capture(c));
    c_zst = c + ".zst";
    fs::resize_file(c_zst, fs::file_size(c_zst) / 2);
  }
};

}  // namespace

TEST(Campaign, ReplayJsonHoldsEveryNightsOwnStatsAndTheTruncatedNightsReason) {
  Nights n;
  const Result r = run(n.dir, "nightsky-replay",
                       "--campaign --json " + n.a2 + " " + n.a1 + " " + n.state + " " + n.c_zst);
  EXPECT_EQ(r.status, nightsky::kExitDataErr) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["schema"], "nightsky-campaign/1");
  ASSERT_EQ(doc["nights"].size(), 3u);
  EXPECT_EQ(doc["nights"][0]["session"], "night-a");
  EXPECT_EQ(doc["nights"][0]["inputs"], (nlohmann::json{n.a1, n.a2}));
  EXPECT_EQ(doc["nights"][1]["session"], "2026-12-19T19-00-00Z");
  EXPECT_EQ(doc["nights"][2]["ok"], false);
  const std::string reason = doc["nights"][2]["error"];
  EXPECT_NE(reason.find(n.c_zst), std::string::npos) << reason;
  EXPECT_NE(reason.find("offset"), std::string::npos) << reason;
  EXPECT_NE(r.err.find(reason), std::string::npos) << r.err;

  // Each analysed night, replayed alone: the same document, byte for byte.
  const Result a = run(n.dir, "nightsky-replay", "--json " + n.a1 + " " + n.a2);
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_EQ(doc["nights"][0]["stats"].dump(), nlohmann::json::parse(a.out).dump());
  const Result b = run(n.dir, "nightsky-replay", "--json " + n.b_zst);
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_EQ(doc["nights"][1]["stats"].dump(), nlohmann::json::parse(b.out).dump());
  // One worker or two: the same document.
  const Result one =
      run(n.dir, "nightsky-replay",
          "--campaign --json --jobs 1 " + n.a1 + " " + n.a2 + " " + n.state + " " + n.c_zst);
  EXPECT_EQ(nlohmann::json::parse(one.out).dump(), doc.dump());

  // The frame moved by the 0.01 deg of elevation between nights a and b.
  ASSERT_EQ(doc["summary"]["frame_drift"].size(), 1u);
  EXPECT_NEAR(doc["summary"]["frame_drift"][0]["angle_arcsec"].get<double>(), 36.0, 1.5);
}

TEST(Campaign, MissingNightExits66AndTheTextListsIt) {
  Nights n;
  const std::string missing = n.dir / "missing.cap";
  const Result r = run(n.dir, "nightsky-replay", "--campaign " + n.a1 + " " + missing);
  EXPECT_EQ(r.status, nightsky::kExitNoInput) << r.err;
  EXPECT_NE(r.out.find("2 nights, 1 analysed, 1 failed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAILED: " + missing), std::string::npos) << r.out;
  const Result ok = run(n.dir, "nightsky-replay", "--campaign " + n.a1 + " " + n.a2);
  EXPECT_EQ(ok.status, nightsky::kExitOk) << ok.err;
}

TEST(Campaign, ReportWritesThePageWithEveryNightAndExits65ForTheTruncatedOne) {
  Nights n;
  const std::string page = n.dir / "campaign.html";
  const Result r =
      run(n.dir, "nightsky-report",
          "--campaign " + n.a1 + " " + n.a2 + " " + n.state + " " + n.c_zst + " -o " + page);
  EXPECT_EQ(r.status, nightsky::kExitDataErr) << r.err;
  const std::string html = nightsky::test::read_file(page);
  EXPECT_NE(html.find("<table id=\"campaign-nights\""), std::string::npos);
  EXPECT_NE(html.find("<svg id=\"plot-campaign-std\""), std::string::npos);
  EXPECT_NE(html.find("<svg id=\"plot-campaign-drift\""), std::string::npos);
  for (const char* id : {"night-1", "night-2", "night-3"})
    EXPECT_NE(html.find(std::string("<section class=\"night\" id=\"") + id + "\""),
              std::string::npos)
        << id;
  EXPECT_NE(html.find("night-a"), std::string::npos);
  EXPECT_NE(html.find("not analysed: "), std::string::npos);
}
