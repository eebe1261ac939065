// When the daemon warns the person on watch (operator_warnings.hpp), on a time the test sets:
// the tracker's silence (once, and once on recovery with the silent time) and the clock warning
// repeated every 10 minutes while the clock fails the rule.
#include "nightsky/daemon/operator_warnings.hpp"

#include <gtest/gtest.h>

namespace nightsky {
namespace {

using namespace std::chrono_literals;
using Kind = SilenceMonitor::Event::Kind;
using Say = ClockWarningSchedule::Say;

const SilenceMonitor::Clock::time_point kT0{1000s};

TEST(SilenceMonitor, WarnsOnceAfterTheThresholdAndOnceOnRecovery) {
  SilenceMonitor m(10s);
  m.start(5, kT0);
  EXPECT_FALSE(m.update(6, kT0 + 100ms));  // a reply
  EXPECT_FALSE(m.update(6, kT0 + 10s));    // 9.9 s since it
  EXPECT_FALSE(m.warned());
  const auto w = m.update(6, kT0 + 100ms + 10s);
  ASSERT_TRUE(w);
  EXPECT_EQ(w->kind, Kind::silent);
  EXPECT_EQ(w->silent_for, 10s);
  EXPECT_TRUE(m.warned());
  EXPECT_EQ(m.warnings(), 1u);
  // Silent on: no second warning, however long.
  for (int i = 1; i <= 35; ++i) EXPECT_FALSE(m.update(6, kT0 + 10s + i * 1s)) << i;
  EXPECT_EQ(m.silent_for(kT0 + 45s + 100ms), 45s);
  const auto r = m.update(7, kT0 + 45s + 100ms);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, Kind::answering_again);
  EXPECT_EQ(r->silent_for, 45s);
  EXPECT_FALSE(m.warned());
  EXPECT_FALSE(m.update(8, kT0 + 45s + 200ms));  // replies again: nothing to say
  EXPECT_EQ(m.silent_for(kT0 + 45s + 700ms), 500ms);
  EXPECT_EQ(m.warnings(), 1u);
}

TEST(SilenceMonitor, ShortGapsSayNothing) {
  SilenceMonitor m(10s);
  m.start(0, kT0);
  std::uint64_t replies = 0;
  for (int i = 1; i <= 100; ++i) {
    // A reply every 9 s: never 10 s of silence.
    EXPECT_FALSE(m.update(++replies, kT0 + i * 9s)) << i;
  }
  EXPECT_EQ(m.warnings(), 0u);
}

TEST(SilenceMonitor, SilenceCountsFromThePortOpenAndNotWhileClosed) {
  SilenceMonitor m(10s);
  EXPECT_FALSE(m.update(0, kT0 + 1h));  // never started: nothing counted
  EXPECT_FALSE(m.silent_for(kT0));
  m.start(0, kT0);
  const auto w = m.update(0, kT0 + 12s);  // no reply at all since the port opened
  ASSERT_TRUE(w);
  EXPECT_EQ(w->silent_for, 12s);
  m.stop();  // device lost: its own log line, no recovery line later
  EXPECT_FALSE(m.warned());
  EXPECT_FALSE(m.update(0, kT0 + 1h));
  EXPECT_FALSE(m.silent_for(kT0 + 1h));
  m.start(0, kT0 + 2h);
  EXPECT_FALSE(m.update(1, kT0 + 2h + 1s));
  EXPECT_EQ(m.warnings(), 1u);
}

// Issue 21: SIGSTOP for 30 s (or a paused VM) is a gap in the daemon's own updates, which come
// every second while it runs: reported as a host stall, and that time is not tracker silence.
TEST(SilenceMonitor, AGapInTheUpdatesIsAHostStallNotASilentTracker) {
  SilenceMonitor m(10s, SilenceMonitor::kStallGap);
  m.start(0, kT0);
  std::uint64_t replies = 0;
  for (int i = 1; i <= 5; ++i) EXPECT_FALSE(m.update(++replies, kT0 + i * 1s)) << i;
  const auto stall = m.update(replies, kT0 + 35s);  // stopped from 5 s to 35 s
  ASSERT_TRUE(stall);
  EXPECT_EQ(stall->kind, Kind::host_stall);
  EXPECT_EQ(stall->silent_for, 30s);
  EXPECT_FALSE(m.warned());
  EXPECT_EQ(m.host_stalls(), 1u);
  EXPECT_EQ(m.longest_host_stall(), 30s);
  // Running again: the tracker answers at once, nothing about silence is said.
  EXPECT_FALSE(m.update(++replies, kT0 + 35s + 200ms));
  EXPECT_EQ(m.warnings(), 0u);
  // A tracker really silent after the stall is still warned about, counted from the resume.
  for (int i = 1; i < 10; ++i) EXPECT_FALSE(m.update(replies, kT0 + 35s + 200ms + i * 1s)) << i;
  const auto w = m.update(replies, kT0 + 45s + 200ms);
  ASSERT_TRUE(w);
  EXPECT_EQ(w->kind, Kind::silent);
  EXPECT_EQ(w->silent_for, 10s);
  // Updates 4.9 s apart (a busy machine) are no stall.
  SilenceMonitor b(100s, SilenceMonitor::kStallGap);
  b.start(0, kT0);
  for (int i = 1; i <= 10; ++i) EXPECT_FALSE(b.update(0, kT0 + i * 4900ms)) << i;
  EXPECT_EQ(b.host_stalls(), 0u);
}

TEST(ClockWarningSchedule, WarnsAtStartThenEveryTenMinutesWhileItLasts) {
  ClockWarningSchedule s;
  EXPECT_EQ(s.update(false, kT0, true), Say::warn);
  int again = 0;
  // Readings every 2 s for an hour: warnings again at 10, 20, ... 60 min, never between.
  for (auto t = kT0 + 2s; t <= kT0 + 60min; t += 2s) {
    const Say say = s.update(false, t);
    if (say == Say::warn_again) {
      ++again;
      EXPECT_EQ((t - kT0) % 10min, 0s) << std::chrono::duration<double>(t - kT0).count();
    } else {
      EXPECT_EQ(say, Say::nothing);
    }
  }
  EXPECT_EQ(again, 6);
  EXPECT_EQ(s.failing_for(kT0 + 61min), 61min);
}

TEST(ClockWarningSchedule, ChangesAreSaidOnceAndRecoveryEndsTheRepeat) {
  ClockWarningSchedule s;
  EXPECT_EQ(s.update(true, kT0, true), Say::ok);
  EXPECT_EQ(s.update(true, kT0 + 2s), Say::nothing);
  EXPECT_FALSE(s.failing_for(kT0 + 2s));
  EXPECT_EQ(s.update(false, kT0 + 4s), Say::warn);
  EXPECT_EQ(s.update(false, kT0 + 9min), Say::nothing);
  EXPECT_EQ(s.update(true, kT0 + 9min + 2s), Say::ok);
  EXPECT_EQ(s.update(true, kT0 + 30min), Say::nothing);  // no repeat while ok
  EXPECT_EQ(s.update(false, kT0 + 31min), Say::warn);    // a new stretch starts its own clock
  EXPECT_EQ(s.failing_for(kT0 + 32min), 1min);
  EXPECT_EQ(s.update(false, kT0 + 40min), Say::nothing);
  EXPECT_EQ(s.update(false, kT0 + 41min), Say::warn_again);
  // force (a new session) says the state again without waiting.
  EXPECT_EQ(s.update(false, kT0 + 42min, true), Say::warn);
  EXPECT_EQ(s.update(false, kT0 + 51min), Say::nothing);
  EXPECT_EQ(s.update(false, kT0 + 52min), Say::warn_again);
}

}  // namespace
}  // namespace nightsky
