// When nightskyd tries to reopen a lost device (device_link.hpp): the decisions alone, with no I/O
// and no clock of their own. The DeviceLink opens the port, resolves the device path (the node it
// names now, empty when it does not exist) and runs the timer; it tells the schedule what happened
// and is told the delay to the next attempt, or to attempt now.
//
// After a loss the first attempt is 1 s later; each failed attempt doubles the delay, up to
// 30 s; a port opened and watched starts again from 1 s. The path is checked every second: an
// open port whose path vanished or names another node is lost, and while the port is closed an
// attempt is made at once when the path names a node other than at the latest attempt (the
// device came back, or another one is there), so acquisition resumes within about a second.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <optional>
#include <string>

namespace nightsky {

class ReconnectSchedule {
 public:
  static constexpr std::chrono::milliseconds kFirst{1000};
  static constexpr std::chrono::milliseconds kMax{30'000};

  /// What the once-a-second path check says to do.
  struct PathCheck {
    enum class Do { nothing, lose, attempt } what = Do::nothing;
    std::string why;  ///< lose: the reason logged and recorded
  };

  /// The port was lost; the path names `node_now`. The delay to the first attempt (kFirst).
  std::chrono::milliseconds lost(std::string node_now);
  /// An attempt failed; the path names `node_now` after it. The delay to the next attempt: the
  /// previous one doubled, at most kMax.
  std::chrono::milliseconds attempt_failed(std::string node_now);
  /// An attempt opened the port; the path names `node_now` after it.
  void attempt_succeeded(std::string node_now);
  /// The port is open and watched: the next loss starts from kFirst.
  void opened();
  /// The delay of now (a port opened but not watched is tried again after it).
  std::chrono::milliseconds backoff() const { return backoff_; }

  /// The path check: `open_node` is the node of the open port (nullopt: the port is closed),
  /// `node_now` what the path names now (empty: it does not exist).
  PathCheck check_path(const std::optional<std::string>& open_node,
                       const std::string& node_now) const;

  /// A loss seen where the port cannot be closed at once (a failed write, inside the request
  /// engine): kept, the latest reason winning, until taken.
  void defer_loss(std::string why);
  std::optional<std::string> take_deferred_loss();

 private:
  std::chrono::milliseconds backoff_ = kFirst;
  std::string node_at_last_attempt_;  ///< what the path named at the latest attempt (or loss)
  std::optional<std::string> deferred_loss_;
};

}  // namespace nightsky
