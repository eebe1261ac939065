#include "nightsky/daemon/sd_notify.hpp"

#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "support/fake_systemd.hpp"

namespace nightsky {
namespace {

using test::FakeSystemd;
using test::temp_socket_path;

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
