// Every program answers --version, and exits with the one table of include/nightsky/core/
// exit_codes.hpp (docs/exit-codes.md): 64 for a command line CLI11 rejects (not CLI11's own
// 105/106/109), 66 for an input that does not exist, 78 for a bad configuration file, 65 for a
// malformed capture, 73 for an output that cannot be written.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "nightsky/core/exit_codes.hpp"
#include "support/temp_files.hpp"

namespace {

using nightsky::test::TempDir;

const std::vector<std::string> kPrograms = {"nightskyd", "nightskyctl", "nightsky-replay",
                                            "nightsky-report", "nightsky-sim"};

std::string bin(const std::string& name) {
  return std::string(NIGHTSKY_BIN_DIR) + "/" + name;
}

using Result = nightsky::test::CommandResult;

/// Runs `args` (a shell command line after the program) with a clean environment for the socket.
Result run(const std::string& program, const std::string& args) {
  const TempDir dir("nightsky-exit");
  return nightsky::test::run_command("env -u NIGHTSKY_SOCKET " + bin(program) + " " + args,
                                     dir / "stderr");
}

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

TEST(ExitCodes, VersionPrintsTheProgramAndTheVersion) {
  for (const auto& p : kPrograms) {
    const Result r = run(p, "--version");
    EXPECT_EQ(r.status, nightsky::kExitOk) << p << ": " << r.err;
    EXPECT_EQ(r.out, p + " " + NIGHTSKY_VERSION + "\n") << p;
  }
}

TEST(ExitCodes, HelpIsSuccess) {
  for (const auto& p : kPrograms) {
    const Result r = run(p, "--help");
    EXPECT_EQ(r.status, nightsky::kExitOk) << p << ": " << r.err;
    EXPECT_NE(r.out.find("--version"), std::string::npos) << p << ":\n" << r.out;
  }
}

TEST(ExitCodes, UnknownOptionIsUsageWithCli11sMessage) {
  // Otherwise valid command lines, so that CLI11 names the option (it reports a missing argument
  // first).
  const std::string capture = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";
  const std::vector<std::pair<std::string, std::string>> rest = {
      {"nightskyd", ""},
      {"nightskyctl", "stats"},
      {"nightsky-replay", capture},
      {"nightsky-report", capture + " -o /dev/null"},
      {"nightsky-sim", "capture -o /dev/null"}};
  for (const auto& [p, args] : rest) {
    const Result r = run(p, "--no-such-option " + args);
    EXPECT_EQ(r.status, nightsky::kExitUsage) << p << ": " << r.err;
    EXPECT_NE(r.err.find("--no-such-option"), std::string::npos) << p << ": " << r.err;
    EXPECT_NE(r.err.find("--help"), std::string::npos) << p << ": " << r.err;
  }
}

TEST(ExitCodes, MissingRequiredArgumentIsUsage) {
  const std::string capture = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";
  EXPECT_EQ(run("nightsky-replay", "").status, nightsky::kExitUsage);
  EXPECT_EQ(run("nightsky-report", capture).status, nightsky::kExitUsage);  // no -o
  EXPECT_EQ(run("nightsky-sim", "capture").status, nightsky::kExitUsage);   // no -o
  EXPECT_EQ(run("nightskyctl", "mark").status, nightsky::kExitUsage);       // no text
  const Result d = run("nightskyd", "");                                    // no device
  EXPECT_EQ(d.status, nightsky::kExitUsage) << d.err;
  EXPECT_NE(d.err.find("--device"), std::string::npos) << d.err;
}

TEST(ExitCodes, UnknownOrMissingCommandNamesTheCommands) {
  EXPECT_NE(run("nightskyctl", "foo").err.find("unknown command 'foo'"), std::string::npos);
  for (const char* args : {"foo", ""}) {
    const Result r = run("nightskyctl", args);
    EXPECT_EQ(r.status, nightsky::kExitUsage) << args << ": " << r.err;
    for (const char* c : {"stats", "status", "watch", "mark", "new-session"})
      EXPECT_NE(r.err.find(c), std::string::npos) << "nightskyctl " << args << ": " << r.err;
  }
  const Result s = run("nightsky-sim", "foo");
  EXPECT_EQ(s.status, nightsky::kExitUsage) << s.err;
  EXPECT_NE(s.err.find("capture"), std::string::npos) << s.err;
  EXPECT_NE(s.err.find("pty"), std::string::npos) << s.err;
}

TEST(ExitCodes, BadCommandLineValueIsUsage) {
  EXPECT_EQ(run("nightskyctl", "--timeout-s -1 stats").status, nightsky::kExitUsage);
  const TempDir dir("nightsky-exit");
  EXPECT_EQ(run("nightsky-sim", "capture -o " + (dir / "x.cap").string() + " --rate-hz 0").status,
            nightsky::kExitUsage);
}

TEST(ExitCodes, MissingInputIs66) {
  const TempDir dir("nightsky-exit");
  const std::string missing = dir / "missing.cap";
  const std::string capture = dir / "empty.cap";
  write(capture, "");
  const std::string out = dir / "out.html";
  for (const auto& [p, args] : std::vector<std::pair<std::string, std::string>>{
           {"nightsky-replay", missing},
           {"nightsky-replay", "--config " + (dir / "missing.toml").string() + " " + capture},
           {"nightsky-report", missing + " -o " + out},
           {"nightsky-report",
            "--config " + (dir / "missing.toml").string() + " " + capture + " -o " + out},
           {"nightskyd", "--config " + (dir / "missing.toml").string() + " --device /dev/null"},
           {"nightskyctl", "--socket " + (dir / "no.sock").string() + " stats"},
       }) {
    const Result r = run(p, args);
    EXPECT_EQ(r.status, nightsky::kExitNoInput) << p << " " << args << ": " << r.err;
    EXPECT_FALSE(r.err.empty()) << p << " " << args;
  }
}

// Issue 21: a socket this user may not reach was 74 when the socket's own mode refused and 66
// when its directory did (0750): both are "cannot connect" (74), as docs/exit-codes.md says;
// 66 is only for a socket that is not there. Needs root (to run nightskyctl as nobody).
TEST(ExitCodes, APermissionDeniedSocketIs74WhicheverModeRefuses) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root: nightskyctl runs as nobody (setpriv)";
  const TempDir dir("nightsky-exit-perm");
  ASSERT_EQ(::chmod(dir.path.c_str(), 0755), 0);
  const auto listen_at = [](const std::string& path) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << path;
    EXPECT_EQ(::listen(fd, 4), 0);
    return fd;
  };
  const std::string open_dir = dir / "open", closed_dir = dir / "closed";
  ASSERT_EQ(::mkdir(open_dir.c_str(), 0755), 0);
  ASSERT_EQ(::mkdir(closed_dir.c_str(), 0750), 0);
  const int a = listen_at(open_dir + "/ns.sock");
  ASSERT_EQ(::chmod((open_dir + "/ns.sock").c_str(), 0600), 0);
  const int b = listen_at(closed_dir + "/ns.sock");
  const std::string as_nobody =
      "env -u NIGHTSKY_SOCKET /usr/bin/setpriv --reuid=65534 --regid=65534 --clear-groups -- " +
      bin("nightskyctl") + " --socket ";
  for (const std::string& sock : {open_dir + "/ns.sock", closed_dir + "/ns.sock"}) {
    const Result r = nightsky::test::run_command(as_nobody + sock + " status", dir / "err");
    EXPECT_EQ(r.status, nightsky::kExitIoErr) << sock << ": " << r.err;
    EXPECT_NE(r.err.find("ermission denied"), std::string::npos) << r.err;
  }
  // Not there at all: still "no socket", 66.
  const Result m = nightsky::test::run_command(
      as_nobody + (dir / "open/missing.sock").string() + " status", dir / "err");
  EXPECT_EQ(m.status, nightsky::kExitNoInput) << m.err;
  ::close(a);
  ::close(b);
}

