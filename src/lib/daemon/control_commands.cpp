#include "nightsky/daemon/control_commands.hpp"

#include <chrono>
#include <utility>

#include <spdlog/spdlog.h>

#include "nightsky/control/control_protocol.hpp"

namespace nightsky {

bool ControlCommands::defer(const ControlRequest& request, const ControlClientInfo& /*client*/,
                            const DeferredReply& later) {
  switch (request.command) {
    case ControlCommand::status:
      target_.status([later](const DaemonStatus& s) { later.send(to_json(s)); });
      return true;
    case ControlCommand::watch:
      // The first line as the later ones (the daemon's housekeeping broadcasts them): a line
      // after new-session is the new session's.
      target_.watch_line([later](const DaemonWatch& w) { later.send(to_json(w)); });
      return true;
    case ControlCommand::stats:
      target_.stats_document([later](const std::shared_ptr<const StatsDocument>& doc) {
        if (!doc) {
          later.send(control_error("no stats document (no session)"));
        } else if (later.has_id()) {
          auto j = doc->json;
          j["class"] = "stats";
          later.send(std::move(j));
        } else {
          later.send_line(doc->stats_line);  // serialised once, on the builder's thread
        }
      });
      return true;
    case ControlCommand::sessions:
      // The finished sessions' rows come from the index (read off the loop); only the current
      // session's row is made from the live document.
      target_.stats_document([this, later](const std::shared_ptr<const StatsDocument>& doc) {
        if (!doc) {
          later.send(control_error("no stats document (no session)"));
          return;
        }
        auto line = std::make_shared<const std::string>(target_.sessions_reply(doc->json));
        if (later.has_id()) {
          later.send(nlohmann::json::parse(*line));
        } else {
          later.send_line(std::move(line));
        }
      });
      return true;
    default:
      return false;
  }
}

nlohmann::json ControlCommands::handle(const ControlRequest& request,
                                       const ControlClientInfo& client) {
  switch (request.command) {
    case ControlCommand::stats:
    case ControlCommand::status:
    case ControlCommand::sessions:
    case ControlCommand::watch:
      // Answered by defer(): the back is the stats builder's worker's, never read here.
      return control_error("internal error: " + std::string(to_string(request.command)) +
                           " is answered later");
    case ControlCommand::mark:
      return mark(request, client);
    case ControlCommand::new_session:
      return new_session(client);
  }
  return control_error("unknown command");
}

nlohmann::json ControlCommands::mark(const ControlRequest& request,
                                     const ControlClientInfo& client) {
  // Budgeted, rate-limited and bounded before anything is written (mark_limiter.hpp).
  auto m = desk_.admit(client.id, request.text, target_.marks_in_session(),
                       std::chrono::steady_clock::now());
  if (!m) return control_error(m.error().error);
  target_.write_mark(m.value().text);
  spdlog::info("mark from pid {}: {}", client.peer.pid, m.value().text);
  return {{"class", "ok"},
          {"command", "mark"},
          {"text", m.value().text},
          {"truncated", m.value().truncated},
          {"marks_total", target_.marks_in_session()}};
}

nlohmann::json ControlCommands::new_session(const ControlClientInfo& client) {
  const auto s = target_.begin_next_session();
  if (!s) return control_error("new session failed: " + s.error().message);
  spdlog::info("new session {} (requested by pid {}, uid {}); previous {}", s.value().session,
               client.peer.pid, client.peer.uid, s.value().previous);
  return {{"class", "ok"},
          {"command", "new-session"},
          {"session", s.value().session},
          {"previous", s.value().previous}};
}

}  // namespace nightsky
