// ReconnectSchedule (reconnect_schedule.hpp): the delays after a loss (1 s doubling to 30 s,
// reset once a port is open and watched), the path check (a vanished or changed path loses the
// port; a path that reappears or names another node is tried at once) and the deferred loss.
#include "nightsky/daemon/reconnect_schedule.hpp"

#include <chrono>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace nightsky {
namespace {

using std::chrono::milliseconds;
using Do = ReconnectSchedule::PathCheck::Do;

TEST(ReconnectSchedule, BackOffStartsAtOneSecondAndDoublesToThirtySeconds) {
  ReconnectSchedule s;
  EXPECT_EQ(s.backoff(), milliseconds(1000));
  EXPECT_EQ(s.lost(""), milliseconds(1000));
  std::vector<long long> delays;
  for (int i = 0; i < 8; ++i) delays.push_back(s.attempt_failed("").count());
  EXPECT_EQ(delays, (std::vector<long long>{2000, 4000, 8000, 16000, 30000, 30000, 30000, 30000}));
  EXPECT_EQ(s.backoff(), milliseconds(30000));
}

TEST(ReconnectSchedule, AnOpenedPortResetsTheBackOff) {
  ReconnectSchedule s;
  (void)s.lost("");
  for (int i = 0; i < 3; ++i) (void)s.attempt_failed("");
  EXPECT_EQ(s.backoff(), milliseconds(8000));
  s.attempt_succeeded("/dev/pts/7");
  // Opened but not yet watched: a retry then waits the back-off of now, undoubled.
  EXPECT_EQ(s.backoff(), milliseconds(8000));
  s.opened();
  EXPECT_EQ(s.backoff(), milliseconds(1000));
  EXPECT_EQ(s.attempt_failed(""), milliseconds(2000));  // doubling starts again from 1 s
}

TEST(ReconnectSchedule, ALossAlwaysStartsFromOneSecond) {
  ReconnectSchedule s;
  (void)s.lost("");
  for (int i = 0; i < 6; ++i) (void)s.attempt_failed("");
  EXPECT_EQ(s.backoff(), milliseconds(30000));
  // Reopened, then lost again before the watch was confirmed: the loss itself resets.
  s.attempt_succeeded("/dev/pts/7");
  EXPECT_EQ(s.lost("/dev/pts/7"), milliseconds(1000));
  EXPECT_EQ(s.attempt_failed(""), milliseconds(2000));
}

TEST(ReconnectSchedule, AnOpenPortIsLostWhenItsPathVanishesOrNamesAnotherNode) {
  struct Case {
    std::string node_now;
    Do what;
    std::string why;
  };
  const std::vector<Case> cases = {
      {"/dev/pts/7", Do::nothing, ""},
      {"", Do::lose, "device path vanished"},
      {"/dev/pts/9", Do::lose, "device path now names /dev/pts/9"},
  };
  for (const auto& c : cases) {
    ReconnectSchedule s;
    // Whatever the schedule saw before: an open port is judged by its own node.
    for (int lost = 0; lost < 2; ++lost) {
      const auto r = s.check_path(std::string("/dev/pts/7"), c.node_now);
      EXPECT_EQ(r.what, c.what) << c.node_now;
      EXPECT_EQ(r.why, c.why) << c.node_now;
      (void)s.lost("/dev/pts/9");
    }
  }
}

TEST(ReconnectSchedule, WhileClosedAnAttemptIsMadeAtOnceWhenThePathReappears) {
  ReconnectSchedule s;
  (void)s.lost("");  // the path vanished with the device
  EXPECT_EQ(s.check_path(std::nullopt, "").what, Do::nothing);
  EXPECT_EQ(s.check_path(std::nullopt, "/dev/pts/7").what, Do::attempt);
  // That attempt failed with the path still naming the same node: the back-off decides.
  (void)s.attempt_failed("/dev/pts/7");
  EXPECT_EQ(s.check_path(std::nullopt, "/dev/pts/7").what, Do::nothing);
  // Gone again, and back: at once again.
  (void)s.attempt_failed("");
  EXPECT_EQ(s.check_path(std::nullopt, "").what, Do::nothing);
  EXPECT_EQ(s.check_path(std::nullopt, "/dev/pts/7").what, Do::attempt);
}

TEST(ReconnectSchedule, WhileClosedAnAttemptIsMadeAtOnceWhenThePathNamesAnotherNode) {
  ReconnectSchedule s;
  (void)s.lost("/dev/pts/7");  // lost while the path still named the old node (a hang-up)
  EXPECT_EQ(s.check_path(std::nullopt, "/dev/pts/7").what, Do::nothing);
  const auto c = s.check_path(std::nullopt, "/dev/pts/9");
  EXPECT_EQ(c.what, Do::attempt);
  EXPECT_EQ(c.why, "");
  (void)s.attempt_failed("/dev/pts/9");
  EXPECT_EQ(s.check_path(std::nullopt, "/dev/pts/9").what, Do::nothing);
  EXPECT_EQ(s.check_path(std::nullopt, "/dev/pts/7").what, Do::attempt);
}

TEST(ReconnectSchedule, BeforeAnyLossAClosedPortWithAPathIsTriedAtOnce) {
  ReconnectSchedule s;  // (a port opened at start-up but not watched)
  EXPECT_EQ(s.check_path(std::nullopt, "/dev/pts/7").what, Do::attempt);
  EXPECT_EQ(s.check_path(std::nullopt, "").what, Do::nothing);
}

TEST(ReconnectSchedule, ADeferredLossIsTakenOnceWithTheLatestReason) {
  ReconnectSchedule s;
  EXPECT_EQ(s.take_deferred_loss(), std::nullopt);
  s.defer_loss("write: Input/output error");
  s.defer_loss("write: timed out");
  EXPECT_EQ(s.take_deferred_loss(), std::optional<std::string>("write: timed out"));
  EXPECT_EQ(s.take_deferred_loss(), std::nullopt);
}

}  // namespace
}  // namespace nightsky
