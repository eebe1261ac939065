// DeviceLink on a real EventLoop and a real pseudo-terminal: the slave is opened by
// SerialPort::open through a symlink (as /dev/serial/by-id/ names a tracker, and as the end-to-end
// tests do), the test plays the tracker on the master side. Waits are on the listener's calls,
// never on time.
#include "nightsky/daemon/device_link.hpp"

#include <unistd.h>

#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nightsky/core/errno_text.hpp"
#include "support/pty.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

using namespace std::chrono_literals;

/// What the link told its listener, in order.
struct LinkRecorder final : DeviceLink::Listener {
  struct Open {
    std::string path, node, description;
  };
  std::vector<Open> opens;
  std::vector<std::string> losses;
  std::vector<std::uint8_t> bytes;
  int reads_done = 0;
  std::vector<std::string> calls;  ///< "open", "lost", "bytes", "done"

  void on_open(const std::string& path, const std::string& node,
               const std::string& description) override {
    opens.push_back({path, node, description});
    calls.emplace_back("open");
  }
  void on_bytes(std::span<const std::uint8_t> b) override {
    bytes.insert(bytes.end(), b.begin(), b.end());
    calls.emplace_back("bytes");
  }
  void on_lost(const std::string& why) override {
    losses.push_back(why);
    calls.emplace_back("lost");
  }
  void on_read_done() override {
    ++reads_done;
    calls.emplace_back("done");
  }
};

/// Turns the loop until `done` (false after 20 s: a bound so that a broken link fails the test
/// instead of hanging it; the tests never depend on how long anything takes).
bool run_link_loop_until(EventLoop& loop, const std::function<bool()>& done) {
  const auto give_up = std::chrono::steady_clock::now() + 20s;
  while (!done()) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    auto r = loop.run_once(50ms);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
  }
  return true;
}

/// A pty, a symlink to its slave in a temporary directory, a loop and a link on the symlink
/// (the real SerialPort::open), opened and installed.
struct LinkRig {
  test::TestPty pty = test::open_test_pty();
  test::TempDir dir{"nightsky-device-link"};
  std::string path = dir.path + "/usb-Sinclair_ST-16RT2-if00-port0";
  std::unique_ptr<EventLoop> loop;
  LinkRecorder rec;
  int open_calls = 0;
  std::unique_ptr<DeviceLink> link;

  LinkRig() {
    EXPECT_EQ(::symlink(pty.slave.c_str(), path.c_str()), 0);
    auto l = EventLoop::create();
    EXPECT_TRUE(l);
    loop = std::move(l).value();
    link = std::make_unique<DeviceLink>(
        *loop, path, 115200,
        [this](const std::string& p, int baud) {
          ++open_calls;
          return SerialPort::open(p, baud);
        },
        rec);
    auto port = link->open_port();
    EXPECT_TRUE(port) << (port ? "" : port.error().message);
    if (port) link->install(std::move(port.value()));
  }
  void point_path_at(const std::string& target) {
    std::filesystem::remove(path);
    ASSERT_EQ(::symlink(target.c_str(), path.c_str()), 0);
  }
};

