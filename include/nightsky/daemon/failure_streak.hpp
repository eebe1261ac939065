// The "log it once" rule of a fault that repeats at every interval (style.md: repeated faults
// are logged rate-limited): the first failure of a streak is said, the rest are not, and the
// success that ends the streak may be said once. Used by the publisher's writes
// (stats_publisher.hpp) and the clock watch's reads (clock_watch.hpp).
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <utility>

namespace nightsky {

/// Logs the first failure of a streak and the recovery, not every failure.
class FailureStreak {
 public:
  /// A failure: true the first time since the latest success (log it), false after.
  bool failed() { return !std::exchange(failing_, true); }
  /// A success: true when it ends a streak of failures (log the recovery), false otherwise.
  bool succeeded() { return std::exchange(failing_, false); }
  bool failing() const { return failing_; }

 private:
  bool failing_ = false;
};

}  // namespace nightsky
