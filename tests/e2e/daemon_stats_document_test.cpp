// nightskyd builds its stats document off the event loop (stats_builder.hpp): `stats` replies
// come when the document is ready. These tests check what a client sees: replies in request
// order, each with the state of its instant, the same document as stats.json for the same
// state, and a clean stop with builds in flight. Nothing here measures time
// (nightsky-bench-daemon-load does, docs/performance.md).
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/un.h>

#include <string>
#include <vector>

#include "support/daemon_harness.hpp"

using namespace nightsky::test;

namespace {

/// Every reply line until the daemon closes the connection or `want` lines came (or `timeout`,
/// a failure bound).
std::vector<std::string> read_lines(int fd, std::size_t want, std::chrono::milliseconds timeout) {
  std::vector<std::string> lines;
  std::string buf;
  const auto end = Clock::now() + timeout;
  while (lines.size() < want && Clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char tmp[65536];
    const ssize_t n = ::read(fd, tmp, sizeof tmp);
    if (n <= 0) break;
    buf.append(tmp, static_cast<std::size_t>(n));
    for (auto nl = buf.find('\n'); nl != std::string::npos; nl = buf.find('\n')) {
      lines.push_back(buf.substr(0, nl));
      buf.erase(0, nl + 1);
    }
  }
  EXPECT_TRUE(buf.empty()) << "a partial reply line: " << buf.substr(0, 200);
  return lines;
}

std::uint64_t outcomes(const nlohmann::json& stats) {
  std::uint64_t n = stats["samples"]["accepted"].get<std::uint64_t>();
  for (const auto& [k, v] : stats["samples"]["rejected"].items()) n += v.get<std::uint64_t>();
  return n;
}

void start_rig(DaemonRig& rig) {
  // 20 Hz, short windows (the test is about ordering and content, not cost).
  rig.write_config(0.05, 1.0, 2.0, "[estimator]\nwindows_s = [20.0, 60.0]\n");
  ASSERT_TRUE(rig.start_sim({"--seed", "5", "--crc", "0.02", "--timeouts", "0.02"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= 40; }, 120s)) << rig.daemon_log();
}

TEST(DaemonStatsDocument, PipelinedRequestsAreAnsweredInOrderEachWithItsInstantsState) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  start_rig(rig);
  const int fd = connect_control(rig.socket);
  ASSERT_GE(fd, 0);
  const std::string burst =
      "stats\nstatus\nstats\n{\"cmd\":\"stats\",\"id\":9}\nstatus\nsessions\nstats\n";
  ASSERT_EQ(::send(fd, burst.data(), burst.size(), MSG_NOSIGNAL),
            static_cast<ssize_t>(burst.size()));
  const auto lines = read_lines(fd, 7, 60s);
  ::close(fd);
  ASSERT_EQ(lines.size(), 7u);
  const std::vector<std::string> classes = {"stats",  "status",   "stats", "stats",
                                            "status", "sessions", "stats"};
  std::uint64_t accepted = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto j = nlohmann::json::parse(lines[i], nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << lines[i].substr(0, 200);
    EXPECT_EQ(j["class"], classes[i]) << i;
    if (classes[i] == "sessions") continue;
    // Each reply is of the state when it was asked: never older than an earlier reply's.
    const auto a = j["samples"]["accepted"].get<std::uint64_t>();
    EXPECT_GE(a, accepted) << i;
    accepted = a;
    if (classes[i] == "stats") {
      EXPECT_EQ(j["schema"], "nightsky-stats/1");
      EXPECT_EQ(j["source"], "live");
      EXPECT_TRUE(j.contains("daemon") && j["daemon"].contains("polls_sent"));
      EXPECT_EQ(j.contains("id"), i == 3);
    }
  }
  EXPECT_EQ(nlohmann::json::parse(lines[3])["id"], 9);
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();
}

TEST(DaemonStatsDocument, AReplyIsTheDocumentStatsJsonHoldsForTheSameState) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  start_rig(rig);
  // The tracker goes away: no more samples, so the state holds still (only a clock heartbeat
  // could still be recorded; see below).
  rig.sim.kill_and_wait(SIGTERM);
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = rig.request("status");
        return s && !(*s)["device"]["open"].get<bool>();
      },
      60s));
  auto reply = rig.request("stats");
  ASSERT_TRUE(reply);
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();
  auto file = nlohmann::json::parse(read_file(rig.state + "/current/stats.json"));
  EXPECT_EQ((*reply)["class"], "stats");
  reply->erase("class");
  if ((*reply)["clock"] != file["clock"]) {
    // A clock event (a heartbeat) was recorded in between: that block may differ, no other.
    reply->erase("clock");
    file.erase("clock");
  }
  EXPECT_EQ(*reply, file);  // every figure to the bit, the daemon block included
  EXPECT_EQ(outcomes(file), file["daemon"]["polls_sent"].get<std::uint64_t>());  // none lost
}

TEST(DaemonStatsDocument, SigtermWithStatsRequestsQueuedStopsCleanlyAndLosesNoSample) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  start_rig(rig);
  const int fd = connect_control(rig.socket);
  ASSERT_GE(fd, 0);
  std::string burst;
  for (int i = 0; i < 200; ++i) burst += "stats\n";
  ASSERT_EQ(::send(fd, burst.data(), burst.size(), MSG_NOSIGNAL),
            static_cast<ssize_t>(burst.size()));
  // Stopped while its builder has documents to build and replies due.
  rig.daemon.signal(SIGTERM);
  const auto lines = read_lines(fd, 200, 60s);  // until the daemon closes the connection
  ::close(fd);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();
  EXPECT_LE(lines.size(), 200u);
  for (const auto& l : lines) {  // whatever was answered is a whole, valid document
    const auto j = nlohmann::json::parse(l, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << l.substr(0, 200);
    EXPECT_EQ(j["class"], "stats");
  }
  const auto file = nlohmann::json::parse(read_file(rig.state + "/current/stats.json"));
  EXPECT_EQ(outcomes(file), file["daemon"]["polls_sent"].get<std::uint64_t>());
  EXPECT_EQ(rig.daemon_log().find("internal error"), std::string::npos) << rig.daemon_log();
}

}  // namespace
