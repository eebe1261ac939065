#include "nightsky/daemon/pps_monitor.hpp"

#include <cerrno>

#include <gtest/gtest.h>

#include "support/fake_sources.hpp"

namespace nightsky {
namespace {

using test::FakePpsSource;

constexpr std::int64_t kSecond = 1'797'620'400;  // 2026-12-18T19:00:00Z

UtcNs at(std::int64_t s, std::int64_t ns) {
  return UtcNs{s * kNsPerSecond + ns};
}

TEST(PpsOffset, FractionOfTheSecondMapsToPlusMinusHalfASecond) {
  EXPECT_EQ(pps_offset_s(at(kSecond, 0)), 0.0);
  EXPECT_DOUBLE_EQ(pps_offset_s(at(kSecond, 3)), 3e-9);             // clock 3 ns ahead
  EXPECT_DOUBLE_EQ(pps_offset_s(at(kSecond, 999'999'998)), -2e-9);  // 2 ns behind
  EXPECT_DOUBLE_EQ(pps_offset_s(at(kSecond, 499'999'999)), 0.499999999);
  EXPECT_DOUBLE_EQ(pps_offset_s(at(kSecond, 500'000'000)), -0.5);  // half-open interval
  EXPECT_DOUBLE_EQ(pps_offset_s(at(kSecond, 250'000)), 250e-6);
  // Before 1970 the C++ remainder is negative; the mapping must not care.
  EXPECT_DOUBLE_EQ(pps_offset_s(UtcNs{-1}), -1e-9);
  EXPECT_DOUBLE_EQ(pps_offset_s(UtcNs{-kNsPerSecond + 7}), 7e-9);
}

TEST(FakePpsSource, ReportsEdgesWithIncreasingSequence) {
  FakePpsSource fake;
  PpsSource& src = fake;
  auto none = src.latest();
  ASSERT_TRUE(none);
  EXPECT_FALSE(none->has_value());

  fake.edge(at(kSecond, 1'200));
  auto a = src.latest();
  ASSERT_TRUE(a && a->has_value());
  EXPECT_EQ((*a)->sequence, 1u);
  EXPECT_DOUBLE_EQ((*a)->offset_s, 1.2e-6);

  // No new edge: same sequence, so the caller knows the pulse stopped.
  auto again = src.latest();
  ASSERT_TRUE(again && again->has_value());
  EXPECT_EQ((*again)->sequence, 1u);

  fake.edge(at(kSecond + 1, 999'999'000));
  auto b = src.latest();
  ASSERT_TRUE(b && b->has_value());
  EXPECT_EQ((*b)->sequence, 2u);
  EXPECT_DOUBLE_EQ((*b)->offset_s, -1e-6);

  fake.fail(IoError{ENODEV, "time_pps_fetch on /dev/pps0: No such device (ENODEV)"});
  EXPECT_FALSE(src.latest());
}

TEST(KernelPpsSource, MissingOrWrongDeviceIsAClearError) {
  auto missing = KernelPpsSource::open("/dev/pps-nightsky-test-missing");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().errno_value, ENOENT);
  EXPECT_NE(missing.error().message.find("/dev/pps-nightsky-test-missing"), std::string::npos);

  auto not_pps = KernelPpsSource::open("/dev/null");
  ASSERT_FALSE(not_pps);
  EXPECT_NE(not_pps.error().message.find("not a PPS device"), std::string::npos)
      << not_pps.error().message;
}

}  // namespace
}  // namespace nightsky
