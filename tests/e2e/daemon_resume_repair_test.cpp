// nightskyd resuming a session whose capture cannot be replayed as it is (issue 21): an empty
// capture or a torn header (`# nights`) recorded nothing, so the header is written again and the
// session goes on; a capture that is malformed further on is left exactly as it was and a new
// session is started, with an error that names it: never an exit that systemd would restart
// into the same failure for the rest of the night.
#include <gtest/gtest.h>

#include <string>

#include "nightsky/capture/capture_archive.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

void plant_session(const std::string& state, const std::string& id, const std::string& capture) {
  std::filesystem::create_directories(state + "/" + id);
  std::ofstream(state + "/" + id + "/capture", std::ios::binary) << capture;
  std::filesystem::create_directory_symlink(id, state + "/current");
}

TEST(DaemonResumeRepair, AnEmptyOrTornHeaderIsWrittenAgainAndTheSessionGoesOn) {
  for (const std::string& torn : {std::string(), std::string("# nights")}) {
    TempDir tmp;
    DaemonRig rig(tmp.path);
    rig.write_config(0.1, 1.0, 1.0);
    const std::string id = "2026-12-01T00-00-00Z";
    plant_session(rig.state, id, torn);
    ASSERT_TRUE(rig.start_sim({"--seed", "21"}));
    ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
    ASSERT_TRUE(wait_until([&] { return rig.accepted() > 3; }, 120s)) << rig.daemon_log();
    const std::string log = rig.daemon_log();
    EXPECT_NE(log.find("has no complete header (" + std::to_string(torn.size()) +
                       " bytes, nothing recorded): writing its header again"),
              std::string::npos)
        << log;
    // The same session directory, now a capture from its first byte.
    EXPECT_EQ(current_target(rig.state), std::filesystem::canonical(rig.state + "/" + id).string());
    rig.daemon.signal(SIGTERM);
    ASSERT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();
    const std::string cap = read_file(rig.state + "/" + id + "/capture");
    EXPECT_EQ(cap.rfind("# nightsky-capture 1\n# device: ", 0), 0u) << cap.substr(0, 80);
    const auto out = run_capture(bin("nightsky-replay") + " --json " + rig.state + "/" + id +
                                 "/capture 2>/dev/null");
    const auto j = nlohmann::json::parse(out, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << out;
    EXPECT_GT(j["samples"]["accepted"].get<std::uint64_t>(), 3u);
    rig.sim.kill_and_wait(SIGTERM);
  }
}

TEST(DaemonResumeRepair, AMalformedCaptureIsLeftAsItWasAndANewSessionStarts) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 1.0);
  const std::string id = "2026-12-01T00-00-00Z";
  const std::string bad = "# nightsky-capture 1\n1000 rx zz-not-hex\n2000 ev link open\n";
  plant_session(rig.state, id, bad);
  ASSERT_TRUE(rig.start_sim({"--seed", "22"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();  // running, not exited 65
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 3; }, 120s)) << rig.daemon_log();
  const std::string log = rig.daemon_log();
  const auto at = log.find("[error] cannot resume session ");
  ASSERT_NE(at, std::string::npos) << log;
  EXPECT_NE(log.find(id + ": ", at), std::string::npos) << log;  // names the session
  EXPECT_NE(log.find("the session is left as it was and a new one is started"), std::string::npos)
      << log;
  EXPECT_NE(current_target(rig.state), std::filesystem::canonical(rig.state + "/" + id).string());
  // Its bytes are kept, nothing appended: a finished session, it is compressed in the
  // background (losslessly, verified) like any other.
  const std::string dir = rig.state + "/" + id;
  const std::string original = tmp.path + "/original.cap";
  std::ofstream(original, std::ios::binary) << bad;
  ASSERT_TRUE(wait_until(
      [&] {
        return !std::filesystem::exists(dir + "/capture") &&
               std::filesystem::exists(dir + "/capture.zst");
      },
      60s))
      << rig.daemon_log();
  const auto same = verify_archive(dir + "/capture.zst", original);
  EXPECT_TRUE(same) << (same ? "" : same.error().to_string());
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();
}

