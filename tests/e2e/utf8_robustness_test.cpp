// Bytes that are not UTF-8, from the tracker (a PING identification) and from a client (a mark
// typed in a Latin-1 terminal), end up in every JSON document as U+FFFD: the daemon keeps
// running, restarts on the same state directory, stores and returns the mark, and the capture
// replays (core/utf8.hpp; docs/stats-json-extensions.md).
#include <gtest/gtest.h>

#include "nightsky/core/utf8.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

const std::string kBadIdent = "ST-16RT2 \xFF\xFE";
const std::string R(kUtf8Replacement);

/// Replays `capture` with --json; the parsed document (discarded when not JSON).
nlohmann::json replay_json(const std::string& capture) {
  const std::string out =
      run_capture(bin("nightsky-replay") + " --json " + capture + " 2>/dev/null");
  return nlohmann::json::parse(out, nullptr, false);
}

TEST(Utf8Robustness, CaptureWithANonUtf8PingReplyReplays) {
  TempDir tmp;
  const std::string cap = tmp.path + "/night.cap";
  // The identification as raw bytes in argv (single quotes: the shell passes them through).
  const std::string cmd = bin("nightsky-sim") + " capture --duration-s 30 --ident '" + kBadIdent +
                          "' -o " + cap + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto stats = replay_json(cap);
  ASSERT_FALSE(stats.is_discarded());
  EXPECT_EQ(stats["tracker"]["ident"], "ST-16RT2 " + R + R);
  EXPECT_GT(stats["samples"]["accepted"].get<std::uint64_t>(), 50u);
  // The plain summary too.
  EXPECT_NE(run_capture(bin("nightsky-replay") + " " + cap + " 2>&1").find("accepted"),
            std::string::npos);
}

TEST(Utf8Robustness, DaemonWithANonUtf8IdentKeepsRunningAndStoresLatin1Marks) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 0.5);
  ASSERT_TRUE(rig.start_sim({"--ident", kBadIdent}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= 5; }, 30s)) << rig.daemon_log();

  const auto status = rig.request("status");
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["device"]["identification"], "ST-16RT2 " + R + R);
  const auto stats = rig.request("stats");
  ASSERT_TRUE(stats);
  EXPECT_EQ((*stats)["class"], "stats");
  EXPECT_EQ((*stats)["tracker"]["ident"], "ST-16RT2 " + R + R);

  // A Latin-1 mark, as a bare word and inside a JSON request (raw bytes in its string).
  const auto bare = rig.request("mark caf\xE9 au lait");
  ASSERT_TRUE(bare);
  EXPECT_EQ((*bare)["class"], "ok") << bare->dump();
  EXPECT_EQ((*bare)["text"], "caf" + R + " au lait");
  const auto in_json = rig.request("{\"cmd\":\"mark\",\"text\":\"\xE9t\xE9\"}");
  ASSERT_TRUE(in_json);
  EXPECT_EQ((*in_json)["class"], "ok") << in_json->dump();
  EXPECT_EQ((*in_json)["text"], R + "t" + R);
  // nightskyctl with a Latin-1 argument.
  const std::string ctl = bin("nightskyctl") + " --socket " + rig.socket + " mark 'na\xEFve' >" +
                          tmp.path + "/ctl.out 2>&1";
  EXPECT_EQ(std::system(ctl.c_str()), 0) << read_file(tmp.path + "/ctl.out");

  const auto after = rig.request("stats");
  ASSERT_TRUE(after);
  std::vector<std::string> texts;
  for (const auto& m : (*after)["marks"]) texts.push_back(m["text"].get<std::string>());
  EXPECT_EQ(texts,
            (std::vector<std::string>{"caf" + R + " au lait", R + "t" + R, "na" + R + "ve"}));
  EXPECT_TRUE(rig.daemon.running()) << rig.daemon_log();

  // stats.json is written (and parses) with the ident in it.
  const std::string stats_json = rig.state + "/current/stats.json";
  ASSERT_TRUE(wait_until(
      [&] {
        const auto j = nlohmann::json::parse(read_file(stats_json), nullptr, false);
        return !j.is_discarded() && j["marks"].size() == 3;
      },
      10s))
      << read_file(stats_json);

  // A restart on the same state directory resumes the session (replaying those bytes) and runs.
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(10s), 0) << rig.daemon_log();
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  const auto resumed = rig.request("stats");
  ASSERT_TRUE(resumed);
  EXPECT_EQ((*resumed)["marks"].size(), 3u);
  EXPECT_EQ((*resumed)["tracker"]["ident"], "ST-16RT2 " + R + R);
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(10s), 0) << rig.daemon_log();

  // And the capture replays to the same marks.
  const auto replay = replay_json(rig.state + "/current/capture");
  ASSERT_FALSE(replay.is_discarded());
  EXPECT_EQ(replay["marks"].size(), 3u);
  EXPECT_EQ(replay["tracker"]["ident"], "ST-16RT2 " + R + R);
}

}  // namespace
}  // namespace nightsky::test
