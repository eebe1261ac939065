// nightskyd's answers on the control socket: the ControlHandler of Daemon.
#include <unistd.h>

#include <spdlog/spdlog.h>

#include "nightsky/daemon/daemon.hpp"

#include "nightsky/core/units.hpp"
#include "nightsky/daemon/sd_notify.hpp"
#include "nightsky/pipeline/mark_log.hpp"

namespace nightsky {

nlohmann::json Daemon::watch_line(const BackCounts& c) const {
  // The estimator's global summary only (no rolling windows): cheap enough for 1 Hz.
  const EstimatorSummary s = c.summary.value_or(EstimatorSummary{});
  nlohmann::json j;
  j["class"] = "watch";
  j["t"] = format_utc_iso(UtcNs{std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count()});
  j["accepted"] = s.accepted;
  j["rejected"] = s.rejected.total();
  j["cross_boresight_rms_arcsec"] = s.figures.cross_boresight
                                        ? nlohmann::json(s.figures.cross_boresight->rms_arcsec)
                                        : nlohmann::json(nullptr);
  j["z_std_arcsec"] =
      s.figures.error[2] ? nlohmann::json(s.figures.error[2]->std_arcsec) : nlohmann::json(nullptr);
  j["verdict"] = c.verdict;
  j["acquiring"] = port_.has_value();
  j["slots_missed"] = engine_.counters().slots_missed;
  // The estimator's own decision about the latest judged sample (never a second gate).
  if (const auto& d = c.last_decision) {
    j["last_sample"] = {{"t", format_utc_iso(d->t)},
                        {"result", d->accepted ? "accepted" : "outlier"},
                        {"error_arcsec", rad_to_arcsec(d->error_rad.norm())}};
  } else {
    j["last_sample"] = nullptr;
  }
  return j;
}

nlohmann::json Daemon::status_document() const {
  nlohmann::json j;
  j["class"] = "status";
  j["version"] = NIGHTSKY_VERSION;
  j["pid"] = static_cast<long long>(::getpid());
  j["uptime_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  add_device_status(j);
  add_acquisition_status(j);
  j["signals"] = {{"hangups", counters_.hangups}};
  add_clock_status(j);
  add_output_status(j);
  return j;
}

void Daemon::add_back_status(nlohmann::json& j, const BackCounts& c) {
  // Counts, not summary(): that computes every figure and window; status must stay cheap.
  j["samples"] = {{"accepted", c.accepted},
                  {"current_segment_accepted", c.current_segment_accepted}};
  j["clock"]["segments"] = c.clock_steps + 1;
  j["clock"]["headline_segment"] = c.headline_segment;
}

void Daemon::add_device_status(nlohmann::json& j) const {
  const auto& l = front_->link();
  j["device"] = {{"path", cfg_.acquisition.device},
                 {"open", port_.has_value()},
                 {"node", port_ ? port_node_ : std::string{}},
                 {"description", port_ ? describe(port_->info()) : std::string{}},
                 {"identification", ident_},
                 {"reconnects", counters_.reconnects},
                 {"losses", counters_.device_losses},
                 {"open_failures", counters_.open_failures}};
  j["link"] = {{"requests", l.requests},
               {"replies", l.replies},
               {"bad_frames", l.bad_frames},
               {"crc_errors", l.crc_errors},
               {"frames_ok", l.frames_ok},
               {"bytes_rx", l.bytes_rx},
               {"bytes_tx", l.bytes_tx},
               {"solutions", l.solutions},
               {"nacks", l.nacks},
               {"timeouts", l.timeouts},
               {"crc_rejections", l.crc_rejections}};
}

void Daemon::add_acquisition_status(nlohmann::json& j) const {
  using nlohmann::json;
  const auto& e = engine_.counters();
  j["acquisition"] = {
      {"phase", std::string(to_string(engine_.phase()))},
      {"poll_interval_s", cfg_.acquisition.poll_interval_s},
      {"polls_sent", e.polls_sent},
      {"slots_missed", e.slots_missed},
      {"requests_sent", e.requests_sent},
      {"timeouts_waited", e.timeouts},
      {"send_errors", e.send_errors},
      {"last_reply_latency_s",
       engine_.last_reply_latency()
           ? json(std::chrono::duration<double>(*engine_.last_reply_latency()).count())
           : json(nullptr)},
      {"last_reply_age_s", engine_.last_reply_at() ? json(std::chrono::duration<double>(
                                                              std::chrono::steady_clock::now() -
                                                              *engine_.last_reply_at())
                                                              .count())
                                                   : json(nullptr)}};
  {
    // Seconds since the last valid reply while the port is open (null while it is closed);
    // tracker_silent: that passed acquisition.silence_warning_s and was warned about.
    const auto silent = silence_.silent_for(std::chrono::steady_clock::now());
    j["acquisition"]["tracker_silent_s"] =
        silent ? json(std::chrono::duration<double>(*silent).count()) : json(nullptr);
    j["acquisition"]["tracker_silent"] = silence_.warned();
    j["acquisition"]["host_stalls"] = silence_.host_stalls();
    j["acquisition"]["longest_host_stall_s"] =
        std::chrono::duration<double>(silence_.longest_host_stall()).count();
    j["acquisition"]["silence_warnings"] = silence_.warnings();
    j["acquisition"]["silence_warning_s"] = cfg_.acquisition.silence_warning_s;
  }
}

void Daemon::add_clock_status(nlohmann::json& j) const {
  using nlohmann::json;
  const auto& n = clock_.counters();
  if (const auto& st = clock_.latest()) {
    j["clock"] = {{"synchronised", st->synchronised},
                  {"ok", clock_ok(*st, cfg_.clock)},
                  {"state", std::string(clock_state_name(st->state))},
                  {"esterror_s", st->esterror_s},
                  {"maxerror_s", st->maxerror_s},
                  {"offset_s", st->offset_s},
                  {"frequency_ppm", st->frequency_ppm},
                  {"events_written", n.events_written},
                  {"read_errors", n.read_errors}};
  } else {
    j["clock"] = {{"ok", nullptr}, {"read_errors", n.read_errors}};
  }
  {
    // Clock steps seen by this process (clock_step.hpp), and the segments of this session.
    const auto& last = clock_.steps().last_step();
    j["clock"]["steps"] = clock_.steps().steps();
    j["clock"]["step_threshold_s"] = cfg_.clock.step_threshold_s;
    j["clock"]["last_step_s"] = last ? json(last->step_s) : json(nullptr);
    j["clock"]["last_step_utc"] = last ? json(format_utc_iso(last->now)) : json(nullptr);
  }
  if (cfg_.clock.pps_device.empty()) {
    j["pps"] = nullptr;
  } else {
    const auto& p = clock_.pps_last();
    j["pps"] = {{"device", cfg_.clock.pps_device},
                {"open", clock_.pps_open()},
                {"error", clock_.pps_error()},
                {"sequence", p ? json(p->sequence) : json(nullptr)},
                {"offset_s", p ? json(p->offset_s) : json(nullptr)},
                {"assert_utc", p ? json(format_utc_iso(p->assert_time)) : json(nullptr)}};
  }
}

void Daemon::add_output_status(nlohmann::json& j) const {
  j["session"] = {{"dir", session_.path},
                  {"resumed", session_.resumed},
                  {"stats_writes", counters_.stats_writes},
                  {"stats_write_errors", counters_.stats_write_errors},
                  {"new_nights", counters_.new_nights},
                  {"archives_done", counters_.archives_done},
                  {"archive_failures", counters_.archive_failures},
                  {"archives_pending", archives_->pending()}};
  if (capture_) {
    const auto& c = capture_->status();
    j["capture"] = {{"path", capture_->path()},
                    {"ok", c.ok},
                    {"backlog_bytes", c.backlog_bytes},
                    {"last_errno", c.last_errno},
                    {"records", c.records},
                    {"bytes_written", c.bytes_written},
                    {"write_errors", c.write_errors},
                    {"dropped_records", c.dropped_records},
                    {"syncs", counters_.capture_syncs},
                    {"sync_errors", counters_.capture_sync_errors}};
  }
  if (control_) {
    const auto& c = control_->counters();
    j["socket"] = {{"path", control_->path()},
                   {"clients", control_->client_count()},
                   {"watchers", control_->watcher_count()},
                   {"requests", c.requests},
                   {"error_replies", c.error_replies},
                   {"dropped_slow", c.dropped_slow},
                   {"dropped_stalled", c.dropped_stalled},
                   {"rejected_too_many", c.rejected_too_many},
                   {"rejected_reserved", c.rejected_reserved},
                   {"oversize_replies", c.oversize_replies},
                   {"marks_refused_rate", counters_.marks_refused_rate},
                   {"marks_refused_budget", counters_.marks_refused_budget}};
    if (sessions_index_) {
      const auto ic = sessions_index_->counters();
      j["socket"]["sessions_index"] = {{"scans", ic.scans}, {"stats_reads", ic.stats_reads}};
    }
  }
}

bool Daemon::defer(const ControlRequest& request, const ControlClientInfo& /*client*/,
                   const DeferredReply& later) {
  // The stats document is built off the loop (stats_builder.hpp): these replies are sent when
  // it is ready; the control server keeps each client's replies in order meanwhile.
  switch (request.command) {
    case ControlCommand::status:
      // The loop's part now; the back's counts of the same instant come in queue order.
      stats_builder_->query(false, [later, j = status_document()](const BackCounts& c) mutable {
        add_back_status(j, c);
        later.send(std::move(j));
      });
      return true;
    case ControlCommand::stats:
      request_stats_document(false, [later](const std::shared_ptr<const StatsDocument>& doc) {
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
      // The finished sessions' rows come from the index (sessions_index.hpp: read off the loop);
      // only the current session's row is made here, from the live document.
      request_stats_document(false, [this, later](const std::shared_ptr<const StatsDocument>& doc) {
        if (!doc) {
          later.send(control_error("no stats document (no session)"));
          return;
        }
        auto line = std::make_shared<const std::string>(
            SessionsIndex::reply_line(*sessions_index_->snapshot(), doc->json));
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

nlohmann::json Daemon::handle(const ControlRequest& request, const ControlClientInfo& client) {
  switch (request.command) {
    case ControlCommand::stats:
    case ControlCommand::status:
    case ControlCommand::sessions:
      // Answered by defer(): the back is the stats builder's worker's, never read here.
      return control_error("internal error: " + std::string(to_string(request.command)) +
                           " is answered later");
    case ControlCommand::watch:
      // ControlServer answers `watch` at once (it then counts the client a watcher): the line
      // uses the back's counts of the latest query (housekeeping, once a second).
      return watch_line(watch_counts_);
    case ControlCommand::mark: {
      // Rate-limited and budgeted before anything is written (mark_limiter.hpp).
      const MarkLimits& lim = mark_limiter_.limits();
      if (marks_total_ >= lim.per_session) {
        ++counters_.marks_refused_budget;
        return control_error("mark refused: this session holds " + std::to_string(lim.per_session) +
                             " marks, daemon.max_marks_per_session (nightskyctl(1))");
      }
      switch (mark_limiter_.admit(client.id, std::chrono::steady_clock::now())) {
        case MarkLimiter::Verdict::ok:
          break;
        case MarkLimiter::Verdict::client_rate:
          ++counters_.marks_refused_rate;
          return control_error(
              fmt::format("mark refused: more than {:g} marks at once or {:g} per second from this "
                          "connection (daemon.mark_burst, daemon.mark_rate_hz; nightskyctl(1))",
                          lim.client_burst, lim.client_rate_hz));
        case MarkLimiter::Verdict::overall_rate:
          ++counters_.marks_refused_rate;
          return control_error(fmt::format(
              "mark refused: more than {:g} marks at once or {:g} per second from all clients "
              "(daemon.mark_total_burst, daemon.mark_total_rate_hz; nightskyctl(1))",
              lim.total_burst, lim.total_rate_hz));
      }
      // Bounded before it reaches the capture: what is kept is what a replay will read.
      bool cut = false;
      const std::string text = bounded_mark_text(request.text, &cut);
      emit_event(MarkEvent{text});
      spdlog::info("mark from pid {}: {}", client.peer.pid, text);
      return {{"class", "ok"},
              {"command", "mark"},
              {"text", text},
              {"truncated", cut},
              {"marks_total", marks_total_}};
    }
    case ControlCommand::new_session: {
      const auto old = next_session(NextSession::command);
      if (!old) return control_error("new session failed: " + old.error().message);
      write_stats();
      spdlog::info("new session {} (requested by pid {}, uid {}); previous {}", session_.path,
                   client.peer.pid, client.peer.uid, *old);
      return {{"class", "ok"},
              {"command", "new-session"},
              {"session", session_.path},
              {"previous", *old}};
    }
  }
  return control_error("unknown command");
}

}  // namespace nightsky
