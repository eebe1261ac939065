// nightskyd over weeks: a gap without usable samples longer than [session]
// new_night_after_gap_s (here 2 s: the simulator stops answering for 4 s) closes the night and
// starts the next by itself; the finished night is archived to capture.zst in the background and
// replays to its final stats.json; `nightskyctl sessions` lists both nights; the new night's
// capture holds its own PING reply, so it replays with the tracker's identification.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "nightsky/core/time.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

namespace fs = std::filesystem;

TEST(DaemonNights, AGapStartsANewNightAndTheFinishedOneIsArchived) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 1.0, "[session]\nnew_night_after_gap_s = 2.0\n");
  // The stall begins after 60 answered requests (the first night has its samples by then,
  // however busy the machine); 4 s without replies are a gap of at least 4 s in UTC.
  ASSERT_TRUE(rig.start_sim({"--seed", "11", "--stall-after-requests", "60", "--stall-s", "4"}));
  ASSERT_TRUE(rig.start_daemon());
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 10; }, 60s)) << rig.daemon_log();
  const std::string first = current_target(rig.state);
  ASSERT_FALSE(first.empty());

  // The stall: every request times out; the first usable sample after it starts the night.
  ASSERT_TRUE(
      wait_until([&] { return rig.daemon_log().find("new night:") != std::string::npos; }, 60s))
      << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return current_target(rig.state) != first; }, 60s));
  const std::string second = current_target(rig.state);
  ASSERT_FALSE(second.empty());
  EXPECT_NE(rig.daemon_log().find(second), std::string::npos);

  // The finished night becomes capture.zst only.
  ASSERT_TRUE(wait_until(
      [&] { return fs::exists(first + "/capture.zst") && !fs::exists(first + "/capture"); }, 60s))
      << rig.daemon_log();
  ASSERT_TRUE(wait_until(
      [&] { return rig.daemon_log().find("archived " + first) != std::string::npos; }, 60s))
      << rig.daemon_log();
  EXPECT_FALSE(fs::exists(first + "/capture.zst.tmp"));
  EXPECT_NE(rig.daemon_log().find("ratio"), std::string::npos);

  // Its final stats.json, and a replay of the archive (the session directory), agree.
  const nlohmann::json final_stats = parse_or_null(read_file(first + "/stats.json"));
  ASSERT_TRUE(final_stats.is_object());
  const nlohmann::json replayed =
      parse_or_null(run_capture(bin("nightsky-replay") + " --json " + first + " 2>/dev/null"));
  ASSERT_TRUE(replayed.is_object()) << "replay of " << first << " failed";
  EXPECT_EQ(replayed["samples"], final_stats["samples"]);
  EXPECT_GT(final_stats["samples"]["accepted"].get<std::uint64_t>(), 10u);
  EXPECT_GT(final_stats["samples"]["rejected"]["timeout"].get<std::uint64_t>(), 5u);  // the stall
  EXPECT_EQ(replayed["first_utc"], final_stats["first_utc"]);
  EXPECT_EQ(replayed["last_utc"], final_stats["last_utc"]);
  for (const char* axis : {"x", "y", "z"}) {
    EXPECT_EQ(replayed["error_arcsec"][axis]["std"], final_stats["error_arcsec"][axis]["std"])
        << axis;
  }

  // stats answers for the second night: its own samples, all after the first night's last.
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 5; }, 60s)) << rig.daemon_log();
  const auto stats = rig.request("stats");
  ASSERT_TRUE(stats);
  EXPECT_EQ((*stats)["daemon"]["session"], second);
  ASSERT_TRUE((*stats)["first_utc"].is_string());
  EXPECT_GT((*stats)["first_utc"].get<std::string>(), final_stats["last_utc"].get<std::string>());
  // The sample that started the night is the second night's: a gap >= 2 s precedes it.
  const auto first_t = parse_utc_iso((*stats)["first_utc"].get<std::string>());
  const auto last_t = parse_utc_iso(final_stats["last_utc"].get<std::string>());
  ASSERT_TRUE(first_t && last_t);
  EXPECT_GE(seconds_between(*last_t, *first_t), 2.0);

  // The second night's capture starts as a new session does.
  const std::string cap = read_file(second + "/capture");
  const auto session_at = cap.find("\"event\":\"session\"");
  EXPECT_NE(cap.find("\"state\":\"start\""), std::string::npos);
  const auto config_at = cap.find("\"event\":\"config\"");
  const auto clock_at = cap.find("\"event\":\"clock\"");
  const auto tx_at = cap.find(" tx ");
  ASSERT_NE(session_at, std::string::npos);
  ASSERT_NE(tx_at, std::string::npos);
  EXPECT_LT(session_at, config_at);
  EXPECT_LT(config_at, clock_at);
  EXPECT_LT(clock_at, tx_at);

  // nightskyctl sessions: both nights, the second current, the first archived.
  const auto sessions = rig.request("sessions");
  ASSERT_TRUE(sessions);
  ASSERT_EQ((*sessions)["class"], "sessions");
  const auto& rows = (*sessions)["sessions"];
  ASSERT_EQ(rows.size(), 2u) << sessions->dump();
  EXPECT_EQ(rows[0]["id"], fs::path(first).filename().string());
  EXPECT_EQ(rows[0]["current"], false);
  EXPECT_EQ(rows[0]["archived"], true);
  EXPECT_EQ(rows[0]["capture"], "capture.zst");
  EXPECT_EQ(rows[0]["accepted"], final_stats["samples"]["accepted"]);
  EXPECT_EQ(rows[0]["verdict"], final_stats["verdict"]["result"]);
  EXPECT_EQ(rows[1]["id"], fs::path(second).filename().string());
  EXPECT_EQ(rows[1]["current"], true);
  EXPECT_EQ(rows[1]["capture"], "capture");
  const std::string text =
      run_capture(bin("nightskyctl") + " --socket " + rig.socket + " sessions");
  EXPECT_NE(text.find(fs::path(first).filename().string()), std::string::npos) << text;
  EXPECT_NE(text.find("* " + std::string(" ") + fs::path(second).filename().string()),
            std::string::npos)
      << text;
  const auto json_text = parse_or_null(
      run_capture(bin("nightskyctl") + " --socket " + rig.socket + " sessions --json"));
  EXPECT_EQ(json_text["sessions"].size(), 2u);

  // The new night names the tracker: the daemon asked again (a PING in the new capture).
  ASSERT_TRUE(final_stats["tracker"]["ident"].is_string());
  EXPECT_FALSE(final_stats["tracker"]["ident"].get<std::string>().empty());
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = rig.request("stats");
        return s && (*s)["tracker"]["ident"] == final_stats["tracker"]["ident"];
      },
      30s))
      << rig.daemon_log();

  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(20s), 0);
  // Replayed alone, the second night's capture names the tracker too.
  const nlohmann::json second_replayed =
      parse_or_null(run_capture(bin("nightsky-replay") + " --json " + second + " 2>/dev/null"));
  ASSERT_TRUE(second_replayed.is_object());
  EXPECT_EQ(second_replayed["tracker"]["ident"], final_stats["tracker"]["ident"]);
}