// SIGSTOP (a paused VM, a starved host): the daemon could not poll, so this is a host stall,
// logged as one with its length, not "tracker silent" (silence_warning_s is 4 s here, the stop
// 6 s: before, the first update after SIGCONT warned of a silent tracker).
TEST(DaemonHostStall, AStoppedDaemonReportsAHostStallNotASilentTracker) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  std::ofstream(rig.config) << "[acquisition]\npoll_interval_s = 0.1\nreply_timeout_s = 0.09\n"
                               "silence_warning_s = 4.0\n[daemon]\nstats_interval_s = 1.0\n"
                               "[clock]\nrequire_sync = false\nmax_error_s = 1000.0\n";
  ASSERT_TRUE(rig.start_sim({"--seed", "23"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 3; }, 120s)) << rig.daemon_log();
  rig.daemon.signal(SIGSTOP);
  std::this_thread::sleep_for(6s);  // the fault itself (longer than SilenceMonitor::kStallGap)
  rig.daemon.signal(SIGCONT);
  ASSERT_TRUE(wait_until(
      [&] {
        return rig.daemon_log().find("host stall: nightskyd did not run for") != std::string::npos;
      },
      60s))
      << rig.daemon_log();
  const auto st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_GE((*st)["acquisition"]["host_stalls"].get<int>(), 1);
  EXPECT_GE((*st)["acquisition"]["longest_host_stall_s"].get<double>(), 5.0);
  EXPECT_EQ(rig.daemon_log().find("tracker silent"), std::string::npos) << rig.daemon_log();
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();
}

// A clock in 2263 (past the end of int64 nanoseconds, 2262-04-11) used to name the session
// 1678-06-12. libfaketime (Debian's faketime package) sets the daemon's CLOCK_REALTIME only;
// skipped when it is not installed.
TEST(DaemonClockRange, AClockIn2263BeginsNoSession) {
#if defined(__SANITIZE_ADDRESS__)
  // libfaketime, preloaded, would come before the ASan runtime, which then refuses to start.
  GTEST_SKIP() << "libfaketime cannot be preloaded into a sanitized nightskyd";
#endif
  const std::string lib = "/usr/lib/x86_64-linux-gnu/faketime/libfaketime.so.1";
  if (!std::filesystem::exists(lib)) GTEST_SKIP() << "libfaketime not installed (" << lib << ")";
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 1.0);
  ASSERT_TRUE(rig.start_sim({"--seed", "24"}));
  const std::vector<std::string> argv = {bin("nightskyd"), "--device", rig.link,
                                         "--state-dir",    rig.state,  "--config",
                                         rig.config,       "--socket", rig.socket};
  ASSERT_TRUE(rig.daemon.start(
      argv, rig.dir + "/daemon.log",
      {"LD_PRELOAD=" + lib, "FAKETIME=@2263-01-01 00:00:00", "FAKETIME_DONT_FAKE_MONOTONIC=1"}));
  EXPECT_EQ(rig.daemon.wait_exit(60s), 75) << rig.daemon_log();
  const std::string log = rig.daemon_log();
  EXPECT_NE(log.find("the system clock reads 9246182400 s since 1970: year 2263 is outside the "
                     "dates nightsky handles (1970-01-01 to 2200-01-01 UTC); no session is begun "
                     "until the clock is set"),
            std::string::npos)
      << log;
  // (The log line's own timestamp is spdlog's, which wraps too: no session is named by it.)
  for (const auto& e : std::filesystem::directory_iterator(rig.state)) {
    EXPECT_EQ(e.path().filename().string(), ".lock");  // no session directory, no `current`
  }
}

}  // namespace
}  // namespace nightsky::test
