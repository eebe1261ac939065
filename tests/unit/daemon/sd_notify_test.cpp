#include "nightsky/daemon/sd_notify.hpp"

#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstring>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "nightsky/core/unique_fd.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

// Plays systemd: a datagram socket the notifications are sent to.
class FakeSystemd {
 public:
  // `name` is a path, or "@name" for the abstract namespace.
  explicit FakeSystemd(const std::string& name) : name_(name) {
    fd_.reset(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, name.data(), name.size());
    socklen_t len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
    if (name[0] == '@') {
      addr.sun_path[0] = '\0';
    } else {
      ++len;
    }
    EXPECT_EQ(::bind(fd_.get(), reinterpret_cast<sockaddr*>(&addr), len), 0)
        << std::strerror(errno);
    timeval tv{2, 0};
    ::setsockopt(fd_.get(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    ::setenv("NOTIFY_SOCKET", name.c_str(), 1);
  }
  ~FakeSystemd() {
    ::unsetenv("NOTIFY_SOCKET");
    if (name_[0] == '/') ::unlink(name_.c_str());
  }
  std::string receive() {
    char buf[4096];
    const ssize_t n = ::recv(fd_.get(), buf, sizeof buf, 0);
    return n < 0 ? std::string("<nothing>") : std::string(buf, static_cast<std::size_t>(n));
  }

 private:
  std::string name_;
  UniqueFd fd_;
};

std::string temp_socket_path() {
  static const test::TempDir dir("nightsky-notify");
  static int n = 0;
  return dir.path + "/notify-" + std::to_string(++n) + ".sock";
}

TEST(SdNotify, SendsReadyStatusWatchdogStoppingToAPathSocket) {
  FakeSystemd systemd(temp_socket_path());
  auto r = systemd::ready();
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(*r);
  EXPECT_EQ(systemd.receive(), "READY=1");
  ASSERT_TRUE(systemd::status("1234 samples, cross-boresight 1.92\" (1 sigma)"));
  EXPECT_EQ(systemd.receive(), "STATUS=1234 samples, cross-boresight 1.92\" (1 sigma)");
  ASSERT_TRUE(systemd::watchdog());
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");
  ASSERT_TRUE(systemd::stopping());
  EXPECT_EQ(systemd.receive(), "STOPPING=1");
}

TEST(SdNotify, AbstractNamespaceSocket) {
  FakeSystemd systemd("@nightsky-test-notify-" + std::to_string(::getpid()));
  ASSERT_TRUE(systemd::ready());
  EXPECT_EQ(systemd.receive(), "READY=1");
}

TEST(SdNotify, StatusCannotInjectAnotherAssignment) {
  FakeSystemd systemd(temp_socket_path());
  ASSERT_TRUE(systemd::status("line one\nREADY=1"));
  EXPECT_EQ(systemd.receive(), "STATUS=line one READY=1");
}

TEST(SdNotify, WithoutNotifySocketEveryCallIsANoOp) {
  ::unsetenv("NOTIFY_SOCKET");
  auto r = systemd::ready();
  ASSERT_TRUE(r);
  EXPECT_FALSE(*r);
  ASSERT_TRUE(systemd::watchdog());
}

TEST(SdNotify, UnreachableSocketIsAFailureNotACrash) {
  ::setenv("NOTIFY_SOCKET", "/nonexistent-dir/notify.sock", 1);
  auto r = systemd::ready();
  EXPECT_FALSE(r);
  ::setenv("NOTIFY_SOCKET", "relative/path", 1);
  EXPECT_FALSE(systemd::ready());
  ::unsetenv("NOTIFY_SOCKET");
}

TEST(SdNotify, WatchdogIntervalFromTheEnvironment) {
  ::unsetenv("WATCHDOG_USEC");
  ::unsetenv("WATCHDOG_PID");
  EXPECT_FALSE(systemd::watchdog_interval());

  ::setenv("WATCHDOG_USEC", "30000000", 1);
  ASSERT_TRUE(systemd::watchdog_interval());
  EXPECT_EQ(*systemd::watchdog_interval(), std::chrono::seconds(30));

  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  EXPECT_TRUE(systemd::watchdog_interval());
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);
  EXPECT_FALSE(systemd::watchdog_interval());  // meant for another process

  ::unsetenv("WATCHDOG_PID");
  ::setenv("WATCHDOG_USEC", "abc", 1);
  EXPECT_FALSE(systemd::watchdog_interval());
  ::setenv("WATCHDOG_USEC", "0", 1);
  EXPECT_FALSE(systemd::watchdog_interval());
  ::unsetenv("WATCHDOG_USEC");
}

}  // namespace
}  // namespace nightsky
