// nightskyd's answers on the control socket (nightskyctl(1)): the ControlHandler the control
// server calls. It decides what each command replies; what the replies are made of it asks of
// a ControlTarget (the daemon in nightskyd; a test double in the unit tests), so that it holds
// no part of the daemon's state but the mark desk's.
//
// status, stats, watch, sessions: answered later (ControlHandler::defer), when the back's
// counts or the stats document of now are ready (stats_builder.hpp); the control server keeps
// each client's replies in order meanwhile. mark and new-session: answered at once.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/core/result.hpp"
#include "nightsky/daemon/control_server.hpp"
#include "nightsky/daemon/mark_limiter.hpp"
#include "nightsky/daemon/startup.hpp"
#include "nightsky/daemon/stats_builder.hpp"
#include "nightsky/stats/daemon_status.hpp"

namespace nightsky {

/// A `new-session` command's outcome: the session begun and the one before it (directories).
struct NextSessionDirs {
  std::string session;
  std::string previous;
};

/// What the control commands ask of the running daemon. Every call is made in the loop's thread;
/// a `done` may run later (in queue order after every earlier request), and not at all when the
/// daemon stops first.
class ControlTarget {
 public:
  virtual ~ControlTarget() = default;
  /// The status reply of now: the loop's part at the call, the back's counts of the same instant.
  virtual void status(std::function<void(const DaemonStatus&)> done) = 0;
  /// A `watch` line of now, made as status is.
  virtual void watch_line(std::function<void(const DaemonWatch&)> done) = 0;
  /// The stats document of now; null when there is none (no session).
  virtual void stats_document(StatsBuilder::Done done) = 0;
  /// The `sessions` reply (compact JSON, one line): the finished sessions' rows and the current
  /// session's, from its live document `current`.
  virtual std::string sessions_reply(const nlohmann::json& current) const = 0;
  /// Marks in this session's records so far (resumed ones included).
  virtual std::uint64_t marks_in_session() const = 0;
  /// An admitted mark, written to the capture (a `mark` ev record).
  virtual void write_mark(const std::string& text) = 0;
  /// The `new-session` command: the next session started (next_session's one place) and its
  /// stats.json written; an error stops the daemon with its exit status (logged).
  virtual Expected<NextSessionDirs, StartupError> begin_next_session() = 0;
};

class ControlCommands final : public ControlHandler {
 public:
  /// `desk`: the mark command's admission (its refusal counts are read by status).
  ControlCommands(ControlTarget& target, MarkDesk& desk) : target_(target), desk_(desk) {}

  nlohmann::json handle(const ControlRequest& request, const ControlClientInfo& client) override;
  bool defer(const ControlRequest& request, const ControlClientInfo& client,
             const DeferredReply& later) override;

 private:
  nlohmann::json mark(const ControlRequest& request, const ControlClientInfo& client);
  nlohmann::json new_session(const ControlClientInfo& client);

  ControlTarget& target_;
  MarkDesk& desk_;
};

}  // namespace nightsky
