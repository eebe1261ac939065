// When nightskyd tells the person on watch that something needs them, and when it says so
// again. Pure policy over a time the caller passes in (the daemon passes steady_clock::now();
// tests pass any time they like), so the timing can be tested without waiting for it.
//   * SilenceMonitor: the tracker gave no valid reply (a decoded reply frame: a solution, a NACK,
//     a PING answer) for acquisition.silence_warning_s while the port is open: one warning, and
//     one line when it answers again, with how long it was silent. A lost device is reported as
//     such instead (the port is closed; silence is not counted). A host stall is reported as
//     such too (issue 21): update() is called at least every second while the daemon runs, so a
//     gap of kStallGap or more between two calls means the daemon itself did not run (SIGSTOP,
//     a paused VM, a starved machine), not that the tracker fell silent; the gap is not counted
//     as silence.
//   * ClockWarningSchedule: the clock rule (pipeline/clock_rule.hpp) failing is warned about at
//     start and at each change, and repeated every 10 minutes while it lasts, so that a log read
//     at 3 a.m. still says why every sample is rejected.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <cstdint>
#include <optional>

namespace nightsky {

class SilenceMonitor {
 public:
  using Clock = std::chrono::steady_clock;

  struct Event {
    enum class Kind { silent, answering_again, host_stall } kind = Kind::silent;
    std::chrono::nanoseconds silent_for{0};  ///< since the last valid reply (or the port open);
                                             ///< host_stall: how long the daemon did not run
  };
  /// The gap between two update() calls nightskyd reports as a host stall (they are at most
  /// 1 s apart while it runs).
  static constexpr std::chrono::seconds kStallGap{5};

  /// `stall_gap`: the gap between update() calls taken for a host stall (the daemon passes
  /// kStallGap; the default never does, for callers that update sparsely).
  explicit SilenceMonitor(std::chrono::nanoseconds threshold,
                          std::chrono::nanoseconds stall_gap = std::chrono::nanoseconds::max())
      : threshold_(threshold), stall_gap_(stall_gap) {}

  /// The port opened at `now` with `valid_replies` counted so far: silence is counted from here.
  void start(std::uint64_t valid_replies, Clock::time_point now);
  /// The port closed: nothing is counted until start(). A silence warned about ends quietly
  /// (the device loss is logged instead).
  void stop();
  /// Called often (every reply, every second); returns what to log, if anything.
  std::optional<Event> update(std::uint64_t valid_replies, Clock::time_point now);

  bool running() const { return running_; }
  bool warned() const { return warned_; }  ///< the current silence was warned about
  /// Time since the last valid reply (or the port open) while running, else nullopt.
  std::optional<std::chrono::nanoseconds> silent_for(Clock::time_point now) const;
  std::uint64_t warnings() const { return warnings_; }        ///< silences warned about so far
  std::uint64_t host_stalls() const { return host_stalls_; }  ///< host stalls reported so far
  /// The longest host stall so far (0: none).
  std::chrono::nanoseconds longest_host_stall() const { return longest_stall_; }
  std::chrono::nanoseconds threshold() const { return threshold_; }

 private:
  std::chrono::nanoseconds threshold_;
  std::chrono::nanoseconds stall_gap_;
  bool running_ = false;
  bool warned_ = false;
  std::uint64_t replies_seen_ = 0;
  Clock::time_point last_reply_{};
  std::uint64_t warnings_ = 0;
  Clock::time_point last_update_{};
  std::uint64_t host_stalls_ = 0;
  std::chrono::nanoseconds longest_stall_{0};
};

class ClockWarningSchedule {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::chrono::minutes kRepeat{10};

  enum class Say {
    nothing,
    warn,        ///< the clock fails the rule (at start, or it just started failing)
    warn_again,  ///< it still does, kRepeat after the last warning
    ok,          ///< the clock meets the rule (at start, or it just started meeting it)
  };

  explicit ClockWarningSchedule(std::chrono::nanoseconds repeat = kRepeat) : repeat_(repeat) {}

  /// One clock reading judged `ok`, at `now`. `force`: say the state even if it did not change
  /// (start-up, a new session).
  Say update(bool ok, Clock::time_point now, bool force = false);
  /// How long the clock has failed the rule, when it does (since the first failing reading).
  std::optional<std::chrono::nanoseconds> failing_for(Clock::time_point now) const;

 private:
  std::chrono::nanoseconds repeat_;
  std::optional<bool> last_ok_;
  Clock::time_point failing_since_{};
  Clock::time_point last_warned_{};
};

}  // namespace nightsky
