// The daemon's clock, PPS and time sources driven by hand, for the unit tests (the daemon itself
// reads the kernel's: KernelClockSource, KernelPpsSource, KernelTimeSource).
#pragma once

#include <cstdint>
#include <optional>
#include <utility>

#include "nightsky/daemon/clock_monitor.hpp"
#include "nightsky/daemon/clock_step.hpp"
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

/// Two clocks a test moves by hand: advance() moves both, step() the wall clock only.
class FakeTimeSource final : public TimeSource {
 public:
  explicit FakeTimeSource(std::int64_t realtime_ns = 1'797'620'400'000'000'000,
                          std::int64_t monotonic_ns = 1'000'000'000)
      : realtime_(realtime_ns), monotonic_(monotonic_ns) {}
  void advance(std::int64_t ns) {
    realtime_ += ns;
    monotonic_ += ns;
  }
  void step(std::int64_t ns) { realtime_ += ns; }
  std::int64_t realtime_ns() override { return realtime_; }
  std::int64_t monotonic_ns() override { return monotonic_; }

 private:
  std::int64_t realtime_;
  std::int64_t monotonic_;
};

}  // namespace nightsky::test
