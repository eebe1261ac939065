// nightskyd end to end: device hang-up and return, a garbage burst, kill -9 and resume, a second
// daemon, start-up errors, control-socket requests.
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "nightsky/core/exit_codes.hpp"
#include "nightsky/stats/daemon_status.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

TEST(DaemonFaults, HangupIsSurvivedAndAcquisitionResumes) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1);
  // The hang-up meets the daemon's 41st request, however long the daemon took to start.
  ASSERT_TRUE(
      rig.start_sim({"--seed", "3", "--hangup-after-requests", "40", "--return-after", "3"}));
  ASSERT_TRUE(rig.start_daemon());
  // Events, not time windows: the bounds below only end a test that has already failed (how
  // fast the daemon reconnects is for a benchmark, not for a test on a busy machine).
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 10; }, 120s)) << rig.daemon_log();
  // The simulator prints the new slave path when the device comes back.
  const auto back = rig.sim.read_line(120s);
  ASSERT_TRUE(back) << "simulator never returned";
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = rig.request("status");
        return s && (*s)["device"]["reconnects"].get<std::uint64_t>() >= 1;
      },
      120s))
      << rig.daemon_log();
  const auto before = rig.accepted();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= before + 5; }, 120s))
      << "acquisition did not resume\n"
      << rig.daemon_log();
  const auto st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_GE((*st)["device"]["reconnects"].get<std::uint64_t>(), 1u);
  EXPECT_TRUE((*st)["device"]["open"].get<bool>());
  const std::string log = rig.daemon_log();
  EXPECT_NE(log.find("lost"), std::string::npos);
  EXPECT_NE(log.find("is back"), std::string::npos);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0);
}

TEST(DaemonFaults, OneMegabyteGarbageBurstNeitherCrashesNorStalls) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1);
  ASSERT_TRUE(rig.start_sim({"--seed", "5", "--garbage-after", "3", "--garbage-bytes", "1000000"}));
  ASSERT_TRUE(rig.start_daemon());
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 10; }, 120s)) << rig.daemon_log();
  // Wait past the burst (1 MB at pty speed takes well under a few seconds).
  ASSERT_TRUE(wait_until(
      [&] {
        auto s = rig.request("status");
        return s && (*s)["link"]["bytes_rx"].get<std::uint64_t>() > 1'000'000;
      },
      120s))
      << rig.daemon_log();
  const auto after_burst = rig.accepted();
  // The decoder resynchronises: samples keep coming at about the poll rate.
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= after_burst + 20; }, 120s))
      << rig.daemon_log();
  ASSERT_TRUE(rig.daemon.running());
  const auto st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_GT((*st)["link"]["bad_frames"].get<std::uint64_t>(), 0u);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0);
}

TEST(DaemonFaults, KillNineThenRestartResumesTheSessionWithoutLoss) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0);
  ASSERT_TRUE(rig.start_sim({"--seed", "9"}));
  ASSERT_TRUE(rig.start_daemon());
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 40; }, 120s)) << rig.daemon_log();
  const auto session_before = std::filesystem::canonical(rig.state + "/current").string();
  // The samples known now are on disk once two more capture syncs have completed (the first may
  // have started before they were written).
  const auto syncs = [&] {
    const auto s = rig.request("status");
    return s ? (*s)["capture"]["syncs"].get<std::uint64_t>() : 0;
  };
  const auto known = rig.accepted();
  const auto syncs_then = syncs();
  ASSERT_TRUE(wait_until([&] { return syncs() >= syncs_then + 2; }, 120s)) << rig.daemon_log();
  rig.daemon.reset();  // kill -9
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  const auto st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_TRUE((*st)["session"]["resumed"].get<bool>());
  EXPECT_EQ((*st)["session"]["dir"].get<std::string>(), session_before);
  EXPECT_GE((*st)["samples"]["accepted"].get<std::uint64_t>(), known);
  // And it goes on acquiring into the same session.
  const auto resumed = rig.accepted();
  EXPECT_TRUE(wait_until([&] { return rig.accepted() >= resumed + 10; }, 120s));
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0);
}

