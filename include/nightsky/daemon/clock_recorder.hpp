// When nightskyd writes a clock `ev` record (docs/capture-format-extensions.md): at start, and
// whenever the state that gates samples changes (synchronised, clock_ok), or the error figures
// move by more than 20 % (esterror or maxerror), and at least every 60 s as a heartbeat. Between
// those, pipeline and replay keep using the latest written state, so gating agrees exactly.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <optional>

#include "nightsky/daemon/clock_monitor.hpp"
#include "nightsky/daemon/request_engine.hpp"
#include "nightsky/pipeline/clock_rule.hpp"

namespace nightsky {

inline constexpr double kClockEventRelativeChange = 0.2;
inline constexpr std::chrono::seconds kClockEventHeartbeat{60};

class ClockRecorder {
 public:
  explicit ClockRecorder(const ClockConfig& cfg) : cfg_(cfg) {}
  /// True if `s`, read at `now`, must be written; if so it becomes the last written state.
  bool should_record(const ClockState& s, MonoTime now);
  /// Forget the last written state (a new capture needs its own first clock event).
  void reset() { last_.reset(); }
  const std::optional<ClockState>& last_written() const { return last_; }

 private:
  ClockConfig cfg_;
  std::optional<ClockState> last_;
  MonoTime last_t_{};
};

}  // namespace nightsky