TEST(DaemonNights, AtStartUpFinishedSessionsAreArchivedAndTheCurrentOneIsNot) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 1.0);
  // An old finished night (a plain capture, a stale half-written archive) and the current one.
  const std::string old_dir = rig.state + "/2026-12-01T18-00-00Z";
  fs::create_directories(old_dir);
  fs::copy_file(std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap", old_dir + "/capture");
  { std::ofstream(old_dir + "/capture.zst.tmp") << "half written"; }
  ASSERT_TRUE(rig.start_sim({"--seed", "12"}));
  ASSERT_TRUE(rig.start_daemon());
  const std::string cur = current_target(rig.state);
  ASSERT_FALSE(cur.empty());
  ASSERT_NE(cur, fs::canonical(old_dir).string());
  ASSERT_TRUE(wait_until(
      [&] { return fs::exists(old_dir + "/capture.zst") && !fs::exists(old_dir + "/capture"); },
      60s))
      << rig.daemon_log();
  EXPECT_FALSE(fs::exists(old_dir + "/capture.zst.tmp"));
  const nlohmann::json replayed =
      parse_or_null(run_capture(bin("nightsky-replay") + " --json " + old_dir + " 2>/dev/null"));
  const nlohmann::json want = parse_or_null(run_capture(bin("nightsky-replay") + " --json " +
                                                        std::string(NIGHTSKY_TEST_DATA_DIR) +
                                                        "/night-faults.cap 2>/dev/null"));
  ASSERT_TRUE(want.is_object());
  EXPECT_EQ(replayed["samples"], want["samples"]);
  // The current session keeps recording in plain text.
  EXPECT_TRUE(fs::exists(cur + "/capture"));
  EXPECT_FALSE(fs::exists(cur + "/capture.zst"));
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(20s), 0);
}

}  // namespace
}  // namespace nightsky::test
