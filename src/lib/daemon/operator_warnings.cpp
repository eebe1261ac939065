#include "nightsky/daemon/operator_warnings.hpp"

#include <algorithm>

namespace nightsky {

void SilenceMonitor::start(std::uint64_t valid_replies, Clock::time_point now) {
  running_ = true;
  warned_ = false;
  replies_seen_ = valid_replies;
  last_reply_ = now;
  last_update_ = now;
}

void SilenceMonitor::stop() {
  running_ = false;
  warned_ = false;
}

std::optional<SilenceMonitor::Event> SilenceMonitor::update(std::uint64_t valid_replies,
                                                            Clock::time_point now) {
  if (!running_) return std::nullopt;
  const auto since_update = now - last_update_;
  last_update_ = now;
  if (since_update >= stall_gap_) {
    // The daemon did not run: the tracker had no request to answer. That time is not silence.
    last_reply_ += since_update;
    ++host_stalls_;
    longest_stall_ = std::max(longest_stall_, std::chrono::nanoseconds(since_update));
    return Event{Event::Kind::host_stall, since_update};
  }
  if (valid_replies != replies_seen_) {
    replies_seen_ = valid_replies;
    const auto silent = now - last_reply_;
    last_reply_ = now;
    if (warned_) {
      warned_ = false;
      return Event{Event::Kind::answering_again, silent};
    }
    return std::nullopt;
  }
  const auto silent = now - last_reply_;
  if (!warned_ && silent >= threshold_) {
    warned_ = true;
    ++warnings_;
    return Event{Event::Kind::silent, silent};
  }
  return std::nullopt;
}

std::optional<std::chrono::nanoseconds> SilenceMonitor::silent_for(Clock::time_point now) const {
  if (!running_) return std::nullopt;
  return now - last_reply_;
}

ClockWarningSchedule::Say ClockWarningSchedule::update(bool ok, Clock::time_point now, bool force) {
  const bool changed = !last_ok_ || *last_ok_ != ok;
  if (!ok && changed) failing_since_ = now;
  last_ok_ = ok;
  if (ok) return changed || force ? Say::ok : Say::nothing;
  if (changed || force) {
    last_warned_ = now;
    return Say::warn;
  }
  if (now - last_warned_ >= repeat_) {
    last_warned_ = now;
    return Say::warn_again;
  }
  return Say::nothing;
}

std::optional<std::chrono::nanoseconds> ClockWarningSchedule::failing_for(
    Clock::time_point now) const {
  if (!last_ok_ || *last_ok_) return std::nullopt;
  return now - failing_since_;
}

}  // namespace nightsky