TEST(ExitCodes, BadConfigurationIs78) {
  const TempDir dir("nightsky-exit");
  const std::string capture = dir / "empty.cap";
  write(capture, "");
  const std::string unknown_key = dir / "unknown.toml";
  write(unknown_key, "[estimator]\nno_such_key = 1\n");
  const std::string out_of_range = dir / "range.toml";
  write(out_of_range, "[estimator]\noutlier_gate_arcsec = -1.0\n");
  const std::string not_toml = dir / "syntax.toml";
  write(not_toml, "[estimator\n");
  const std::string dusk_without_site = dir / "dusk.toml";
  write(dusk_without_site, "[session]\nnew_night_at_sun_altitude_deg = -6\n");
  for (const auto& cfg : {unknown_key, out_of_range, not_toml, dusk_without_site}) {
    for (const auto& [p, args] : std::vector<std::pair<std::string, std::string>>{
             {"nightskyd",
              "--config " + cfg + " --device /dev/null --state-dir " + (dir / "state").string()},
             {"nightsky-replay", "--config " + cfg + " " + capture},
             {"nightsky-report",
              "--config " + cfg + " " + capture + " -o " + (dir / "out.html").string()},
         }) {
      const Result r = run(p, args);
      EXPECT_EQ(r.status, nightsky::kExitConfig) << p << " " << args << ": " << r.err;
      EXPECT_FALSE(r.err.empty()) << p << " " << args;
      if (cfg == dusk_without_site) {
        EXPECT_NE(r.err.find("site.latitude_deg"), std::string::npos) << p << ": " << r.err;
      }
    }
  }
  // A flag that sets a configuration key is checked with the file.
  EXPECT_EQ(run("nightsky-replay", "--aberration sideways " + capture).status,
            nightsky::kExitConfig);
}

