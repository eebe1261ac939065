// Tier 4: the real `nightsky-sim pty` over a pseudo-terminal, driven the way nightskyd drives a
// tracker (raw termios, SLIP/NSP through the library's LinkTracker), including the hang-up and
// return behind the same symlink, the garbage burst, the stall and a clean SIGTERM. Faults are
// placed by the test's requests and signals, never by a clock the test races.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/protocol/link_tracker.hpp"
#include "nightsky/protocol/nsp.hpp"
#include "support/temp_files.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace nightsky;

const std::string kSim = std::string(NIGHTSKY_BIN_DIR) + "/nightsky-sim";

std::int64_t mono_ms() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1'000'000;
}

UtcNs utc_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return UtcNs{static_cast<std::int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec};
}

/// A running nightsky-sim with its stdout on a pipe; SIGTERM and reaped on destruction.
class SimProcess {
 public:
  /// stderr_path: where the simulator's log goes (empty: inherited).
  explicit SimProcess(std::vector<std::string> args, std::string stderr_path = {})
      : stderr_path_(std::move(stderr_path)) {
    int p[2];
    if (pipe2(p, O_CLOEXEC) != 0) return;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, p[1], STDOUT_FILENO);
    if (!stderr_path_.empty())
      posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, stderr_path_.c_str(),
                                       O_WRONLY | O_CREAT | O_APPEND, 0644);
    args.insert(args.begin(), kSim);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, kSim.c_str(), &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
    close(p[1]);
    out_ = p[0];
    fcntl(out_, F_SETFL, O_NONBLOCK);
  }
  ~SimProcess() {
    stop();
    if (out_ >= 0) close(out_);
  }
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  bool started() const { return pid_ > 0; }

  /// The next stdout line, or nullopt after timeout_ms.
  std::optional<std::string> line(int timeout_ms) {
    const std::int64_t deadline = mono_ms() + timeout_ms;
    for (;;) {
      const auto nl = buf_.find('\n');
      if (nl != std::string::npos) {
        std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return l;
      }
      const auto left = deadline - mono_ms();
      if (left <= 0) return std::nullopt;
      pollfd pf{out_, POLLIN, 0};
      if (poll(&pf, 1, static_cast<int>(left)) <= 0) continue;
      char c[256];
      const ssize_t n = read(out_, c, sizeof c);
      if (n == 0) return std::nullopt;
      if (n > 0) buf_.append(c, static_cast<std::size_t>(n));
    }
  }

  /// Waits (at most timeout_ms, a failure bound) until the simulator's log holds `text`.
  bool log_has(const std::string& text, int timeout_ms) const {
    const std::int64_t deadline = mono_ms() + timeout_ms;
    while (test::read_file(stderr_path_).find(text) == std::string::npos) {
      if (mono_ms() >= deadline) return false;
      usleep(20'000);
    }
    return true;
  }

  void signal(int sig) const {
    if (pid_ > 0) kill(pid_, sig);
  }

  /// Waits (at most timeout_ms, a failure bound) for the simulator to exit by itself; its exit
  /// status, or -2 when it is still running.
  int wait_exit(int timeout_ms) {
    if (pid_ <= 0) return status_;
    const std::int64_t deadline = mono_ms() + timeout_ms;
    int st = 0;
    while (waitpid(pid_, &st, WNOHANG) != pid_) {
      if (mono_ms() >= deadline) return -2;
      usleep(20'000);
    }
    pid_ = -1;
    return status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }

  /// SIGTERM, then the exit status (-1 when it had to be killed: not gone within 60 s).
  int stop() {
    if (pid_ <= 0) return status_;
    kill(pid_, SIGTERM);
    int st = 0;
    for (int i = 0; i < 1200; ++i) {
      if (waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
        return status_;
      }
      usleep(50'000);
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &st, 0);
    pid_ = -1;
    return status_ = -1;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  int status_ = -1;
  std::string buf_;
  std::string stderr_path_;
};

/// The host's side of the port: raw termios, like libserialport sets it up.
int open_raw(const std::string& path) {
  const int fd = open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return fd;
  termios tio{};
  tcgetattr(fd, &tio);
  cfmakeraw(&tio);
  tcsetattr(fd, TCSANOW, &tio);
  return fd;
}

/// Sends one request through a LinkTracker and collects outcomes until one arrives or timeout.
std::vector<nsp::LinkOutcome> exchange(int fd, nsp::LinkTracker& link,
                                       std::vector<nsp::LinkOutcome>& outcomes,
                                       const std::vector<std::uint8_t>& wire, int timeout_ms) {
  outcomes.clear();
  EXPECT_EQ(write(fd, wire.data(), wire.size()), static_cast<ssize_t>(wire.size()));
  link.on_tx(utc_now(), wire);
  const std::int64_t deadline = mono_ms() + timeout_ms;
  while (outcomes.empty() && mono_ms() < deadline) {
    pollfd pf{fd, POLLIN, 0};
    if (poll(&pf, 1, 50) <= 0) continue;
    std::uint8_t buf[512];
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n > 0)
      link.on_rx(utc_now(), std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)));
  }
  return outcomes;
}

