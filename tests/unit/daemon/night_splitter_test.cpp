// NightSplitter: the new-night rule on chosen time tags (no clock is read).
#include "nightsky/daemon/night_splitter.hpp"

#include <gtest/gtest.h>

namespace nightsky {
namespace {

constexpr std::int64_t kT0 = 1'797'620'400LL * kNsPerSecond;  // 2026-12-18T19:00:00Z

UtcNs at(std::int64_t ns_after) {
  return UtcNs{kT0 + ns_after};
}

SessionConfig gap_s(double s) {
  SessionConfig c;
  c.new_night_after_gap_s = s;
  return c;
}

TEST(NightSplitter, DefaultIsThreeHours) {
  EXPECT_EQ(SessionConfig{}.new_night_after_gap_s, 10800.0);
  EXPECT_EQ(NightSplitter(SessionConfig{}).gap_ns(), 10800LL * kNsPerSecond);
}

TEST(NightSplitter, AGapEqualToTheThresholdStartsANewNightOneNanosecondLessDoesNot) {
  NightSplitter s(gap_s(10800.0));
  s.add(at(0));
  const std::int64_t gap = 10800LL * kNsPerSecond;
  EXPECT_FALSE(s.starts_new_night(at(gap - 1)));
  EXPECT_TRUE(s.starts_new_night(at(gap)));
  EXPECT_TRUE(s.starts_new_night(at(gap + 1)));
  // Asking does not record: the gap is still measured from the sample at 0.
  EXPECT_TRUE(s.starts_new_night(at(gap)));
  ASSERT_TRUE(s.last());
  EXPECT_EQ(s.last()->ns, kT0);
}

TEST(NightSplitter, TheGapRunsFromTheLatestSample) {
  NightSplitter s(gap_s(2.0));
  s.add(at(0));
  s.add(at(1'500'000'000));                             // 1.5 s
  EXPECT_FALSE(s.starts_new_night(at(3'000'000'000)));  // 1.5 s after the latest
  EXPECT_FALSE(s.starts_new_night(at(3'499'999'999)));
  EXPECT_TRUE(s.starts_new_night(at(3'500'000'000)));
}

TEST(NightSplitter, ZeroMeansNever) {
  NightSplitter s(gap_s(0.0));
  s.add(at(0));
  EXPECT_FALSE(s.starts_new_night(at(365LL * 86400 * kNsPerSecond)));
}

TEST(NightSplitter, ANightWithoutASampleIsNeverSplit) {
  NightSplitter s(gap_s(1.0));
  EXPECT_FALSE(s.starts_new_night(at(100LL * kNsPerSecond)));
  s.add(at(100LL * kNsPerSecond));
  EXPECT_TRUE(s.starts_new_night(at(101LL * kNsPerSecond)));
  s.reset();  // a new night with nothing yet
  EXPECT_FALSE(s.starts_new_night(at(1000LL * kNsPerSecond)));
  s.reset(at(0));  // a resumed night whose last sample was at 0
  EXPECT_TRUE(s.starts_new_night(at(1LL * kNsPerSecond)));
  EXPECT_FALSE(s.starts_new_night(at(999'999'999)));
}

TEST(NightSplitter, AClockStepBackIsNotANewNight) {
  NightSplitter s(gap_s(10.0));
  s.add(at(100LL * kNsPerSecond));
  EXPECT_FALSE(s.starts_new_night(at(0)));  // negative gap
  s.add(at(0));                             // the latest is now the earlier tag
  EXPECT_TRUE(s.starts_new_night(at(10LL * kNsPerSecond)));
}

}  // namespace
}  // namespace nightsky
