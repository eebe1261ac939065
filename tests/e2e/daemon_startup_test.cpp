// nightskyd end to end: start-up that fails leaves the state directory as it was (a second
// daemon refused for the socket, a socket path over 107 bytes, a missing device, a device that is
// a regular file or a directory), with the exit status of docs/exit-codes.md; SIGHUP is logged
// and the night goes on; the journal log format; the tracker-silence warning and its recovery
// line.
#include <sys/stat.h>

#include <gtest/gtest.h>

#include <map>
#include <regex>

#include "nightsky/core/exit_codes.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

namespace fs = std::filesystem;

/// Every entry under `dir` (recursively, symlinks not followed) -> its content (a symlink's
/// target, "<dir>" for a directory) and, for files and directories, the modification time, so
/// that two snapshots compare a whole tree: a file rewritten with the same bytes, or one created
/// and removed again, shows too.
std::map<std::string, std::string> snapshot(const std::string& dir) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  if (!fs::exists(dir, ec)) return out;
  const auto mtime = [](const fs::path& p) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0) return std::string("?");
    return std::to_string(st.st_mtim.tv_sec) + "." + std::to_string(st.st_mtim.tv_nsec);
  };
  out["."] = "<dir> " + mtime(dir);
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    const auto& p = it->path();
    const std::string rel = p.lexically_relative(dir).string();
    if (it->is_symlink(ec)) {
      out[rel] = "-> " + fs::read_symlink(p, ec).string();
    } else if (it->is_directory(ec)) {
      out[rel] = "<dir> " + mtime(p);
    } else {
      out[rel] = read_file(p.string()) + "\n<mtime " + mtime(p) + ">";
    }
  }
  return out;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

/// Runs nightskyd with `args` to its exit (it must fail to start); its exit status, stderr in
/// `log`.
std::optional<int> run_failing_daemon(const std::vector<std::string>& args,
                                      const std::string& log) {
  Child d;
  std::vector<std::string> argv = {bin("nightskyd")};
  argv.insert(argv.end(), args.begin(), args.end());
  if (!d.start(argv, log)) return std::nullopt;
  return d.wait_exit(20s);
}

TEST(DaemonStartup, ASecondDaemonRefusedForTheSocketLeavesItsStateDirAsItWas) {
  TempDir tmp;
  // B: a night already recorded in its own state directory (resumable), its daemon stopped.
  DaemonRig b(tmp.path + "/b");
  fs::create_directories(b.dir);
  b.write_config(0.1);
  ASSERT_TRUE(b.start_sim({"--seed", "21"}));
  ASSERT_TRUE(b.start_daemon()) << b.daemon_log();
  ASSERT_TRUE(wait_until([&] { return b.accepted() > 5; }, 60s)) << b.daemon_log();
  b.daemon.signal(SIGTERM);
  ASSERT_EQ(b.daemon.wait_exit(10s), 0) << b.daemon_log();
  const auto before = snapshot(b.state);
  ASSERT_TRUE(before.count("current"));
  ASSERT_GT(before.size(), 3u);

  // A: running, on the socket B's second start is given.
  DaemonRig a(tmp.path + "/a");
  fs::create_directories(a.dir);
  a.write_config(0.1);
  ASSERT_TRUE(a.start_sim({"--seed", "22"}));
  ASSERT_TRUE(a.start_daemon()) << a.daemon_log();

  for (const bool new_session : {false, true}) {
    std::vector<std::string> args = {"--device", b.link,   "--state-dir", b.state,
                                     "--config", b.config, "--socket",    a.socket};
    if (new_session) args.push_back("--new-session");
    const std::string log = tmp.path + (new_session ? "/refused-new.log" : "/refused.log");
    EXPECT_EQ(run_failing_daemon(args, log), kExitIoErr) << read_file(log);
    EXPECT_NE(read_file(log).find("already listening on control socket " + a.socket),
              std::string::npos)
        << read_file(log);
    // Nothing appended to B's capture, no session created, `current` not repointed, the lock
    // file not rewritten.
    EXPECT_EQ(snapshot(b.state), before) << "new_session=" << new_session;
  }
  // A is unharmed: still serving on its socket.
  auto st = a.request("status");
  ASSERT_TRUE(st);
  EXPECT_EQ((*st)["pid"].get<long long>(), static_cast<long long>(a.daemon.pid()));
  a.daemon.signal(SIGTERM);
  EXPECT_EQ(a.daemon.wait_exit(10s), 0);
}