/// The worked example of st16-protocol.md: COMBINATION, GO 0x2F, selection 0x00001F.
const std::vector<std::uint8_t> kWorkedExample = {0xc0, 0x0e, 0x11, 0x92, 0x2f, 0x1f,
                                                  0x00, 0x00, 0x50, 0x69, 0xc0};

class SimPty : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<test::TempDir>("nightsky-sim-pty");
    dir_ = scratch_->path;
    link_ = (dir_ / "tracker").string();
    if (!fs::exists(kSim)) GTEST_SKIP() << kSim << " not built";
  }
  void TearDown() override { scratch_.reset(); }

  std::unique_ptr<test::TempDir> scratch_;
  fs::path dir_;
  std::string link_;
  nsp::ProtocolConfig cfg_;
  std::vector<nsp::LinkOutcome> outcomes_;
  nsp::LinkTracker link_tracker_{cfg_,
                                 [this](const nsp::LinkOutcome& o) { outcomes_.push_back(o); }};
};

TEST_F(SimPty, AnswersTheWorkedExampleAndPing) {
  // The library's request encoder gives exactly the worked example's bytes.
  ASSERT_EQ(nsp::encode_message(nsp::make_combination_request(cfg_, 0x2F, 0x1F)), kWorkedExample);

  SimProcess sim({"pty", "--link", link_, "--seed", "7"});
  ASSERT_TRUE(sim.started());
  const auto path = sim.line(60'000);
  ASSERT_TRUE(path) << "no pty path on stdout";
  EXPECT_EQ(path->rfind("/dev/pts/", 0), 0U) << *path;
  EXPECT_EQ(fs::read_symlink(link_).string(), *path);

  const int fd = open_raw(link_);
  ASSERT_GE(fd, 0);
  for (int i = 0; i < 3; ++i) {
    const auto out = exchange(fd, link_tracker_, outcomes_, kWorkedExample, 30'000);
    ASSERT_EQ(out.size(), 1U) << "request " << i;
    ASSERT_EQ(out[0].kind, nsp::LinkOutcome::Kind::solution);
    const auto& q = out[0].solution.q_raw;
    EXPECT_NEAR(std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), 1.0, 1e-9);
    EXPECT_NE(out[0].solution.return_code & nsp::kRcConsistentSolution, 0U);
    EXPECT_EQ(out[0].solution.sequence, static_cast<std::uint32_t>(i + 1));
    // A fixed sensor turns with the Earth (st16-protocol.md): |omega| ~ 7.29e-5 rad/s.
    const auto& w = out[0].solution.omega_rad_s;
    EXPECT_NEAR(std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), 7.29e-5, 1e-6);
  }
  const auto ping = exchange(fd, link_tracker_, outcomes_,
                             nsp::encode_message(nsp::make_ping_request(cfg_)), 30'000);
  ASSERT_EQ(ping.size(), 1U);
  EXPECT_EQ(ping[0].kind, nsp::LinkOutcome::Kind::ping_reply);
  EXPECT_EQ(ping[0].ident, "ST-16RT2 nightsky-sim 1.0");
  const auto& c = link_tracker_.counters();
  EXPECT_EQ(c.bad_frames, 0U) << "junk " << c.junk_runs << " framing " << c.framing_errors
                              << " parse " << c.parse_errors << " stray " << c.stray_frames;
  close(fd);

  EXPECT_EQ(sim.stop(), 0);
  EXPECT_FALSE(fs::is_symlink(link_)) << "the link is removed at a clean exit";
}

TEST_F(SimPty, SameSeedSameAttitudeSequence) {
  // Noise is drawn per request from the seeded model: two runs give the same sequence of
  // deviations (the attitude itself moves with the request time).
  std::array<std::vector<double>, 2> first;
  for (int run = 0; run < 2; ++run) {
    SimProcess sim({"pty", "--seed", "11", "--nacks", "0.5"});
    const auto path = sim.line(60'000);
    ASSERT_TRUE(path);
    const int fd = open_raw(*path);
    ASSERT_GE(fd, 0);
    for (int i = 0; i < 8; ++i) {
      const auto out = exchange(fd, link_tracker_, outcomes_, kWorkedExample, 30'000);
      ASSERT_EQ(out.size(), 1U);
      first[static_cast<std::size_t>(run)].push_back(
          out[0].kind == nsp::LinkOutcome::Kind::solution ? 1.0 : 0.0);
    }
    close(fd);
    link_tracker_.finish();
  }
  EXPECT_EQ(first[0], first[1]) << "the same seed gives the same NACK pattern";
}

TEST_F(SimPty, HangUpAndReturnBehindTheLink) {
  const std::string log = (dir_ / "sim.log").string();
  // Placed by events, not by the clock: the hang-up meets the second request, and the device
  // stays away until the test has looked and sends SIGUSR1.
  SimProcess sim({"pty", "--link", link_, "--hangup-after-requests", "1", "--return-on-usr1"}, log);
  const auto first = sim.line(60'000);
  ASSERT_TRUE(first);
  const int fd = open_raw(link_);
  ASSERT_GE(fd, 0);
  const auto ping = nsp::encode_message(nsp::make_ping_request(cfg_));
  ASSERT_EQ(exchange(fd, link_tracker_, outcomes_, ping, 30'000).size(), 1U);

  // The second request is met with the hang-up: POLLHUP, then read() gives 0 or EIO (what
  // nightskyd must detect itself). Nothing of it was answered.
  ASSERT_EQ(write(fd, ping.data(), ping.size()), static_cast<ssize_t>(ping.size()));
  pollfd pf{fd, POLLIN, 0};
  ASSERT_EQ(poll(&pf, 1, 60'000), 1);
  EXPECT_NE(pf.revents & POLLHUP, 0);
  std::uint8_t b[16];
  const ssize_t n = read(fd, b, sizeof b);
  EXPECT_TRUE(n == 0 || (n < 0 && errno == EIO)) << n << " " << errno;
  close(fd);
  // The link went before the pty closed, so it is gone for whoever sees the hang-up.
  EXPECT_FALSE(fs::exists(fs::symlink_status(link_))) << "the link goes with the device";
  ASSERT_TRUE(sim.log_has("hang-up: closed " + *first +
                              " after 1 answered requests; back at "
                              "SIGUSR1",
                          60'000))
      << test::read_file(log);
  EXPECT_FALSE(fs::exists(fs::symlink_status(link_))) << "back before SIGUSR1";

  // The return: a new pty under a new path, the same link.
  sim.signal(SIGUSR1);
  const auto second = sim.line(60'000);
  ASSERT_TRUE(second);
  EXPECT_NE(*second, *first);
  EXPECT_EQ(fs::read_symlink(link_).string(), *second);
  link_tracker_.finish();
  const int fd2 = open_raw(link_);
  ASSERT_GE(fd2, 0);
  const auto out = exchange(fd2, link_tracker_, outcomes_, kWorkedExample, 30'000);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, nsp::LinkOutcome::Kind::solution);
  close(fd2);
  EXPECT_EQ(sim.stop(), 0);
  EXPECT_NE(test::read_file(log).find("\"frames_received\":3"), std::string::npos)
      << test::read_file(log);
  EXPECT_NE(test::read_file(log).find("\"answered\":2"), std::string::npos) << test::read_file(log);
}

TEST_F(SimPty, GarbageBurstHasNoFrameDelimiter) {
  constexpr std::size_t kBytes = 200'000;
  // The burst may start before the test opens the slave: the simulator holds the slave open,
  // so the bytes wait in the pty (and its own queue) for the reader.
  SimProcess sim({"pty", "--garbage-after", "0.2", "--garbage-bytes", std::to_string(kBytes)});
  const auto path = sim.line(60'000);
  ASSERT_TRUE(path);
  const int fd = open_raw(*path);
  ASSERT_GE(fd, 0);
  std::size_t got = 0, fends = 0;
  const std::int64_t deadline = mono_ms() + 120'000;  // a failure bound
  while (got < kBytes && mono_ms() < deadline) {
    pollfd pf{fd, POLLIN, 0};
    if (poll(&pf, 1, 100) <= 0) continue;
    std::uint8_t buf[4096];
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n <= 0) continue;
    for (ssize_t i = 0; i < n; ++i) fends += buf[i] == nsp::kFend;
    got += static_cast<std::size_t>(n);
    usleep(1000);  // a slow reader: the simulator must queue, not block or drop
  }
  EXPECT_EQ(got, kBytes);
  EXPECT_EQ(fends, 0U);
  // The link still works after the burst.
  const auto out = exchange(fd, link_tracker_, outcomes_,
                            nsp::encode_message(nsp::make_ping_request(cfg_)), 30'000);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, nsp::LinkOutcome::Kind::ping_reply);
  close(fd);
}

TEST_F(SimPty, StallIgnoresRequestsForItsLength) {
  const std::string log = (dir_ / "sim.log").string();
  // The stall begins once one request was answered and ends when one more was ignored: counted
  // in requests, so the test's pace does not matter.
  SimProcess sim({"pty", "--stall-after-requests", "1", "--stall-requests", "1"}, log);
  const auto path = sim.line(60'000);
  ASSERT_TRUE(path);
  const int fd = open_raw(*path);
  ASSERT_GE(fd, 0);
  const auto ping = nsp::encode_message(nsp::make_ping_request(cfg_));
  ASSERT_EQ(exchange(fd, link_tracker_, outcomes_, ping, 60'000).size(), 1U);
  ASSERT_TRUE(sim.log_has("stall: not answering the next 1 requests", 60'000))
      << test::read_file(log);
  // (No reply within 300 ms: a slow machine only makes a wrong reply later, never this fail.)
  EXPECT_TRUE(exchange(fd, link_tracker_, outcomes_, ping, 300).empty()) << "answered in a stall";
  ASSERT_TRUE(sim.log_has("stall over: answering again (1 requests ignored)", 60'000))
      << test::read_file(log);
  const auto out = exchange(fd, link_tracker_, outcomes_, ping, 60'000);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, nsp::LinkOutcome::Kind::ping_reply);
  close(fd);
  EXPECT_EQ(sim.stop(), 0);
  EXPECT_NE(test::read_file(log).find("\"ignored_in_stall\":1"), std::string::npos)
      << test::read_file(log);
}

TEST_F(SimPty, StallOptionsNeedAStartAndALength) {
  // A length without a start (or the reverse) is a usage error, not a stall that never comes.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"pty", "--stall-requests", "3"},
        std::vector<std::string>{"pty", "--stall-after-requests", "3"},
        std::vector<std::string>{"pty", "--stall-after", "1", "--stall-after-requests", "3",
                                 "--stall-s", "1"},
        std::vector<std::string>{"pty", "--return-on-usr1"},
        std::vector<std::string>{"pty", "--hangup-after", "1", "--hangup-after-requests", "1"}}) {
    SimProcess sim(args, (dir_ / "usage.log").string());
    EXPECT_FALSE(sim.line(60'000)) << "a pty was served for " << args[1];
    EXPECT_EQ(sim.wait_exit(60'000), 64) << args[1];
  }
}

// `pty --trackers N`: N slave paths, one a line, behind LINK.1 ... LINK.N; at SIGTERM the links
// go and the mount's truth is written (the live mount's figures: tests/e2e/joint_live_test.cpp).
TEST_F(SimPty, MountServesEachTrackerOnItsOwnPty) {
  const std::string truth = (dir_ / "mount.truth.json").string();
  SimProcess sim({"pty", "--trackers", "2", "--link", link_, "--truth", truth, "--rate-hz", "10"},
                 (dir_ / "mount.log").string());
  std::vector<std::string> paths;
  for (int k = 0; k < 2; ++k) {
    const auto l = sim.line(60'000);
    ASSERT_TRUE(l) << test::read_file(dir_ / "mount.log");
    paths.push_back(*l);
    EXPECT_EQ(fs::canonical(link_ + "." + std::to_string(k + 1)), fs::canonical(*l));
  }
  EXPECT_NE(paths[0], paths[1]);
  EXPECT_FALSE(fs::exists(link_)) << "LINK itself is not made, only LINK.K";
  EXPECT_EQ(sim.stop(), 0);
  EXPECT_FALSE(fs::exists(link_ + ".1"));
  EXPECT_FALSE(fs::exists(link_ + ".2"));
  const auto doc = nlohmann::json::parse(test::read_file(truth));
  EXPECT_EQ(doc["schema"], "nightsky-sim-mount/1");
  EXPECT_EQ(doc["mode"], "pty");
  ASSERT_EQ(doc["trackers"].size(), 2u);
  EXPECT_EQ(doc["trackers"][1]["pty"], paths[1]);
  EXPECT_EQ(doc["trackers"][1]["link"], link_ + ".2");
  EXPECT_EQ(doc["trackers"][0]["injected"]["requests"], 0);  // nobody asked
  EXPECT_EQ(doc["common_std_arcsec"]["samples"], 0);
  EXPECT_EQ(doc["motion"]["tilt_arcsec_enu"], nlohmann::json({3.0, 2.0, 0.0}));  // the default
}

TEST_F(SimPty, MountOptionsAreCheckedBeforeAnyPty) {
  // A mount option or --truth without --trackers N >= 2 would be silently ignored; a link fault
  // is one tracker's; a per-tracker list has N entries: usage errors (64), no pty served.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"pty", "--clock-rate-ppm", "1"},
        std::vector<std::string>{"pty", "--truth", (dir_ / "t.json").string()},
        std::vector<std::string>{"pty", "--trackers", "1", "--mount-tilt-arcsec", "1", "1", "1"},
        std::vector<std::string>{"pty", "--trackers", "3", "--hangup-after", "1"},
        std::vector<std::string>{"pty", "--trackers", "3", "--stall-after", "1", "--stall-s", "1"},
        std::vector<std::string>{"pty", "--trackers", "2", "--tracker-noise-arcsec", "1", "2", "3"},
        std::vector<std::string>{"pty", "--trackers", "2", "--start", "2026-12-18T19:00:00Z"}}) {
    SimProcess sim(args, (dir_ / "usage.log").string());
    EXPECT_FALSE(sim.line(60'000)) << "a pty was served for " << args[1] << " " << args[2];
    EXPECT_EQ(sim.wait_exit(60'000), 64) << args[1] << " " << args[2];
  }
  EXPECT_NE(
      test::read_file(dir_ / "usage.log").find("--hangup-after is a link fault of one tracker"),
      std::string::npos)
      << test::read_file(dir_ / "usage.log");
  // A truth that could never be written (a directory): 73 before any pty is opened.
  SimProcess dir_truth({"pty", "--trackers", "2", "--truth", dir_.string()});
  EXPECT_FALSE(dir_truth.line(60'000));
  EXPECT_EQ(dir_truth.wait_exit(60'000), 73);
}

TEST_F(SimPty, RefusesToReplaceANonLink) {
  {
    std::FILE* f = std::fopen(link_.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fclose(f);
  }
  SimProcess sim({"pty", "--link", link_});
  // line() ends at the end of the simulator's stdout, i.e. when it exits.
  EXPECT_FALSE(sim.line(60'000)) << "no path is announced without its link";
  EXPECT_EQ(sim.wait_exit(60'000), 73);  // EX_CANTCREAT: the --link cannot be created
  EXPECT_TRUE(fs::is_regular_file(link_)) << "a regular file is never replaced";
}

}  // namespace
