// When one night ends and the next begins ([session] new_night_after_gap_s), decided from the
// time tags of the samples that reach the estimator, and nothing else: no clock is read here
// (the daemon passes the time tags; tests pass chosen ones).
//
// A sample counts when it passes every check before the estimator (a complete reply, a valid
// return code and quaternion, the clock rule: pipeline/sample_screen.hpp), whatever the
// estimator's outlier gate then says: after a day the mount may have settled by more than the
// gate, and judging the first sample of the next night against the previous night's frame would
// reject that whole night as outliers. In daylight the tracker has no valid solution, so the day
// is a gap in these samples.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <optional>

#include "nightsky/core/time.hpp"
#include "nightsky/daemon/daemon_config.hpp"

namespace nightsky {

class NightSplitter {
 public:
  explicit NightSplitter(const SessionConfig& cfg);

  /// Whether a sample tagged `t` starts a new night: the night has a previous sample and
  /// t - previous >= new_night_after_gap_s (> 0). Does not record the sample.
  bool starts_new_night(UtcNs t) const;
  /// The sample tagged `t` belongs to the current night (after starts_new_night was asked; a
  /// time tag before the latest one, a clock step, is kept as the latest too: the gap is measured
  /// from the most recent sample the night received).
  void add(UtcNs t);
  /// A new night begins; `last` seeds it (a resumed session: its last sample), or nothing.
  void reset(std::optional<UtcNs> last = std::nullopt);

  std::optional<UtcNs> last() const { return last_; }
  /// The gap in ns; 0 = never.
  std::int64_t gap_ns() const { return gap_ns_; }

 private:
  std::int64_t gap_ns_ = 0;
  std::optional<UtcNs> last_;
};

}  // namespace nightsky