TEST(DaemonStartup, ASocketPathOver107BytesIs78AndCreatesNothing) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1);
  ASSERT_TRUE(rig.start_sim({"--seed", "23"}));
  std::string sock = tmp.path + "/";
  sock += std::string(108 - sock.size(), 's');
  ASSERT_EQ(sock.size(), 108u);
  const std::string log = tmp.path + "/long.log";
  EXPECT_EQ(run_failing_daemon({"--device", rig.link, "--state-dir", rig.state, "--config",
                                rig.config, "--socket", sock},
                               log),
            kExitConfig)
      << read_file(log);
  EXPECT_NE(read_file(log).find("108 bytes"), std::string::npos) << read_file(log);
  EXPECT_FALSE(fs::exists(rig.state)) << "a state directory was created";
  EXPECT_FALSE(fs::exists(sock));
}

TEST(DaemonStartup, AMissingDeviceIs66AndCreatesNothing) {
  TempDir tmp;
  const std::string state = tmp.path + "/state";
  const std::string log = tmp.path + "/nodev.log";
  EXPECT_EQ(run_failing_daemon({"--device", tmp.path + "/nope", "--state-dir", state, "--socket",
                                tmp.path + "/s.sock"},
                               log),
            kExitNoInput)
      << read_file(log);
  EXPECT_NE(read_file(log).find(tmp.path + "/nope"), std::string::npos) << read_file(log);
  EXPECT_FALSE(fs::exists(state));
  EXPECT_FALSE(fs::exists(tmp.path + "/s.sock"));
}

TEST(DaemonStartup, ADeviceThatIsNotASerialPortIs74AndLeavesTheStateDirAsItWas) {
  TempDir tmp;
  // A night recorded (resumable), its daemon stopped: the state directory a mistyped --device
  // must not touch.
  DaemonRig rig(tmp.path + "/rec");
  fs::create_directories(rig.dir);
  rig.write_config(0.1);
  ASSERT_TRUE(rig.start_sim({"--seed", "29"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 5; }, 60s)) << rig.daemon_log();
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();
  const auto before = snapshot(rig.state);
  ASSERT_TRUE(before.count("current"));
  ASSERT_TRUE(before.count(".lock"));
  ASSERT_GT(before.size(), 4u);
  ASSERT_FALSE(fs::exists(rig.socket));

  const std::string file = tmp.path + "/a-file";
  { std::ofstream(file) << "not a tty\n"; }
  const std::string dir = tmp.path + "/a-directory";
  fs::create_directories(dir);
  const std::string fresh = tmp.path + "/fresh-state";
  int run = 0;
  for (const std::string& device : {file, dir}) {
    for (const std::string& state : {rig.state, fresh}) {
      for (const bool new_session : {false, true}) {
        const std::string sock = tmp.path + "/s" + std::to_string(run) + ".sock";
        std::vector<std::string> args = {"--device", device,     "--state-dir", state,
                                         "--config", rig.config, "--socket",    sock};
        if (new_session) args.push_back("--new-session");
        const std::string log = tmp.path + "/run" + std::to_string(run++) + ".log";
        const std::string what = device + " on " + state + (new_session ? " --new-session" : "");
        EXPECT_EQ(run_failing_daemon(args, log), kExitIoErr) << what << "\n" << read_file(log);
        EXPECT_NE(read_file(log).find(device + " is not a serial port (not a terminal device)"),
                  std::string::npos)
            << what << "\n"
            << read_file(log);
        EXPECT_EQ(read_file(log).find("new session"), std::string::npos) << read_file(log);
        EXPECT_FALSE(fs::exists(sock)) << what;
        if (state == fresh) {
          EXPECT_FALSE(fs::exists(fresh)) << "a state directory was created: " << what;
        } else {
          EXPECT_EQ(snapshot(rig.state), before) << what;
        }
      }
    }
  }
  EXPECT_EQ(read_file(file), "not a tty\n");
  EXPECT_TRUE(fs::is_empty(dir));
  // The recorded night still resumes, on the real device.
  rig.daemon.reset();
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  auto st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_TRUE((*st)["session"]["resumed"].get<bool>());
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0);
}