TEST(ExitCodes, MalformedCaptureIs65) {
  const TempDir dir("nightsky-exit");
  const std::string bad = dir / "bad.cap";
  write(bad, "this is not a capture\nnor is this\n");
  const Result replay = run("nightsky-replay", bad);
  EXPECT_EQ(replay.status, nightsky::kExitDataErr) << replay.err;
  const Result report = run("nightsky-report", bad + " -o " + (dir / "out.html").string());
  EXPECT_EQ(report.status, nightsky::kExitDataErr) << report.err;
}

TEST(ExitCodes, OutputThatCannotBeCreatedIs73) {
  const TempDir dir("nightsky-exit");
  const std::string nowhere = (dir / "no-such-dir").string();
  const Result sim = run("nightsky-sim", "capture --duration-s 10 -o " + nowhere + "/x.cap");
  EXPECT_EQ(sim.status, nightsky::kExitCantCreate) << sim.err;
  const std::string capture = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";
  const Result report = run("nightsky-report", capture + " -o " + nowhere + "/x.html");
  EXPECT_EQ(report.status, nightsky::kExitCantCreate) << report.err;
  const Result csv = run("nightsky-replay", "--samples-csv " + nowhere + "/x.csv " + capture);
  EXPECT_EQ(csv.status, nightsky::kExitCantCreate) << csv.err;
}

TEST(ExitCodes, DaemonStartupFailuresUseTheTable) {
  const TempDir dir("nightsky-exit");
  const std::string state = (dir / "state").string();
  const Result missing =
      run("nightskyd", "--device " + (dir / "no-tty").string() + " --state-dir " + state);
  EXPECT_EQ(missing.status, nightsky::kExitNoInput) << missing.err;
  std::string sock = dir.path + "/";
  sock += std::string(108 - sock.size(), 's');
  const Result long_socket =
      run("nightskyd", "--device /dev/null --state-dir " + state + " --socket " + sock);
  EXPECT_EQ(long_socket.status, nightsky::kExitConfig) << long_socket.err;
  const std::string file = (dir / "a-file").string();
  write(file, "x");
  const Result not_dir = run("nightskyd", "--device /dev/null --state-dir " + file);
  EXPECT_EQ(not_dir.status, nightsky::kExitCantCreate) << not_dir.err;
  // /dev/null exists but is no serial port (ENOTTY): an I/O error on the device.
  const Result not_tty = run("nightskyd", "--device /dev/null --state-dir " + state);
  EXPECT_EQ(not_tty.status, nightsky::kExitIoErr) << not_tty.err;
  for (const Result* r : {&missing, &long_socket, &not_dir, &not_tty})
    EXPECT_NE(r->err.find("cannot start: "), std::string::npos) << r->err;
}