TEST(DaemonFaults, SecondDaemonStartupErrorsAndSocketRequests) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1);
  ASSERT_TRUE(rig.start_sim({"--seed", "11"}));
  ASSERT_TRUE(rig.start_daemon());

  {  // same state dir
    Child other;
    ASSERT_TRUE(other.start({bin("nightskyd"), "--device", rig.link, "--state-dir", rig.state,
                             "--config", rig.config, "--socket", tmp.path + "/other.sock"},
                            tmp.path + "/other.log"));
    EXPECT_EQ(other.wait_exit(60s), kExitIoErr);
    EXPECT_NE(read_file(tmp.path + "/other.log").find("in use by another nightskyd"),
              std::string::npos)
        << read_file(tmp.path + "/other.log");
  }
  {  // same device, other state dir: the port lock
    Child other;
    ASSERT_TRUE(
        other.start({bin("nightskyd"), "--device", rig.link, "--state-dir", tmp.path + "/state2",
                     "--config", rig.config, "--socket", tmp.path + "/other2.sock"},
                    tmp.path + "/other2.log"));
    EXPECT_EQ(other.wait_exit(60s), kExitIoErr);
    const std::string log = read_file(tmp.path + "/other2.log");
    EXPECT_TRUE(log.find("busy") != std::string::npos || log.find("in use") != std::string::npos)
        << log;
  }
  {  // missing device
    Child other;
    ASSERT_TRUE(other.start({bin("nightskyd"), "--device", tmp.path + "/nope", "--state-dir",
                             tmp.path + "/state3", "--socket", tmp.path + "/other3.sock"},
                            tmp.path + "/other3.log"));
    EXPECT_EQ(other.wait_exit(60s), kExitNoInput);
    EXPECT_NE(read_file(tmp.path + "/other3.log").find(tmp.path + "/nope"), std::string::npos);
  }

  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 5; }, 120s));
  auto stats = rig.request("stats");
  ASSERT_TRUE(stats);
  EXPECT_EQ((*stats)["class"], "stats");
  EXPECT_EQ((*stats)["schema"], "nightsky-stats/1");
  EXPECT_EQ((*stats)["source"], "live");
  auto status = rig.request(R"({"cmd":"status","id":42})");
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["class"], "status");
  EXPECT_EQ((*status)["id"], 42);
  EXPECT_EQ((*status)["version"], NIGHTSKY_VERSION);
  EXPECT_FALSE((*status)["device"]["identification"].get<std::string>().empty());
  {  // the typed status (stats/daemon_status.hpp) reads a real reply and writes the same text
    nlohmann::json doc = *status;
    doc.erase("id");
    const DaemonStatus typed = status_from_json(doc);
    EXPECT_EQ(to_json(typed).dump(), doc.dump());
    EXPECT_TRUE(typed.device.open);
    EXPECT_EQ(typed.session.dir, std::filesystem::canonical(rig.state + "/current").string());
  }
  auto mark = rig.request("mark focus adjusted");
  ASSERT_TRUE(mark);
  EXPECT_EQ((*mark)["class"], "ok");
  auto bad = rig.request("{not json");
  ASSERT_TRUE(bad);
  EXPECT_EQ((*bad)["class"], "error");
  auto unknown = rig.request("frobnicate");
  ASSERT_TRUE(unknown);
  EXPECT_EQ((*unknown)["class"], "error");
  stats = rig.request("stats");
  ASSERT_TRUE(stats);
  ASSERT_EQ((*stats)["marks"].size(), 1u);
  EXPECT_EQ((*stats)["marks"][0]["text"], "focus adjusted");
  // new-session (we are the daemon's uid): a fresh session directory.
  const std::uint64_t old_accepted = rig.accepted();  // > 5 (waited for above)
  auto ns = rig.request("new-session");
  ASSERT_TRUE(ns);
  EXPECT_EQ((*ns)["class"], "ok") << ns->dump();
  EXPECT_NE((*ns)["session"], (*ns)["previous"]);
  EXPECT_EQ(std::filesystem::canonical(rig.state + "/current").string(),
            (*ns)["session"].get<std::string>());
  {  // a watch line right after new-session: the new session's counts, not the one before's
    const auto line = rig.request("watch");
    ASSERT_TRUE(line);
    const DaemonWatch w = watch_from_json(*line);
    const auto later = rig.request("status");
    ASSERT_TRUE(later);
    EXPECT_LE(w.accepted, (*later)["samples"]["accepted"].get<std::uint64_t>()) << line->dump();
    EXPECT_LT(w.accepted, old_accepted) << line->dump();
    // A watcher then gets a line a second (housekeeping's), of the same session.
    const int fd = connect_control(rig.socket);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::send(fd, "watch\n", 6, MSG_NOSIGNAL), 6);
    std::string buf;
    const auto end = Clock::now() + 30s;
    while (std::count(buf.begin(), buf.end(), '\n') < 2 && Clock::now() < end) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char chunk[4096];
      const ssize_t n = ::read(fd, chunk, sizeof chunk);
      if (n <= 0) break;
      buf.append(chunk, static_cast<std::size_t>(n));
    }
    ::close(fd);
    ASSERT_GE(std::count(buf.begin(), buf.end(), '\n'), 2) << buf;
    const std::size_t nl = buf.find('\n');
    const DaemonWatch first = watch_from_json(nlohmann::json::parse(buf.substr(0, nl)));
    const DaemonWatch second =
        watch_from_json(nlohmann::json::parse(buf.substr(nl + 1, buf.find('\n', nl + 1) - nl - 1)));
    EXPECT_GE(second.accepted, first.accepted) << buf;
    EXPECT_GE(second.t, first.t) << buf;
  }
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 3; }, 120s));
  ASSERT_TRUE(rig.daemon.running());
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0);
}

}  // namespace
}  // namespace nightsky::test
