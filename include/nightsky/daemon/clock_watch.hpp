// The daemon's clocks in one part: the record time tags (CLOCK_REALTIME, with the clock-step
// detector against the monotonic clock: clock_step.hpp), the kernel's clock state (adjtimex:
// clock_monitor.hpp) read once a check interval, written as a clock `ev` record when
// ClockRecorder says so (clock_recorder.hpp) and logged on ClockWarningSchedule's schedule
// (operator_warnings.hpp), and the PPS monitor's latest edge (pps_monitor.hpp).
//
// It takes its sources through interfaces (the daemon hands it the kernel's; the unit tests
// fakes) and writes nothing itself: the `ev` records it asks for go through `emit`, which the
// daemon appends to the capture and feeds to the pipeline like any other record. A clock step
// seen by a tag is logged and emitted (a `clock_step` event) before the tag is returned, so the
// record that saw it is the first of the new segment.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/config/config.hpp"
#include "nightsky/daemon/clock_monitor.hpp"
#include "nightsky/daemon/clock_recorder.hpp"
#include "nightsky/daemon/clock_step.hpp"
#include "nightsky/daemon/failure_streak.hpp"
#include "nightsky/daemon/operator_warnings.hpp"
#include "nightsky/daemon/pps_monitor.hpp"
#include "nightsky/stats/daemon_status.hpp"

namespace nightsky {

class ClockWatch {
 public:
  using Clock = std::chrono::steady_clock;
  using Emit = std::function<void(const CaptureEvent&)>;
  struct Counters {
    std::uint64_t events_written = 0;  ///< clock `ev` records asked for
    std::uint64_t read_errors = 0;     ///< failed reads of the clock state
  };

  /// The sources must outlive the watch.
  ClockWatch(const ClockConfig& cfg, ClockSource& clock, TimeSource& time, Emit emit);

  /// The PPS monitor ([clock] pps_device), or why it is off (logged by the caller).
  void set_pps(std::unique_ptr<PpsSource> pps) { pps_ = std::move(pps); }
  void set_pps_error(std::string why) { pps_error_ = std::move(why); }

  /// A record's time tag, now. A step seen by this read is logged and emitted first.
  UtcNs tag_now();
  /// Once a check interval (and at start-up and for a new session, `force`: the state is
  /// written and said again): a tag (so a step is seen while nothing is recorded), the clock
  /// state read, written when the recorder says so, logged on the warning schedule. A failed
  /// read is counted and logged once until a read succeeds.
  void check(bool force, Clock::time_point now);
  /// The PPS source's latest edge (once a check interval); its error is kept for status.
  void check_pps();
  /// A new capture: its first check writes the state again.
  void forget_written() { recorder_.reset(); }

  /// The clock state a new night's capture starts with: the last one written (the one the held
  /// request's sample was gated by), else the latest read.
  std::optional<ClockState> state_for_next_night() const {
    return recorder_.last_written() ? recorder_.last_written() : latest_;
  }
  const std::optional<ClockState>& latest() const { return latest_; }  ///< latest read
  const ClockStepDetector& steps() const { return step_detector_; }
  const Counters& counters() const { return counters_; }
  bool pps_open() const { return pps_ != nullptr; }
  const std::string& pps_error() const { return pps_error_; }
  const std::optional<PpsSample>& pps_last() const { return pps_last_; }

  /// The status reply's `clock` block as this watch knows it: the latest reading (absent before
  /// one), the read errors and the steps of this process. The session's segments and headline
  /// segment are the back's: left 0 here.
  StatusClock status() const;
  /// The status reply's `pps` block; nullopt without [clock] pps_device.
  std::optional<StatusPps> pps_status() const;

 private:
  void on_step(const ClockStep& step);
  void log_state(const ClockState& st, bool force, Clock::time_point now);

  ClockConfig cfg_;
  ClockSource& clock_;
  TimeSource& time_;
  Emit emit_;
  ClockRecorder recorder_;
  ClockStepDetector step_detector_;
  ClockWarningSchedule warning_;
  std::optional<ClockState> latest_;
  FailureStreak read_errors_;  ///< a failed read is logged once until a read succeeds
  Counters counters_;
  std::unique_ptr<PpsSource> pps_;
  std::optional<PpsSample> pps_last_;
  std::string pps_error_;
};

}  // namespace nightsky
