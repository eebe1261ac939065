// Which samples the clock lets through ([clock] in nightsky.toml; method.md section 8). The
// daemon writes the clock-discipline state into the capture as `clock` events
// (capture/capture_event.hpp); the pipeline applies clock_ok() to the latest one, live and in
// replay alike, so both reject the same samples as `clock`.
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <string>

#include "nightsky/capture/capture_event.hpp"

namespace nightsky {

struct ClockConfig {
  double check_interval_s = 2.0;  ///< [clock.check_interval_s] adjtimex period (the daemon's)
  double max_error_s = 1e-3;      ///< [clock.max_error_s] reject samples above this esterror
  bool require_sync = true;       ///< [clock.require_sync] reject when unsynchronised
  std::string pps_device;         ///< [clock.pps_device] e.g. /dev/pps0, empty = off (the daemon's)
  /// [clock.step_threshold_s] a change of CLOCK_REALTIME against the monotonic clock larger than
  /// this between two reads is a clock step (the daemon's; daemon/clock_step.hpp)
  double step_threshold_s = 0.5;
};

/// May samples time-tagged under `s` be accepted? Two independent rules, each configurable:
/// synchronised (when clock.require_sync) and esterror_s <= clock.max_error_s. With
/// require_sync = false an unsynchronised clock still has to meet the error bound.
bool clock_ok(const ClockState& s, const ClockConfig& cfg);

}  // namespace nightsky