/// Runs nightskyd with its stderr a file that $JOURNAL_STREAM names, as systemd connects a
/// service's stderr to the journal; returns the status and what it wrote.
Result run_daemon_in_journal(const TempDir& dir, const std::string& args) {
  const std::string log = dir / "journal";
  { std::ofstream touch(log, std::ios::trunc); }
  struct stat st {};
  if (::stat(log.c_str(), &st) != 0) return {};
  // `2>` truncates the same file: the inode stays the one the variable names.
  return nightsky::test::run_command(
      "env -u NIGHTSKY_SOCKET JOURNAL_STREAM=" +
          std::to_string(static_cast<unsigned long long>(st.st_dev)) + ":" +
          std::to_string(static_cast<unsigned long long>(st.st_ino)) + " " + bin("nightskyd") +
          " " + args,
      log);
}

TEST(ExitCodes, DaemonStartupFailuresAreAtErrorPriorityInTheJournal) {
  // What `journalctl -p err` shows is the lines whose "<N>" prefix is 3 or less: each start-up
  // failure must be there, with its reason; nothing may be without a prefix.
  const TempDir dir("nightsky-journal");
  const std::string state = (dir / "state").string();
  const std::string unknown_key = dir / "unknown.toml";
  write(unknown_key, "[estimator]\nno_such_key = 1\n");
  const std::string not_toml = dir / "syntax.toml";
  write(not_toml, "[estimator\n");
  const std::string prom_dir = dir / "prom.toml";
  write(prom_dir, "[export]\nprometheus_textfile = \"" + dir.path + "/no-such-dir/x.prom\"\n");
  struct Case {
    std::string args;
    int status;
    std::string reason;  ///< a text the error lines must hold
  };
  const std::vector<Case> cases = {
      {"--no-such-option --device /dev/null", nightsky::kExitUsage, "--no-such-option"},
      {"--state-dir " + state, nightsky::kExitUsage, "no device"},
      {"--state-dir " + state + " --device", nightsky::kExitUsage, "--device"},
      {"--config " + (dir / "missing.toml").string() + " --device /dev/null",
       nightsky::kExitNoInput, "missing.toml"},
      {"--config " + unknown_key + " --device /dev/null --state-dir " + state,
       nightsky::kExitConfig, "no_such_key"},
      {"--config " + not_toml + " --device /dev/null --state-dir " + state, nightsky::kExitConfig,
       "syntax.toml"},
      {"--config " + prom_dir + " --device /dev/null --state-dir " + state,
       nightsky::kExitCantCreate, "prometheus_textfile"},
      {"--device " + (dir / "no-tty").string() + " --state-dir " + state, nightsky::kExitNoInput,
       "no-tty"},
      {"--device /dev/null --state-dir " + state, nightsky::kExitIoErr, "/dev/null"},
  };
  for (const auto& c : cases) {
    const Result r = run_daemon_in_journal(dir, c.args);
    EXPECT_EQ(r.status, c.status) << c.args << ":\n" << r.err;
    std::istringstream in(r.err);
    std::string line, errors;
    std::size_t n = 0;
    while (std::getline(in, line)) {
      ++n;
      // Every line has a priority; a failure is at error priority, never warning or notice.
      EXPECT_TRUE(std::regex_match(line, std::regex("<[0-3]>.*|<[67]>.*")))
          << c.args << ": " << line;
      if (std::regex_match(line, std::regex("<[0-3]>.*"))) errors += line + "\n";
    }
    EXPECT_GE(n, 1u) << c.args;
    EXPECT_NE(errors.find(c.reason), std::string::npos)
        << c.args << ": the error lines do not say why:\n"
        << r.err;
  }
  // Without the journal, the same failures are plain lines (a terminal, a file).
  const Result plain = run("nightskyd", "--no-such-option --device /dev/null");
  EXPECT_EQ(plain.err.find("<3>"), std::string::npos) << plain.err;
  EXPECT_NE(plain.err.find("--no-such-option"), std::string::npos) << plain.err;
}

