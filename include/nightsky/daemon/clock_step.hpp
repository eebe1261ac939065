// Clock steps (docs/clock.md, "Clock steps"): every time tag nightskyd takes from CLOCK_REALTIME
// is read together with a monotonic clock that a step of the wall clock does not move
// (CLOCK_BOOTTIME: CLOCK_MONOTONIC that also counts a suspend, so a suspend is not a step). When
// realtime - boottime changes between two reads by more than clock.step_threshold_s, the wall
// clock was stepped (chrony's makestep, `date -s`, an NTP client without slewing): the daemon
// logs it, writes a `clock_step` event just before the record whose tag saw it
// (docs/capture-format-extensions.md), and the pipeline begins a new clock segment there, live
// and in replay alike. A slew (chrony changes the rate by at most 83 ms/s by default) moves the
// offset by far less than the threshold between two reads, which are at most about a clock check
// interval apart.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <optional>

#include "nightsky/core/time.hpp"

namespace nightsky {

/// Where the two clocks come from: the kernel, or a test's hand (tests/support/fake_sources.hpp).
class TimeSource {
 public:
  virtual ~TimeSource() = default;
  virtual std::int64_t realtime_ns() = 0;   ///< CLOCK_REALTIME, POSIX ns
  virtual std::int64_t monotonic_ns() = 0;  ///< a clock no wall-clock step moves
};

/// CLOCK_REALTIME and CLOCK_BOOTTIME.
class KernelTimeSource final : public TimeSource {
 public:
  std::int64_t realtime_ns() override;
  std::int64_t monotonic_ns() override;
};

/// A step of the wall clock, as seen between two reads.
struct ClockStep {
  double step_s = 0.0;  ///< realtime - monotonic after, minus before (positive: forward)
  UtcNs expected;       ///< what the wall clock would read now without the step
  UtcNs now;            ///< what it reads
};

class ClockStepDetector {
 public:
  /// `threshold_s`: clock.step_threshold_s (> 0).
  explicit ClockStepDetector(double threshold_s);

  struct Reading {
    UtcNs t;                        ///< the time tag (CLOCK_REALTIME)
    std::optional<ClockStep> step;  ///< a step since the previous read, beyond the threshold
  };
  /// Reads both clocks. The first read has no step (nothing to compare with).
  Reading read(TimeSource& src);

  std::uint64_t steps() const { return steps_; }
  const std::optional<ClockStep>& last_step() const { return last_; }
  double largest_abs_step_s() const { return largest_abs_s_; }
  double threshold_s() const { return static_cast<double>(threshold_ns_) * 1e-9; }

 private:
  std::int64_t threshold_ns_;
  std::optional<std::int64_t> offset_ns_;  ///< realtime - monotonic at the previous read
  std::uint64_t steps_ = 0;
  std::optional<ClockStep> last_;
  double largest_abs_s_ = 0.0;
};

}  // namespace nightsky
