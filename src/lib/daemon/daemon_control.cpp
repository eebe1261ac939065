// What nightskyd's control commands ask of the daemon (ControlTarget, control_commands.hpp):
// the status reply and the watch line composed from the parts' blocks, the stats document, the
// next session.
#include <unistd.h>

#include "nightsky/daemon/daemon.hpp"

#include "nightsky/core/units.hpp"

namespace nightsky {

DaemonWatch Daemon::watch_facts() const {
  DaemonWatch w;
  w.t = format_utc_iso(UtcNs{std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count()});
  w.acquiring = link_->is_open();
  w.slots_missed = engine_.counters().slots_missed;
  return w;
}

void Daemon::add_back_watch(DaemonWatch& w, const BackCounts& c) {
  // The estimator's global summary only (no rolling windows): cheap enough for 1 Hz.
  const EstimatorSummary s = c.summary.value_or(EstimatorSummary{});
  w.accepted = s.accepted;
  w.rejected = s.rejected.total();
  if (s.figures.cross_boresight)
    w.cross_boresight_rms_arcsec = s.figures.cross_boresight->rms_arcsec;
  if (s.figures.error[2]) w.z_std_arcsec = s.figures.error[2]->std_arcsec;
  w.verdict = c.verdict;
  // The estimator's own decision about the latest judged sample (never a second gate).
  if (const auto& d = c.last_decision) {
    w.last_sample = WatchLastSample{.t = format_utc_iso(d->t),
                                    .result = d->accepted ? "accepted" : "outlier",
                                    .error_arcsec = rad_to_arcsec(d->error_rad.norm())};
  }
}

DaemonStatus Daemon::status_document() const {
  DaemonStatus s;
  s.version = NIGHTSKY_VERSION;
  s.pid = static_cast<std::int64_t>(::getpid());
  s.uptime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  s.device = link_->status(ident_);
  add_link_status(s);
  s.acquisition =
      acquisition_status(engine_, silence_, cfg_.acquisition, std::chrono::steady_clock::now());
  s.signals.hangups = counters_.hangups;
  // The clock steps and the reading of this process; the session's segments are the back's
  // (add_back_status).
  s.clock = clock_.status();
  s.pps = clock_.pps_status();
  add_output_status(s);
  return s;
}

void Daemon::add_back_status(DaemonStatus& s, const BackCounts& c) {
  // Counts, not summary(): that computes every figure and window; status must stay cheap.
  s.samples = {.accepted = c.accepted, .current_segment_accepted = c.current_segment_accepted};
  s.clock.segments = c.clock_steps + 1;
  s.clock.headline_segment = c.headline_segment;
}

void Daemon::add_link_status(DaemonStatus& s) const {
  const auto& l = front_->link();
  s.link = {.requests = l.requests,
            .replies = l.replies,
            .bad_frames = l.bad_frames,
            .crc_errors = l.crc_errors,
            .frames_ok = l.frames_ok,
            .bytes_rx = l.bytes_rx,
            .bytes_tx = l.bytes_tx,
            .solutions = l.solutions,
            .nacks = l.nacks,
            .timeouts = l.timeouts,
            .crc_rejections = l.crc_rejections};
}

void Daemon::add_output_status(DaemonStatus& s) const {
  s.session = {.dir = session_.path,
               .resumed = session_.resumed,
               .stats_writes = publisher_.counts().stats_writes,
               .stats_write_errors = publisher_.counts().stats_write_errors,
               .new_nights = counters_.new_nights,
               .archives_done = counters_.archives_done,
               .archive_failures = counters_.archive_failures,
               .archives_pending = archives_->pending()};
  if (capture_) {
    const auto& c = capture_->status();
    s.capture = StatusCapture{.path = capture_->path(),
                              .ok = c.ok,
                              .backlog_bytes = c.backlog_bytes,
                              .last_errno = c.last_errno,
                              .records = c.records,
                              .bytes_written = c.bytes_written,
                              .write_errors = c.write_errors,
                              .dropped_records = c.dropped_records,
                              .syncs = publisher_.counts().capture_syncs,
                              .sync_errors = publisher_.counts().capture_sync_errors};
  }
  if (control_) {
    const auto& c = control_->counters();
    StatusSocket k{.path = control_->path(),
                   .clients = control_->client_count(),
                   .watchers = control_->watcher_count(),
                   .requests = c.requests,
                   .error_replies = c.error_replies,
                   .dropped_slow = c.dropped_slow,
                   .dropped_stalled = c.dropped_stalled,
                   .rejected_too_many = c.rejected_too_many,
                   .rejected_reserved = c.rejected_reserved,
                   .oversize_replies = c.oversize_replies,
                   .marks_refused_rate = mark_desk_.counts().refused_rate,
                   .marks_refused_budget = mark_desk_.counts().refused_budget,
                   .sessions_index = std::nullopt};
    if (sessions_index_) {
      const auto ic = sessions_index_->counters();
      k.sessions_index = StatusSessionsIndex{.scans = ic.scans, .stats_reads = ic.stats_reads};
    }
    s.socket = std::move(k);
  }
}

void Daemon::status(std::function<void(const DaemonStatus&)> done) {
  // The loop's part now; the back's counts of the same instant come in queue order.
  stats_builder_->query(
      false, [done = std::move(done), s = status_document()](const BackCounts& c) mutable {
        add_back_status(s, c);
        done(s);
      });
}

void Daemon::watch_line(std::function<void(const DaemonWatch&)> done) {
  // The loop's facts now, the back's counts of the same instant in queue order (so a line after
  // new-session is the new session's).
  stats_builder_->query(true,
                        [done = std::move(done), w = watch_facts()](const BackCounts& c) mutable {
                          add_back_watch(w, c);
                          done(w);
                        });
}

void Daemon::stats_document(StatsBuilder::Done done) {
  request_stats_document(false, std::move(done));
}

std::string Daemon::sessions_reply(const nlohmann::json& current) const {
  return SessionsIndex::reply_line(*sessions_index_->snapshot(), current);
}

Expected<NextSessionDirs, StartupError> Daemon::begin_next_session() {
  auto old = next_session(NextSession::command);
  if (!old) return Unexpected{old.error()};
  write_stats();
  return NextSessionDirs{session_.path, std::move(old.value())};
}

}  // namespace nightsky