TEST(ExitCodes, UnknownOptionBeforeTheCommandIsNamed) {
  const Result r = run("nightskyctl", "--bogus");
  EXPECT_EQ(r.status, nightsky::kExitUsage) << r.err;
  EXPECT_NE(r.err.find("unknown option '--bogus'"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("A subcommand is required"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the commands are: stats"), std::string::npos) << r.err;
  const Result sim = run("nightsky-sim", "--bogus");
  EXPECT_EQ(sim.status, nightsky::kExitUsage) << sim.err;
  EXPECT_NE(sim.err.find("unknown option '--bogus'"), std::string::npos) << sim.err;
}

TEST(ExitCodes, HelpNamesTheProgramNotItsPath) {
  for (const auto& p : kPrograms) {
    const Result r = run(p, "--help");
    EXPECT_EQ(r.status, nightsky::kExitOk) << p;
    EXPECT_NE(r.out.find("Usage: " + p + " "), std::string::npos) << p << ":\n" << r.out;
    EXPECT_EQ(r.out.find(NIGHTSKY_BIN_DIR), std::string::npos) << p << ":\n" << r.out;
  }
}

TEST(ExitCodes, SimPtyLinkThatCannotBeCreatedIs73) {
  const TempDir dir("nightsky-exit");
  const std::string file = (dir / "tty").string();
  write(file, "precious");
  const Result r = run("nightsky-sim", "pty --link " + file + " --duration-s 5");
  EXPECT_EQ(r.status, nightsky::kExitCantCreate) << r.err;
  EXPECT_NE(r.err.find("not a symlink"), std::string::npos) << r.err;
}

TEST(ExitCodes, SimPtyRefusesTheCaptureTimeLineOptions) {
  // A live night is timed by the host's clock: these would be ignored, so they are usage errors.
  const TempDir dir("nightsky-exit");
  const std::string link = (dir / "tty").string();
  for (const std::string opt : {"--leap-midnight 2017-01-01T00:00:00Z",
                                "--start 2026-12-18T19:00:00Z", "--gap-s 60", "--gap-start-s 10"}) {
    const Result r = run("nightsky-sim", "pty --link " + link + " " + opt);
    EXPECT_EQ(r.status, nightsky::kExitUsage) << opt << ": " << r.err;
    EXPECT_NE(r.err.find(opt.substr(0, opt.find(' '))), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("nightsky-sim capture"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link))) << opt;
  }
}

TEST(ExitCodes, ReplayOfAGoodNightIsSuccess) {
  const std::string capture = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";
  const Result r = run("nightsky-replay", capture);
  EXPECT_EQ(r.status, nightsky::kExitOk) << r.err;
}

TEST(ExitCodes, TheTableIsSysexits) {
  // The values scripts and the unit's RestartPreventExitStatus= rely on.
  EXPECT_EQ(nightsky::kExitUsage, 64);
  EXPECT_EQ(nightsky::kExitDataErr, 65);
  EXPECT_EQ(nightsky::kExitNoInput, 66);
  EXPECT_EQ(nightsky::kExitCantCreate, 73);
  EXPECT_EQ(nightsky::kExitIoErr, 74);
  EXPECT_EQ(nightsky::kExitConfig, 78);
  for (const auto& e : nightsky::kExitCodes) EXPECT_FALSE(e.meaning.empty()) << e.code;
}

}  // namespace