TEST(DaemonStartup, AStateDirThatIsAFileIs73AndIsLeftAlone) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1);
  ASSERT_TRUE(rig.start_sim({"--seed", "24"}));
  { std::ofstream(rig.state) << "mine"; }
  const std::string log = tmp.path + "/file.log";
  EXPECT_EQ(run_failing_daemon({"--device", rig.link, "--state-dir", rig.state, "--config",
                                rig.config, "--socket", rig.socket},
                               log),
            kExitCantCreate)
      << read_file(log);
  EXPECT_NE(read_file(log).find("not a directory"), std::string::npos) << read_file(log);
  EXPECT_EQ(read_file(rig.state), "mine");
  EXPECT_FALSE(fs::exists(rig.socket));
}

TEST(DaemonSignals, SighupIsLoggedAndTheNightGoesOn) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1);
  ASSERT_TRUE(rig.start_sim({"--seed", "25"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 5; }, 60s)) << rig.daemon_log();
  rig.daemon.signal(SIGHUP);
  ASSERT_TRUE(wait_until(
      [&] { return rig.daemon_log().find("SIGHUP from pid") != std::string::npos; }, 60s))
      << rig.daemon_log();
  EXPECT_NE(rig.daemon_log().find("the night goes on"), std::string::npos);
  const auto after = rig.accepted();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= after + 10; }, 60s)) << rig.daemon_log();
  ASSERT_TRUE(rig.daemon.running());
  auto stats = rig.request("stats");
  ASSERT_TRUE(stats);
  EXPECT_EQ((*stats)["class"], "stats");
  auto st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_EQ((*st)["signals"]["hangups"].get<std::uint64_t>(), 1u);
  EXPECT_FALSE((*st)["session"]["resumed"].get<bool>());  // the same session, not a restart
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(10s), 0);
}

TEST(DaemonLog, UnderTheJournalLinesCarryPrioritiesAndNoTimestamp) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  // The clock rule as shipped (require_sync): the clock warning is <4> when the clock fails it.
  {
    std::ofstream f(rig.config);
    f << "[acquisition]\npoll_interval_s = 0.1\nreply_timeout_s = 0.09\n"
      << "[clock]\npps_device = \"" << tmp.path << "/no-pps\"\n";
  }
  ASSERT_TRUE(rig.start_sim({"--seed", "26"}));
  // The daemon's stderr is this file; JOURNAL_STREAM names it, as systemd does for the journal.
  const std::string log = rig.dir + "/daemon.log";
  { std::ofstream touch(log); }
  struct stat st {};
  ASSERT_EQ(::stat(log.c_str(), &st), 0);
  const std::string env =
      "JOURNAL_STREAM=" + std::to_string(static_cast<unsigned long long>(st.st_dev)) + ":" +
      std::to_string(static_cast<unsigned long long>(st.st_ino));
  ASSERT_TRUE(rig.start_daemon({}, {env})) << rig.daemon_log();
  ASSERT_TRUE(wait_until(
      [&] {
        return rig.daemon_log().find("nightskyd " NIGHTSKY_VERSION " running") != std::string::npos;
      },
      10s))
      << rig.daemon_log();
  auto status = rig.request("status");
  ASSERT_TRUE(status);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(10s), 0);

  std::istringstream in(rig.daemon_log());
  std::string line;
  std::size_t lines = 0;
  std::string clock_line, pps_line;
  while (std::getline(in, line)) {
    ++lines;
    EXPECT_TRUE(std::regex_match(line, std::regex("<[2-7]>.*"))) << line;
    EXPECT_EQ(line.find("[20"), std::string::npos) << "a timestamp of our own: " << line;
    if (line.find("clock: ") != std::string::npos && clock_line.empty()) clock_line = line;
    if (line.find("PPS monitor off") != std::string::npos) pps_line = line;
  }
  EXPECT_GE(lines, 4u);
  EXPECT_EQ(pps_line.rfind("<4>PPS monitor off", 0), 0u) << pps_line;
  ASSERT_FALSE(clock_line.empty()) << rig.daemon_log();
  if (!(*status)["clock"]["ok"].get<bool>()) {
    EXPECT_EQ(clock_line.rfind("<4>clock: ", 0), 0u) << clock_line;
    EXPECT_NE(clock_line.find("docs/clock.md"), std::string::npos) << clock_line;
    EXPECT_NE(clock_line.find("clock.require_sync"), std::string::npos) << clock_line;
  } else {
    EXPECT_EQ(clock_line.rfind("<6>clock: ", 0), 0u) << clock_line;
  }
  EXPECT_NE(rig.daemon_log().find("<6>device open: "), std::string::npos) << rig.daemon_log();
}

