// ClockStepDetector with a clock the test moves (FakeTimeSource): steps of the wall clock against
// the monotonic clock are seen at the first read after them, with their size; time passing, a
// slew and a step within the threshold are not steps.
#include "nightsky/daemon/clock_step.hpp"

#include <gtest/gtest.h>

#include <ctime>

#include "support/fake_sources.hpp"

namespace nightsky {
namespace {

using test::FakeTimeSource;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

TEST(ClockStepDetector, TimePassingIsNoStep) {
  FakeTimeSource clk;
  ClockStepDetector d(0.5);
  EXPECT_FALSE(d.read(clk).step);  // the first read has nothing to compare with
  for (int i = 0; i < 1000; ++i) {
    clk.advance(250 * kMs);
    const auto r = d.read(clk);
    EXPECT_FALSE(r.step);
    EXPECT_EQ(r.t.ns, clk.realtime_ns());
  }
  clk.advance(3 * 3600 * kS);  // a long wait (a day without records) is no step either
  EXPECT_FALSE(d.read(clk).step);
  EXPECT_EQ(d.steps(), 0u);
}

TEST(ClockStepDetector, ASlewIsNoStep) {
  // chrony's largest default slew, 83.3 ms/s, over reads 2 s apart: 167 ms between reads.
  FakeTimeSource clk;
  ClockStepDetector d(0.5);
  (void)d.read(clk);
  for (int i = 0; i < 100; ++i) {
    clk.advance(2 * kS);
    clk.step(167 * kMs);
    EXPECT_FALSE(d.read(clk).step);
  }
}

TEST(ClockStepDetector, StepsForwardAndBackAreSeenWithTheirSize) {
  FakeTimeSource clk;
  ClockStepDetector d(0.5);
  (void)d.read(clk);
  clk.advance(kS);
  clk.step(3600 * kS);
  const std::int64_t before = clk.realtime_ns();
  clk.advance(3 * kMs);
  const auto r = d.read(clk);
  ASSERT_TRUE(r.step);
  EXPECT_DOUBLE_EQ(r.step->step_s, 3600.0);
  EXPECT_EQ(r.step->now.ns, before + 3 * kMs);
  EXPECT_EQ(r.step->expected.ns, before + 3 * kMs - 3600 * kS);
  clk.advance(kS);
  EXPECT_FALSE(d.read(clk).step);  // once
  clk.step(-600 * kS);
  const auto back = d.read(clk);
  ASSERT_TRUE(back.step);
  EXPECT_DOUBLE_EQ(back.step->step_s, -600.0);
  EXPECT_EQ(d.steps(), 2u);
  EXPECT_DOUBLE_EQ(d.largest_abs_step_s(), 3600.0);
  ASSERT_TRUE(d.last_step());
  EXPECT_DOUBLE_EQ(d.last_step()->step_s, -600.0);
}

TEST(ClockStepDetector, TheThresholdIsTheBoundary) {
  FakeTimeSource clk;
  ClockStepDetector d(0.5);
  (void)d.read(clk);
  clk.step(500 * kMs);
  EXPECT_FALSE(d.read(clk).step);  // exactly the threshold: not beyond it
  clk.step(500 * kMs + 1);
  EXPECT_TRUE(d.read(clk).step);
  ClockStepDetector fine(0.001);
  (void)fine.read(clk);
  clk.step(2 * kMs);
  EXPECT_TRUE(fine.read(clk).step);
}

TEST(KernelTimeSource, ReadsTheRealtimeAndBoottimeClocks) {
  KernelTimeSource k;
  timespec rt{};
  ::clock_gettime(CLOCK_REALTIME, &rt);
  const std::int64_t want = static_cast<std::int64_t>(rt.tv_sec) * kS + rt.tv_nsec;
  EXPECT_NEAR(static_cast<double>(k.realtime_ns() - want), 0.0, 5.0 * kS);
  timespec bt{};
  ::clock_gettime(CLOCK_BOOTTIME, &bt);
  const std::int64_t boot = static_cast<std::int64_t>(bt.tv_sec) * kS + bt.tv_nsec;
  EXPECT_NEAR(static_cast<double>(k.monotonic_ns() - boot), 0.0, 5.0 * kS);
  ClockStepDetector d(0.5);
  (void)d.read(k);
  EXPECT_FALSE(d.read(k).step);  // this machine's clock did not step between two reads
}

}  // namespace
}  // namespace nightsky
