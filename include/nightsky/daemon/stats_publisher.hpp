// nightskyd's publisher: what the daemon makes of each stats document (stats.json, the
// [export] prometheus_textfile, systemd's STATUS line) and what it reports of how its writes
// went (the background writer's outcome counts for stats.json, the export and the capture's
// periodic fdatasync; the capture writer's status after an append).
//
// Each of these fails at every interval on a full disk: the first failure of a streak is logged
// once, with why, and the recovery once, with the failures so far; nothing in between (style.md:
// repeated faults are logged rate-limited). The publisher does no I/O of its own: the files go
// through FileJobs (the BackgroundWriter, off the loop), whose outcome counts it is handed; the
// time of the textfile is read from a TimeSource. It exists before the writer does (a session's
// first records are written before the writer starts), so the writer is a parameter.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

#include "nightsky/capture/capture_writer.hpp"
#include "nightsky/daemon/background_writer.hpp"
#include "nightsky/daemon/clock_step.hpp"
#include "nightsky/daemon/failure_streak.hpp"
#include "nightsky/daemon/stats_builder.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

class StatsPublisher {
 public:
  struct Settings {
    std::string prometheus_textfile;  ///< [export] prometheus_textfile; empty: none written
    double stats_interval_s = 0;      ///< how often stats.json and the export are retried
    double fsync_interval_s = 0;      ///< how often the capture's fdatasync is retried
  };
  /// The background writer's totals as of the latest collect() (status reads them here).
  struct Counts {
    std::uint64_t stats_writes = 0;
    std::uint64_t stats_write_errors = 0;
    std::uint64_t capture_syncs = 0;
    std::uint64_t capture_sync_errors = 0;
  };
  /// What the STATUS line says of the device.
  enum class Device { acquiring, stopping, lost };

  StatsPublisher(TimeSource& time, Settings settings);

  /// stats.json at `stats_path` (written atomically by `files`), the Prometheus textfile (mode
  /// 0644: node-exporter runs as another user, and the unit's UMask=0027 would hide it) and
  /// systemd's STATUS line, all from `doc`. A document stats_from_json refuses throws
  /// StatsDocumentError, after stats.json was queued.
  void publish(FileJobs& files, const std::string& stats_path, const StatsDocument& doc,
               Device device);
  /// The writer's outcomes (cumulative, BackgroundWriter::snapshot): counts() and the logs of
  /// failures and recoveries.
  void collect(const FileJobs::Snapshot& s);
  /// After an append to the capture at `path`: its failure logged once (records are kept in
  /// memory), its recovery once.
  void capture_status(const std::string& path, const CaptureWriterStatus& st);
  const Counts& counts() const { return counts_; }

  /// The STATUS text of a document.
  static std::string status_text(const StatsSnapshot& snap, Device device);

 private:
  /// One kind of background job's outcomes: a new failure logged if none is, the recovery.
  struct Outcome {
    std::uint64_t failures_seen = 0;
    FailureStreak streak;
    void report(const FileJobs::Counters& c, std::string_view what, double retry_s);
  };

  TimeSource& time_;
  Settings settings_;
  Counts counts_;
  Outcome stats_, sync_, export_;
  FailureStreak capture_;
};

}  // namespace nightsky
