// Two nightskyd on one port (issue 20): the second is refused by the port's lock with a message
// that says so, and once the first has stopped a new daemon opens the port. The daemons run as
// a non-root user (setpriv to nobody when the test runs as root): root ignores TIOCEXCL, and the
// bug was that the flag outlived the first daemon's close while the simulator kept the tty open.
#include <sys/stat.h>

#include <gtest/gtest.h>

#include "nightsky/core/exit_codes.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

constexpr unsigned kNobody = 65534;

std::vector<std::string> daemon_argv(const DaemonRig& rig, const std::string& tag) {
  std::vector<std::string> argv;
  if (::geteuid() == 0) {
    argv = {"/usr/bin/setpriv", "--reuid=" + std::to_string(kNobody),
            "--regid=" + std::to_string(kNobody), "--clear-groups", "--"};
  }
  const std::vector<std::string> d = {
      bin("nightskyd"), "--device",          rig.link,
      "--state-dir",    rig.dir + "/" + tag, "--config",
      rig.config,       "--socket",          rig.dir + "/" + tag + ".sock"};
  argv.insert(argv.end(), d.begin(), d.end());
  return argv;
}

TEST(DaemonPortLock, SecondDaemonIsRefusedByTheLockAndANewOneOpensThePortAfterTheFirstStops) {
  TempDir tmp("nightsky-port-lock");
  ASSERT_EQ(::chmod(tmp.path.c_str(), 0777), 0);
  DaemonRig rig(tmp.path);
  rig.write_config(0.2);
  ASSERT_TRUE(rig.start_sim({"--rate-hz", "5", "--reply-delay-ms", "5"}));
  if (::geteuid() == 0) {
    // The pty slave belongs to root (0620): let nobody open it, as the dialout group would.
    ASSERT_EQ(::chmod(std::filesystem::canonical(rig.link).c_str(), 0666), 0);
  }

  Child first;
  ASSERT_TRUE(first.start(daemon_argv(rig, "a"), tmp.path + "/a.log"));
  const std::string sock_a = tmp.path + "/a.sock";
  const auto accepted = [](const std::string& sock) -> std::uint64_t {
    auto s = control_request(sock, "status", 5s);
    return s ? (*s)["samples"]["accepted"].get<std::uint64_t>() : 0;
  };
  ASSERT_TRUE(wait_until([&] { return accepted(sock_a) >= 2; }, 120s))
      << read_file(tmp.path + "/a.log");

  Child second;
  ASSERT_TRUE(second.start(daemon_argv(rig, "b"), tmp.path + "/b.log"));
  const auto code = second.wait_exit(120s);
  const std::string log_b = read_file(tmp.path + "/b.log");
  ASSERT_TRUE(code.has_value()) << log_b;
  EXPECT_EQ(*code, kExitIoErr) << log_b;
  EXPECT_NE(log_b.find("is busy: another program holds it exclusively"), std::string::npos)
      << log_b;
  EXPECT_NE(log_b.find("a second nightskyd"), std::string::npos) << log_b;
  EXPECT_GE(accepted(sock_a), 2U);  // the first went on

  first.signal(SIGTERM);
  ASSERT_EQ(first.wait_exit(120s), 0) << read_file(tmp.path + "/a.log");

  // The simulator still holds its side of the tty open: the old TIOCEXCL flag must be gone.
  Child third;
  ASSERT_TRUE(third.start(daemon_argv(rig, "c"), tmp.path + "/c.log"));
  const std::string sock_c = tmp.path + "/c.sock";
  EXPECT_TRUE(wait_until([&] { return accepted(sock_c) >= 2 || !third.running(); }, 120s));
  EXPECT_TRUE(third.running()) << read_file(tmp.path + "/c.log");
  EXPECT_GE(accepted(sock_c), 2U) << read_file(tmp.path + "/c.log");
  third.signal(SIGTERM);
  EXPECT_EQ(third.wait_exit(120s), 0);
}

}  // namespace
}  // namespace nightsky::test