TEST(DeviceLink, InstallTellsTheListenerAndBytesGoBothWays) {
  LinkRig rig;
  ASSERT_TRUE(rig.link->is_open());
  ASSERT_EQ(rig.rec.opens.size(), 1u);
  EXPECT_EQ(rig.rec.opens[0].path, rig.path);
  EXPECT_EQ(rig.rec.opens[0].node, rig.pty.slave);
  EXPECT_NE(rig.rec.opens[0].description.find(rig.pty.slave), std::string::npos)
      << rig.rec.opens[0].description;
  EXPECT_EQ(rig.link->node(), rig.pty.slave);
  EXPECT_EQ(rig.link->description(), rig.rec.opens[0].description);
  EXPECT_EQ(rig.open_calls, 1);

  // Tracker -> host: every byte value, through the loop's readable events to on_bytes.
  std::vector<std::uint8_t> sent;
  for (int i = 0; i < 256; ++i) sent.push_back(static_cast<std::uint8_t>(i));
  ASSERT_EQ(::write(rig.pty.master.get(), sent.data(), sent.size()),
            static_cast<ssize_t>(sent.size()));
  ASSERT_TRUE(run_link_loop_until(*rig.loop, [&] { return rig.rec.bytes.size() >= sent.size(); }));
  EXPECT_EQ(rig.rec.bytes, sent);
  EXPECT_GE(rig.rec.reads_done, 1);
  EXPECT_EQ(rig.rec.calls.back(), "done");  // each readable event ends with on_read_done

  // Host -> tracker.
  const std::vector<std::uint8_t> request = {0xC0, 0x0E, 0x11, 0x92, 0x2F, 0xC0};
  ASSERT_TRUE(rig.link->write(request));
  EXPECT_EQ(test::read_fd_until(rig.pty.master.get(), request.size(), 20'000), request);
  EXPECT_FALSE(rig.link->apply_deferred_loss());
  EXPECT_TRUE(rig.rec.losses.empty());
  EXPECT_EQ(rig.link->counters().device_losses, 0u);
}

TEST(DeviceLink, HangUpIsALossWithItsReasonAndWritesThenFail) {
  LinkRig rig;
  ASSERT_TRUE(rig.link->is_open());
  rig.pty.master.reset();  // the tracker's cable pulled: the slave is hung up
  ASSERT_TRUE(run_link_loop_until(*rig.loop, [&] { return !rig.rec.losses.empty(); }));
  ASSERT_EQ(rig.rec.losses.size(), 1u);
  // read() == 0 or EIO (kernel-dependent, serial_port_test.cpp), or EPOLLHUP without data; the
  // port's own wording names the path.
  const std::string& why = rig.rec.losses[0];
  EXPECT_TRUE(why.find("hung up") != std::string::npos || why == "hang-up on the port" ||
              why.find("(EIO)") != std::string::npos)
      << why;
  if (why != "hang-up on the port") {
    EXPECT_NE(why.find(rig.path), std::string::npos) << why;
  }
  EXPECT_FALSE(rig.link->is_open());
  EXPECT_TRUE(rig.link->node().empty());
  EXPECT_TRUE(rig.link->description().empty());
  EXPECT_EQ(rig.link->counters().device_losses, 1u);
  EXPECT_EQ(rig.link->counters().reconnects, 0u);

  const std::array<std::uint8_t, 3> bytes = {1, 2, 3};
  auto w = rig.link->write(bytes);
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().message, "port closed");
  EXPECT_FALSE(rig.link->apply_deferred_loss());  // not a second loss
  EXPECT_EQ(rig.link->counters().device_losses, 1u);
}

TEST(DeviceLink, TheStatusBlockOfAnOpenPortAndAfterAHangUp) {
  LinkRig rig;
  ASSERT_TRUE(rig.link->is_open());
  StatusDevice d = rig.link->status("ST-16RT2 test");
  EXPECT_EQ(d.path, rig.path);
  EXPECT_TRUE(d.open);
  EXPECT_EQ(d.node, rig.pty.slave);
  EXPECT_EQ(d.description, rig.rec.opens.at(0).description);
  EXPECT_NE(d.description.find(rig.pty.slave), std::string::npos) << d.description;
  EXPECT_EQ(d.identification, "ST-16RT2 test");
  EXPECT_EQ(d.reconnects, 0u);
  EXPECT_EQ(d.losses, 0u);
  EXPECT_EQ(d.open_failures, 0u);

  rig.pty.master.reset();  // hung up
  ASSERT_TRUE(run_link_loop_until(*rig.loop, [&] { return !rig.rec.losses.empty(); }));
  d = rig.link->status("ST-16RT2 test");
  EXPECT_EQ(d.path, rig.path);
  EXPECT_FALSE(d.open);
  EXPECT_EQ(d.node, "");
  EXPECT_EQ(d.description, "");
  EXPECT_EQ(d.identification, "ST-16RT2 test");  // the daemon's, kept while the port is closed
  EXPECT_EQ(d.losses, 1u);
  EXPECT_EQ(d.reconnects, 0u);
  EXPECT_EQ(d.open_failures, 0u);
}

TEST(DeviceLink, TheBackOffTimerRetriesAndCountsAFailedOpen) {
  LinkRig rig;
  rig.pty.master.reset();  // the pty goes, and its slave node with it
  ASSERT_TRUE(run_link_loop_until(*rig.loop, [&] { return !rig.rec.losses.empty(); }));
  // The first attempt is the back-off timer's (ReconnectSchedule::kFirst after the loss); the
  // symlink dangles, so it fails and is counted, and the next one is scheduled.
  ASSERT_TRUE(
      run_link_loop_until(*rig.loop, [&] { return rig.link->counters().open_failures >= 1; }));
  EXPECT_EQ(rig.link->counters().open_failures, 1u);
  EXPECT_EQ(rig.open_calls, 2);
  EXPECT_FALSE(rig.link->is_open());
  EXPECT_EQ(rig.rec.opens.size(), 1u);

  // A new device behind the path: the path check tries at once, not after the doubled back-off.
  test::TestPty second = test::open_test_pty();
  rig.point_path_at(second.slave);
  rig.link->check_path();
  ASSERT_TRUE(rig.link->is_open());
  EXPECT_EQ(rig.link->counters().reconnects, 1u);
  ASSERT_EQ(rig.rec.opens.size(), 2u);
  EXPECT_EQ(rig.rec.opens[1].node, second.slave);
}

TEST(DeviceLink, PathRemovedThenRecreatedReopensAtOnce) {
  LinkRig rig;
  ASSERT_TRUE(rig.link->is_open());
  std::filesystem::remove(rig.path);
  rig.link->check_path();  // the once-a-second check
  ASSERT_EQ(rig.rec.losses, std::vector<std::string>{"device path vanished"});
  EXPECT_FALSE(rig.link->is_open());
  EXPECT_EQ(rig.link->counters().device_losses, 1u);
  rig.link->check_path();  // still missing: nothing tried
  EXPECT_EQ(rig.open_calls, 1);

  // The path is back: reopened by the next check, without running the loop (no back-off wait).
  ASSERT_EQ(::symlink(rig.pty.slave.c_str(), rig.path.c_str()), 0);
  rig.link->check_path();
  ASSERT_TRUE(rig.link->is_open());
  EXPECT_EQ(rig.link->counters().reconnects, 1u);
  EXPECT_EQ(rig.link->counters().open_failures, 0u);
  EXPECT_EQ(rig.open_calls, 2);
  ASSERT_EQ(rig.rec.opens.size(), 2u);
  EXPECT_EQ(rig.rec.opens[1].node, rig.pty.slave);
  EXPECT_EQ((std::vector<std::string>{"open", "lost", "open"}), rig.rec.calls);

  // The reopened port carries bytes.
  const std::array<std::uint8_t, 4> hello = {0xC0, 'h', 'i', 0xC0};
  ASSERT_EQ(::write(rig.pty.master.get(), hello.data(), hello.size()), 4);
  ASSERT_TRUE(run_link_loop_until(*rig.loop, [&] { return rig.rec.bytes.size() >= 4; }));
  EXPECT_EQ(rig.rec.bytes, std::vector<std::uint8_t>(hello.begin(), hello.end()));
}

TEST(DeviceLink, PathNamingAnotherNodeIsALossAndAFailedOpenIsCountedAndRetried) {
  LinkRig rig;
  const std::string not_a_tty = rig.dir.path + "/not-a-tty";
  std::ofstream(not_a_tty) << "x";
  rig.point_path_at(not_a_tty);
  rig.link->check_path();
  ASSERT_EQ(rig.rec.losses.size(), 1u);
  EXPECT_EQ(rig.rec.losses[0],
            "device path now names " + std::filesystem::canonical(not_a_tty).string());

  // The path names a node other than at the loss's: tried at once, and refused (not a tty).
  test::TestPty other = test::open_test_pty();
  rig.point_path_at("/dev/null");
  rig.link->check_path();
  EXPECT_FALSE(rig.link->is_open());
  EXPECT_EQ(rig.link->counters().open_failures, 1u);
  rig.link->check_path();  // the same node: left to the back-off timer
  EXPECT_EQ(rig.link->counters().open_failures, 1u);
  EXPECT_EQ(rig.open_calls, 2);

  // Retried when the path names a tty again.
  rig.point_path_at(other.slave);
  rig.link->check_path();
  ASSERT_TRUE(rig.link->is_open());
  EXPECT_EQ(rig.link->node(), other.slave);
  EXPECT_EQ(rig.link->counters().reconnects, 1u);
  EXPECT_EQ(rig.link->counters().open_failures, 1u);
  EXPECT_EQ(rig.link->counters().device_losses, 1u);
}

TEST(DeviceLink, AFailedWriteKeepsTheLossUntilItIsApplied) {
  LinkRig rig;
  rig.pty.master.reset();
  // Before the loop has seen the hang-up: the write fails with the device gone ...
  const std::array<std::uint8_t, 3> bytes = {1, 2, 3};
  auto w = rig.link->write(bytes);
  ASSERT_FALSE(w);
  EXPECT_TRUE(is_device_gone(w.error().errno_value)) << w.error().message;
  // ... and the port stays open until the caller can act on it (the engine's service is over).
  EXPECT_TRUE(rig.link->is_open());
  EXPECT_TRUE(rig.rec.losses.empty());
  EXPECT_TRUE(rig.link->apply_deferred_loss());
  ASSERT_EQ(rig.rec.losses.size(), 1u);
  EXPECT_EQ(rig.rec.losses[0], w.error().message);
  EXPECT_FALSE(rig.link->is_open());
  EXPECT_EQ(rig.link->counters().device_losses, 1u);
  EXPECT_FALSE(rig.link->apply_deferred_loss());
}

TEST(DeviceLink, CloseIsNotALossAndNothingIsReopenedAfterIt) {
  LinkRig rig;
  rig.link->close();
  EXPECT_FALSE(rig.link->is_open());
  EXPECT_TRUE(rig.rec.losses.empty());
  EXPECT_EQ(rig.link->counters().device_losses, 0u);
  rig.link->check_path();  // the path still names the pty
  EXPECT_FALSE(rig.link->is_open());
  EXPECT_EQ(rig.open_calls, 1);
  EXPECT_EQ(rig.rec.opens.size(), 1u);
}

}  // namespace
}  // namespace nightsky
