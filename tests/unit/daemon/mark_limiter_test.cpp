// MarkLimiter with times the test chooses: a connection gets its burst then its rate, all of them
// together the overall burst and rate; a refused mark takes no token.
#include "nightsky/daemon/mark_limiter.hpp"

#include <gtest/gtest.h>

namespace nightsky {
namespace {

using namespace std::chrono_literals;
using V = MarkLimiter::Verdict;

TEST(MarkLimiter, BurstThenRatePerConnection) {
  const auto t0 = std::chrono::steady_clock::time_point{} + 1000s;
  MarkLimiter m(MarkLimits{}, t0);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(m.admit(1, t0), V::ok) << i;
  EXPECT_EQ(m.admit(1, t0), V::client_rate);
  EXPECT_EQ(m.admit(1, t0 + 999ms), V::client_rate);
  EXPECT_EQ(m.admit(1, t0 + 1000ms), V::ok);  // 1 per second
  EXPECT_EQ(m.admit(1, t0 + 1500ms), V::client_rate);
  // 100 s idle: the burst again, never more.
  int ok = 0;
  for (int i = 0; i < 50; ++i) ok += m.admit(1, t0 + 101s) == V::ok ? 1 : 0;
  EXPECT_EQ(ok, 10);
}

TEST(MarkLimiter, AllConnectionsTogetherHaveTheOverallLimit) {
  const auto t0 = std::chrono::steady_clock::time_point{} + 1000s;
  MarkLimiter m(MarkLimits{}, t0);
  int ok = 0, overall = 0;
  for (std::uint64_t c = 1; c <= 100; ++c) {
    const auto v = m.admit(c, t0);
    ok += v == V::ok ? 1 : 0;
    overall += v == V::overall_rate ? 1 : 0;
  }
  EXPECT_EQ(ok, 30);
  EXPECT_EQ(overall, 70);
  // Over 10 s, 100 connections get 5 per second between them.
  ok = 0;
  for (int ms = 100; ms <= 10000; ms += 100)
    for (std::uint64_t c = 101; c <= 200; ++c)
      ok += m.admit(c, t0 + std::chrono::milliseconds(ms)) == V::ok ? 1 : 0;
  EXPECT_EQ(ok, 50);
}

TEST(MarkLimiter, ARefusedMarkTakesNoToken) {
  const auto t0 = std::chrono::steady_clock::time_point{} + 1000s;
  MarkLimiter m(MarkLimits{2.0, 1.0, 3.0, 1.0, 10}, t0);
  EXPECT_EQ(m.admit(1, t0), V::ok);
  EXPECT_EQ(m.admit(1, t0), V::ok);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(m.admit(1, t0), V::client_rate);  // its own limit
  EXPECT_EQ(m.admit(2, t0), V::ok);  // the overall bucket lost nothing to the refusals
  EXPECT_EQ(m.admit(3, t0), V::overall_rate);
}

TEST(MarkLimiter, ForgetsIdleConnections) {
  const auto t0 = std::chrono::steady_clock::time_point{} + 1000s;
  MarkLimiter m(MarkLimits{10.0, 1.0, 1e6, 1e6, 10}, t0);
  for (std::uint64_t c = 0; c < 1000; ++c) (void)m.admit(c, t0 + std::chrono::seconds(c * 20));
  EXPECT_LT(m.tracked_clients(), 300u);
}

}  // namespace
}  // namespace nightsky