TEST(DaemonLog, WithoutTheJournalLinesAreTimestamped) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1);
  ASSERT_TRUE(rig.start_sim({"--seed", "27"}));
  // JOURNAL_STREAM inherited from a parent whose stderr was the journal, but ours is a file.
  ASSERT_TRUE(rig.start_daemon({}, {"JOURNAL_STREAM=8:12345"})) << rig.daemon_log();
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(10s), 0);
  const std::string log = rig.daemon_log();
  EXPECT_TRUE(std::regex_search(
      log, std::regex(R"(^\[\d{4}-\d\d-\d\d \d\d:\d\d:\d\d\.\d{3}\] \[nightskyd\] \[info\] )")))
      << log;
  EXPECT_EQ(log.find("<6>"), std::string::npos) << log;
}

TEST(DaemonWarnings, ASilentTrackerIsWarnedAboutOnceAndItsReturnLogged) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 2.0, "");
  {
    // silence_warning_s belongs to [acquisition], which write_config opens first.
    std::string cfg = read_file(rig.config);
    cfg.replace(cfg.find("[acquisition]\n"), 14, "[acquisition]\nsilence_warning_s = 2.0\n");
    std::ofstream(rig.config) << cfg;
  }
  // The tracker stops answering once it has answered 20 requests, for 20 s.
  ASSERT_TRUE(rig.start_sim({"--seed", "28", "--stall-after-requests", "20", "--stall-s", "20"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(wait_until(
      [&] {
        return rig.daemon_log().find("tracker silent: no valid reply for") != std::string::npos;
      },
      30s))
      << rig.daemon_log();
  // The warning is up while the stall lasts (18 s of it are left).
  auto st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_TRUE((*st)["acquisition"]["tracker_silent"].get<bool>()) << st->dump();
  EXPECT_GE((*st)["acquisition"]["tracker_silent_s"].get<double>(), 2.0);
  EXPECT_EQ((*st)["acquisition"]["silence_warnings"].get<std::uint64_t>(), 1u);
  ASSERT_TRUE(wait_until(
      [&] { return rig.daemon_log().find("tracker answering again after") != std::string::npos; },
      40s))
      << rig.daemon_log();
  const std::string log = rig.daemon_log();
  EXPECT_EQ(count_of(log, "tracker silent: "), 1u) << log;
  EXPECT_EQ(count_of(log, "tracker answering again after"), 1u) << log;
  std::smatch m;
  ASSERT_TRUE(
      std::regex_search(log, m, std::regex(R"(answering again after ([0-9.]+) s of silence)")))
      << log;
  const double silent_s = std::stod(m[1].str());
  // At least what status showed during the silence; at most the 20 s stall and some slack (the
  // daemon counts from its last reply, the 20th, just before the stall).
  EXPECT_GE(silent_s, (*st)["acquisition"]["tracker_silent_s"].get<double>()) << log;
  EXPECT_LE(silent_s, 30.0) << log;
  const auto after = rig.accepted();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= after + 5; }, 60s)) << log;
  st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_FALSE((*st)["acquisition"]["tracker_silent"].get<bool>());
  EXPECT_LT((*st)["acquisition"]["tracker_silent_s"].get<double>(), 2.0);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(10s), 0);
}

}  // namespace
}  // namespace nightsky::test
