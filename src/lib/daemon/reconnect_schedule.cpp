#include "nightsky/daemon/reconnect_schedule.hpp"

#include <algorithm>
#include <utility>

namespace nightsky {

std::chrono::milliseconds ReconnectSchedule::lost(std::string node_now) {
  backoff_ = kFirst;
  node_at_last_attempt_ = std::move(node_now);
  return backoff_;
}

std::chrono::milliseconds ReconnectSchedule::attempt_failed(std::string node_now) {
  node_at_last_attempt_ = std::move(node_now);
  backoff_ = std::min(backoff_ * 2, kMax);
  return backoff_;
}

void ReconnectSchedule::attempt_succeeded(std::string node_now) {
  node_at_last_attempt_ = std::move(node_now);
}

void ReconnectSchedule::opened() {
  backoff_ = kFirst;
}

ReconnectSchedule::PathCheck ReconnectSchedule::check_path(
    const std::optional<std::string>& open_node, const std::string& node_now) const {
  if (open_node) {
    if (node_now.empty()) return {PathCheck::Do::lose, "device path vanished"};
    if (node_now != *open_node) return {PathCheck::Do::lose, "device path now names " + node_now};
    return {};
  }
  // The device came back (or the path names a new node): try now, not after the back-off.
  if (!node_now.empty() && node_now != node_at_last_attempt_) return {PathCheck::Do::attempt, {}};
  return {};
}

void ReconnectSchedule::defer_loss(std::string why) {
  deferred_loss_ = std::move(why);
}

std::optional<std::string> ReconnectSchedule::take_deferred_loss() {
  return std::exchange(deferred_loss_, std::nullopt);
}

}  // namespace nightsky
