// The daemon's clock and PPS sources driven by hand, for the unit tests (the daemon itself reads
// the kernel's: KernelClockSource, KernelPpsSource).
#pragma once

#include <cstdint>
#include <optional>
#include <utility>

#include "nightsky/daemon/clock_monitor.hpp"
#include "nightsky/daemon/pps_monitor.hpp"

namespace nightsky::test {

/// A clock source a test sets by hand.
class FakeClockSource final : public ClockSource {
 public:
  explicit FakeClockSource(ClockState s = {}) : next_(std::move(s)) {}
  void set(ClockState s) { next_ = std::move(s); }
  void fail(IoError f) { next_ = Unexpected{std::move(f)}; }
  int reads() const { return reads_; }
  IoResult<ClockState> read() override {
    ++reads_;
    return next_;
  }

 private:
  IoResult<ClockState> next_;
  int reads_ = 0;
};

/// A PPS source a test drives by hand.
class FakePpsSource final : public PpsSource {
 public:
  /// Simulates one edge seen at `assert_time`; the sequence number increments.
  void edge(UtcNs assert_time) {
    PpsSample s;
    s.sequence = ++sequence_;
    s.assert_time = assert_time;
    s.offset_s = pps_offset_s(assert_time);
    next_ = std::optional<PpsSample>{s};
  }
  void fail(IoError f) { next_ = Unexpected{std::move(f)}; }
  IoResult<std::optional<PpsSample>> latest() override { return next_; }

 private:
  std::uint64_t sequence_ = 0;
  IoResult<std::optional<PpsSample>> next_{std::optional<PpsSample>{}};
};

}  // namespace nightsky::test
