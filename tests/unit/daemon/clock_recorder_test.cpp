// ClockRecorder (clock_recorder.hpp): which clock states nightskyd writes as `ev` records. Replay
// gates samples on the written states only, so a missed change would make live and replay
// disagree, and a re-recorded unchanged state would bloat the capture.
#include "nightsky/daemon/clock_recorder.hpp"

#include <gtest/gtest.h>

namespace nightsky {
namespace {

using namespace std::chrono_literals;

const MonoTime kT0 = MonoTime{} + 1000s;

ClockConfig config(double max_error_s = 1e-3, bool require_sync = true) {
  ClockConfig c;
  c.max_error_s = max_error_s;
  c.require_sync = require_sync;
  return c;
}

ClockState synced(double esterror_s = 2e-6, double maxerror_s = 1.5e-3) {
  ClockState s;
  s.synchronised = true;
  s.esterror_s = esterror_s;
  s.maxerror_s = maxerror_s;
  s.offset_s = -1.2e-7;
  s.frequency_ppm = -3.25;
  s.status_bits = 0x2001;
  s.state = 0;
  return s;
}

TEST(ClockRecorder, TheFirstStateIsRecorded) {
  ClockRecorder r(config());
  EXPECT_FALSE(r.last_written().has_value());
  const ClockState s = synced();
  EXPECT_TRUE(r.should_record(s, kT0));
  ASSERT_TRUE(r.last_written().has_value());
  EXPECT_EQ(*r.last_written(), s);
}

TEST(ClockRecorder, AnUnchangedStateIsNotRecordedAgain) {
  ClockRecorder r(config());
  const ClockState s = synced();
  ASSERT_TRUE(r.should_record(s, kT0));
  EXPECT_FALSE(r.should_record(s, kT0));
  EXPECT_FALSE(r.should_record(s, kT0 + 2s));
  EXPECT_FALSE(r.should_record(s, kT0 + 59s));
  // Fields that gate nothing (offset, frequency, status bits) do not make a record either.
  ClockState drift = s;
  drift.offset_s = 5e-6;
  drift.frequency_ppm = 12.0;
  drift.status_bits = 0x2003;
  EXPECT_FALSE(r.should_record(drift, kT0 + 30s));
  EXPECT_EQ(*r.last_written(), s);  // the last written state is still the first one
}

TEST(ClockRecorder, ASynchronisedFlipIsRecordedBothWays) {
  // require_sync = false: clock_ok does not change with `synchronised`, the flip alone counts.
  ClockRecorder r(config(1e-3, /*require_sync=*/false));
  ClockState s = synced();
  ASSERT_TRUE(r.should_record(s, kT0));
  s.synchronised = false;
  EXPECT_TRUE(r.should_record(s, kT0 + 2s));
  EXPECT_FALSE(r.last_written()->synchronised);
  EXPECT_FALSE(r.should_record(s, kT0 + 4s));
  s.synchronised = true;
  EXPECT_TRUE(r.should_record(s, kT0 + 6s));
  EXPECT_TRUE(r.last_written()->synchronised);
}

TEST(ClockRecorder, AClockOkFlipIsRecordedEvenForASmallErrorChange) {
  // max_error 1 ms: 0.95 ms -> 1.05 ms is a 10.5 % move (below the 20 % rule) but crosses the
  // gate, so samples change from accepted to rejected and the state must be written.
  const ClockConfig cfg = config(1e-3);
  ClockRecorder r(cfg);
  const ClockState ok = synced(0.95e-3);
  ClockState bad = synced(1.05e-3);
  ASSERT_TRUE(clock_ok(ok, cfg));
  ASSERT_FALSE(clock_ok(bad, cfg));
  ASSERT_TRUE(r.should_record(ok, kT0));
  EXPECT_TRUE(r.should_record(bad, kT0 + 2s));
  EXPECT_FALSE(r.should_record(bad, kT0 + 4s));
  EXPECT_TRUE(r.should_record(ok, kT0 + 6s));
  // The same 10.5 % move without crossing the gate is not recorded.
  ClockRecorder wide(config(1.0));
  ASSERT_TRUE(wide.should_record(ok, kT0));
  EXPECT_FALSE(wide.should_record(bad, kT0 + 2s));
}

// 0.625 -> 0.75 and 0.625 -> 0.5 are exactly 20 % (0.125 is exact in binary, and so is
// 0.2 * 0.625 once rounded). max_error_s is large so clock_ok never changes.
TEST(ClockRecorder, EsterrorMovingMoreThanTwentyPercentIsRecorded) {
  ClockRecorder r(config(100.0));
  ASSERT_TRUE(r.should_record(synced(0.625), kT0));
  EXPECT_FALSE(r.should_record(synced(0.75), kT0 + 1s));     // +20 %
  EXPECT_FALSE(r.should_record(synced(0.5), kT0 + 2s));      // -20 %
  EXPECT_FALSE(r.should_record(synced(0.7), kT0 + 3s));      // +12 %
  EXPECT_TRUE(r.should_record(synced(0.750001), kT0 + 4s));  // +20.0002 %
  EXPECT_DOUBLE_EQ(r.last_written()->esterror_s, 0.750001);
  ClockRecorder down(config(100.0));
  ASSERT_TRUE(down.should_record(synced(0.625), kT0));
  EXPECT_TRUE(down.should_record(synced(0.499999), kT0 + 1s));  // -20.0002 %
}

TEST(ClockRecorder, MaxerrorMovingMoreThanTwentyPercentIsRecorded) {
  ClockRecorder r(config(100.0));
  ASSERT_TRUE(r.should_record(synced(1e-6, 0.625), kT0));
  EXPECT_FALSE(r.should_record(synced(1e-6, 0.75), kT0 + 1s));
  EXPECT_FALSE(r.should_record(synced(1e-6, 0.5), kT0 + 2s));
  EXPECT_TRUE(r.should_record(synced(1e-6, 0.8), kT0 + 3s));  // +28 %
  EXPECT_DOUBLE_EQ(r.last_written()->maxerror_s, 0.8);
}

TEST(ClockRecorder, TheChangeIsMeasuredFromTheLastWrittenState) {
  // Two 15 % steps: neither alone is recorded against its predecessor, but the second is 32 %
  // from what was written, so it is recorded (small drifts cannot accumulate unseen).
  ClockRecorder r(config(100.0));
  ASSERT_TRUE(r.should_record(synced(1.0), kT0));
  EXPECT_FALSE(r.should_record(synced(1.15), kT0 + 1s));
  EXPECT_TRUE(r.should_record(synced(1.3225), kT0 + 2s));
}

TEST(ClockRecorder, AnyMoveAwayFromZeroIsRecorded) {
  ClockRecorder r(config(100.0));
  ASSERT_TRUE(r.should_record(synced(0.0, 0.0), kT0));
  EXPECT_FALSE(r.should_record(synced(0.0, 0.0), kT0 + 1s));
  EXPECT_TRUE(r.should_record(synced(1e-9, 0.0), kT0 + 2s));
  EXPECT_TRUE(r.should_record(synced(1e-9, 1e-9), kT0 + 3s));
}

TEST(ClockRecorder, AnUnchangedStateIsRecordedEverySixtySeconds) {
  ClockRecorder r(config());
  const ClockState s = synced();
  ASSERT_TRUE(r.should_record(s, kT0));
  EXPECT_FALSE(r.should_record(s, kT0 + 60s - 1ms));
  EXPECT_TRUE(r.should_record(s, kT0 + 60s));
  // The heartbeat counts from the latest record.
  EXPECT_FALSE(r.should_record(s, kT0 + 119s));
  EXPECT_TRUE(r.should_record(s, kT0 + 120s));
  // A change recorded in between restarts it.
  ClockState unsynced = s;
  unsynced.synchronised = false;
  ASSERT_TRUE(r.should_record(unsynced, kT0 + 150s));
  EXPECT_FALSE(r.should_record(unsynced, kT0 + 180s));
  EXPECT_FALSE(r.should_record(unsynced, kT0 + 209s));
  EXPECT_TRUE(r.should_record(unsynced, kT0 + 210s));
}

TEST(ClockRecorder, ResetMakesTheNextStateAFirstState) {
  ClockRecorder r(config());
  const ClockState s = synced();
  ASSERT_TRUE(r.should_record(s, kT0));
  ASSERT_FALSE(r.should_record(s, kT0 + 1s));
  r.reset();
  EXPECT_FALSE(r.last_written().has_value());
  EXPECT_TRUE(r.should_record(s, kT0 + 2s));  // a new capture needs its own first clock event
  // ... and the heartbeat restarts from there.
  EXPECT_FALSE(r.should_record(s, kT0 + 61s));
  EXPECT_TRUE(r.should_record(s, kT0 + 62s));
}

}  // namespace
}  // namespace nightsky
