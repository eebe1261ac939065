#include "nightsky/core/ring.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <deque>

namespace nightsky {
namespace {

TEST(Ring, BehavesLikeADequeAsAWindowSlidesGrowsAndShrinks) {
  // The estimator's window: pushes at the back, pops at the front, reads by index. Against a
  // std::deque through growth (while wrapped), a steady slide, and draining.
  Ring<std::int64_t> ring;
  std::deque<std::int64_t> ref;
  std::uint32_t x = 99;
  std::int64_t next = 0;
  const auto check = [&] {
    ASSERT_EQ(ring.size(), ref.size());
    ASSERT_EQ(ring.empty(), ref.empty());
    for (std::size_t i = 0; i < ref.size(); ++i) ASSERT_EQ(ring[i], ref[i]) << i;
    if (!ref.empty()) {
      ASSERT_EQ(ring.front(), ref.front());
      ASSERT_EQ(ring.back(), ref.back());
    }
  };
  for (int step = 0; step < 20000; ++step) {
    x = x * 1664525U + 1013904223U;
    // Phases: grow (push 2 per pop), slide (1 each), drain (pop mostly).
    const int phase = step / 5000;
    const unsigned r = (x >> 24) % 4;
    const bool push = phase == 0 ? r != 0 : phase == 1 || phase == 3 ? r % 2 == 0 : r == 0;
    if (push || ref.empty()) {
      ring.push_back(next);
      ref.push_back(next);
      ++next;
    } else {
      ring.pop_front();
      ref.pop_front();
    }
    if (step % 97 == 0) check();
  }
  check();
  // A copy is independent (the estimator's what-if summary copies it).
  Ring<std::int64_t> copy = ring;
  copy.push_back(-1);
  EXPECT_EQ(copy.size(), ring.size() + 1);
  EXPECT_EQ(copy.back(), -1);
}

}  // namespace
}  // namespace nightsky
