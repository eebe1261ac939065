#include "nightsky/daemon/stats_publisher.hpp"

#include <cmath>

#include <spdlog/spdlog.h>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/daemon/sd_notify.hpp"
#include "nightsky/pipeline/prometheus_text.hpp"

namespace nightsky {

StatsPublisher::StatsPublisher(TimeSource& time, Settings settings)
    : time_(time), settings_(std::move(settings)) {}

void StatsPublisher::publish(FileJobs& files, const std::string& stats_path,
                             const StatsDocument& doc, Device device) {
  // Written (fsync, rename, fsync of the directory) by the background writer: a slow disk
  // must not hold up the loop. The outcome is collected in collect().
  files.write_file(stats_path, doc.file_text);
  // The textfile and STATUS render the typed document (stats/stats_snapshot.hpp); the textfile
  // is outside the state directory, so written by the safe-output rule (docs/monitoring.md).
  const StatsSnapshot snap = stats_from_json(doc.json);
  if (!settings_.prometheus_textfile.empty()) {
    files.write_output_file(settings_.prometheus_textfile,
                            format_prometheus_textfile(snap, UtcNs{time_.realtime_ns()}), 0644);
  }
  (void)systemd::status(status_text(snap, device));
}

std::string StatsPublisher::status_text(const StatsSnapshot& snap, Device device) {
  std::string sigma = "n/a";
  if (const auto& cb = snap.error_arcsec.cross_boresight.rms; cb && !std::isnan(*cb))
    sigma = fmt::format("{:.3f}\"", *cb);
  return fmt::format("{} samples accepted, cross-boresight sigma {}, verdict {}, {}",
                     snap.samples.accepted, sigma,
                     snap.verdict ? snap.verdict->result : std::string("none"),
                     device == Device::acquiring  ? "acquiring"
                     : device == Device::stopping ? "stopping"
                                                  : "device lost");
}

void StatsPublisher::Outcome::report(const FileJobs::Counters& c, std::string_view what,
                                     double retry_s) {
  if (c.failed > failures_seen && streak.failed()) {
    spdlog::warn("{}: {} (retried every {} s; not logged again until it succeeds)", what,
                 c.last_error, retry_s);
  }
  failures_seen = c.failed;
  if (c.last_ok && streak.succeeded()) {
    spdlog::info("{}: writing again ({} failures so far)", what, c.failed);
  }
}

void StatsPublisher::collect(const FileJobs::Snapshot& s) {
  counts_.stats_writes = s.writes.done;
  counts_.stats_write_errors = s.writes.failed;
  counts_.capture_syncs = s.syncs.done;
  counts_.capture_sync_errors = s.syncs.failed;
  stats_.report(s.writes, "stats.json", settings_.stats_interval_s);
  sync_.report(s.syncs, "capture fdatasync", settings_.fsync_interval_s);
  export_.report(s.outputs, "export.prometheus_textfile", settings_.stats_interval_s);
}

void StatsPublisher::capture_status(const std::string& path, const CaptureWriterStatus& st) {
  if (!st.ok) {
    if (capture_.failed()) {
      spdlog::error(
          "capture {}: writing fails ({}); records are kept in memory (backlog {} bytes) "
          "and written when possible; acquisition continues",
          path, errno_name(st.last_errno), st.backlog_bytes);
    }
  } else if (capture_.succeeded()) {
    spdlog::info("capture {}: writing again (dropped {} records)", path, st.dropped_records);
  }
}

}  // namespace nightsky
