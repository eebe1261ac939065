// ClockWatch with fake sources: the tag and the step it sees (emitted before the tag is used),
// the clock state written when the recorder says so and again for a new capture, read errors
// counted, the state a new night starts with, and the PPS edge kept for status.
#include "nightsky/daemon/clock_watch.hpp"

#include <gtest/gtest.h>

#include <variant>
#include <vector>

#include "support/fake_sources.hpp"

namespace nightsky {
namespace {

using namespace std::chrono_literals;

ClockState synced_at(double esterror_s) {
  ClockState s;
  s.synchronised = true;
  s.esterror_s = esterror_s;
  s.maxerror_s = 2.0 * esterror_s;
  return s;
}

class ClockWatchTest : public ::testing::Test {
 protected:
  ClockWatchTest() { cfg_.step_threshold_s = 0.5; }
  ClockWatch watch() {
    return ClockWatch(cfg_, clock_, time_,
                      [this](const CaptureEvent& ev) { emitted_.push_back(ev); });
  }
  std::size_t count_clock_events() const {
    std::size_t n = 0;
    for (const auto& e : emitted_) n += std::holds_alternative<ClockEvent>(e) ? 1 : 0;
    return n;
  }

  ClockConfig cfg_;
  test::FakeClockSource clock_{synced_at(1e-5)};
  test::FakeTimeSource time_;
  std::vector<CaptureEvent> emitted_;
  ClockWatch::Clock::time_point t0_ = ClockWatch::Clock::now();
};

TEST_F(ClockWatchTest, ATagIsTheWallClockAndAStepIsEmittedBeforeIt) {
  auto w = watch();
  const std::int64_t t = time_.realtime_ns();
  EXPECT_EQ(w.tag_now().ns, t);
  time_.advance(1'000'000'000);
  time_.step(400'000'000);  // under the 0.5 s threshold: no step
  EXPECT_EQ(w.tag_now().ns, t + 1'400'000'000);
  EXPECT_TRUE(emitted_.empty());

  time_.advance(1'000'000'000);
  time_.step(-2'000'000'000);
  const UtcNs tag = w.tag_now();
  EXPECT_EQ(tag.ns, t + 400'000'000);
  ASSERT_EQ(emitted_.size(), 1u);
  const auto* step = std::get_if<ClockStepEvent>(&emitted_[0]);
  ASSERT_NE(step, nullptr);
  EXPECT_DOUBLE_EQ(step->step_s, -2.0);
  EXPECT_EQ(step->expected_ns, t + 2'400'000'000);
  EXPECT_EQ(w.steps().steps(), 1u);
}

TEST_F(ClockWatchTest, TheStateIsWrittenAtFirstOnAHeartbeatOnAChangeAndForANewCapture) {
  auto w = watch();
  w.check(true, t0_);
  EXPECT_EQ(count_clock_events(), 1u);
  w.check(false, t0_ + 2s);  // the same state, before the heartbeat
  EXPECT_EQ(count_clock_events(), 1u);
  w.check(false, t0_ + 61s);  // the heartbeat
  EXPECT_EQ(count_clock_events(), 2u);
  clock_.set(synced_at(5e-3));  // fails the 1 ms rule now: a change that gates samples
  w.check(false, t0_ + 62s);
  EXPECT_EQ(count_clock_events(), 3u);
  w.forget_written();  // a new capture: its first check writes the state again
  w.check(false, t0_ + 63s);
  EXPECT_EQ(count_clock_events(), 4u);
  w.check(true, t0_ + 64s);  // forced: written again
  EXPECT_EQ(count_clock_events(), 5u);
  EXPECT_EQ(w.counters().events_written, 5u);
  EXPECT_EQ(w.counters().read_errors, 0u);
  const auto* last = std::get_if<ClockEvent>(&emitted_.back());
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->clock, synced_at(5e-3));
}

TEST_F(ClockWatchTest, AFailedReadIsCountedAndTheLatestStateKept) {
  auto w = watch();
  w.check(true, t0_);
  clock_.fail(IoError{EPERM, "adjtimex: Operation not permitted"});
  w.check(false, t0_ + 2s);
  w.check(false, t0_ + 4s);
  EXPECT_EQ(w.counters().read_errors, 2u);
  EXPECT_EQ(w.counters().events_written, 1u);
  ASSERT_TRUE(w.latest());
  EXPECT_EQ(*w.latest(), synced_at(1e-5));
}

TEST_F(ClockWatchTest, ANewNightStartsWithTheStateLastWrittenNotTheLatestRead) {
  auto w = watch();
  EXPECT_FALSE(w.state_for_next_night());
  w.check(true, t0_);
  clock_.set(synced_at(1.1e-5));  // within 20 %: read, not written
  w.check(false, t0_ + 2s);
  EXPECT_EQ(count_clock_events(), 1u);
  ASSERT_TRUE(w.latest());
  EXPECT_EQ(*w.latest(), synced_at(1.1e-5));
  ASSERT_TRUE(w.state_for_next_night());
  EXPECT_EQ(*w.state_for_next_night(), synced_at(1e-5));
  w.forget_written();  // nothing written in this capture yet: the latest read
  EXPECT_EQ(*w.state_for_next_night(), synced_at(1.1e-5));
}

TEST_F(ClockWatchTest, ThePpsEdgeAndItsErrorAreKeptForStatus) {
  auto w = watch();
  w.check_pps();  // no PPS source: nothing
  EXPECT_FALSE(w.pps_open());
  auto pps = std::make_unique<test::FakePpsSource>();
  test::FakePpsSource& p = *pps;
  w.set_pps(std::move(pps));
  EXPECT_TRUE(w.pps_open());
  p.edge(UtcNs{1'797'620'400'000'120'000});
  w.check_pps();
  ASSERT_TRUE(w.pps_last());
  EXPECT_EQ(w.pps_last()->sequence, 1u);
  EXPECT_NEAR(w.pps_last()->offset_s, 120e-6, 1e-12);
  p.fail(IoError{EIO, "time_pps_fetch: Input/output error"});
  w.check_pps();
  EXPECT_NE(w.pps_error().find("Input/output error"), std::string::npos);
  EXPECT_EQ(w.pps_last()->sequence, 1u);  // the last edge is kept
}

TEST_F(ClockWatchTest, TheStatusBlockBeforeAnyReadHoldsNoReading) {
  cfg_.step_threshold_s = 0.25;
  auto w = watch();
  const StatusClock c = w.status();
  EXPECT_FALSE(c.synchronised);
  EXPECT_FALSE(c.ok);
  EXPECT_FALSE(c.state);
  EXPECT_FALSE(c.esterror_s);
  EXPECT_FALSE(c.maxerror_s);
  EXPECT_FALSE(c.offset_s);
  EXPECT_FALSE(c.frequency_ppm);
  EXPECT_FALSE(c.events_written);
  EXPECT_EQ(c.read_errors, 0u);
  EXPECT_EQ(c.steps, 0u);
  EXPECT_DOUBLE_EQ(c.step_threshold_s, 0.25);
  EXPECT_FALSE(c.last_step_s);
  EXPECT_FALSE(c.last_step_utc);
  EXPECT_EQ(c.segments, 0u);  // the back's
  EXPECT_EQ(c.headline_segment, 0u);
  EXPECT_FALSE(w.pps_status());  // no [clock] pps_device
}

TEST_F(ClockWatchTest, TheStatusBlockAfterASynchronisedReadAndAFailedOne) {
  cfg_.require_sync = true;
  cfg_.max_error_s = 1e-3;
  ClockState st = synced_at(2e-5);
  st.state = 3;  // TIME_OOP: a leap second in progress, still synchronised
  st.offset_s = 3e-6;
  st.frequency_ppm = -12.5;
  clock_.set(st);
  auto w = watch();
  w.check(true, t0_);
  StatusClock c = w.status();
  EXPECT_EQ(c.synchronised, true);
  EXPECT_EQ(c.ok, true);
  EXPECT_EQ(c.state, "TIME_OOP");
  EXPECT_EQ(c.esterror_s, 2e-5);
  EXPECT_EQ(c.maxerror_s, 4e-5);
  EXPECT_EQ(c.offset_s, 3e-6);
  EXPECT_EQ(c.frequency_ppm, -12.5);
  EXPECT_EQ(c.events_written, 1u);
  EXPECT_EQ(c.read_errors, 0u);

  clock_.set(synced_at(5e-3));  // fails the 1 ms rule
  w.check(false, t0_ + 2s);
  clock_.fail(IoError{EPERM, "adjtimex: Operation not permitted"});
  w.check(false, t0_ + 4s);
  c = w.status();
  EXPECT_EQ(c.ok, false);  // the latest reading, kept after the failed read
  EXPECT_EQ(c.esterror_s, 5e-3);
  EXPECT_EQ(c.events_written, 2u);
  EXPECT_EQ(c.read_errors, 1u);
}

TEST_F(ClockWatchTest, TheStatusBlockAfterAStep) {
  auto w = watch();
  (void)w.tag_now();  // the first tag: the offset a step is measured against
  time_.advance(1'000'000'000);
  time_.step(-2'000'000'000);
  const UtcNs tag = w.tag_now();
  const StatusClock c = w.status();
  EXPECT_EQ(c.steps, 1u);
  EXPECT_EQ(c.last_step_s, -2.0);
  EXPECT_EQ(c.last_step_utc, format_utc_iso(tag));
  EXPECT_FALSE(c.ok);  // a step is not a reading
}

TEST_F(ClockWatchTest, ThePpsStatusBlockWithAnEdgeAndWithAnOpenError) {
  cfg_.pps_device = "/dev/pps0";
  auto w = watch();
  auto pps = std::make_unique<test::FakePpsSource>();
  test::FakePpsSource& p = *pps;
  w.set_pps(std::move(pps));
  auto s = w.pps_status();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->device, "/dev/pps0");
  EXPECT_TRUE(s->open);
  EXPECT_EQ(s->error, "");
  EXPECT_FALSE(s->sequence);
  EXPECT_FALSE(s->offset_s);
  EXPECT_FALSE(s->assert_utc);
  const UtcNs edge{1'797'620'400'000'120'000};
  p.edge(edge);
  w.check_pps();
  s = w.pps_status();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->sequence, 1u);
  ASSERT_TRUE(s->offset_s);
  EXPECT_NEAR(*s->offset_s, 120e-6, 1e-12);
  EXPECT_EQ(s->assert_utc, format_utc_iso(edge));

  auto closed = watch();  // the device could not be opened
  closed.set_pps_error("/dev/pps0: No such file or directory");
  s = closed.pps_status();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->device, "/dev/pps0");
  EXPECT_FALSE(s->open);
  EXPECT_EQ(s->error, "/dev/pps0: No such file or directory");
  EXPECT_FALSE(s->sequence);
}

}  // namespace
}  // namespace nightsky
