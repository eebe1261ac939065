// nightskyd's `status` reply (docs/control-protocol.md) as C++ values: every key it holds, named
// as the key, with one serialisation each way. The daemon fills a DaemonStatus and sends
// to_json(); nightskyctl reads the reply with status_from_json(), so a renamed key is a compile
// error in the renderer, not a "-" in its output.
//
// Conventions (as stats_snapshot.hpp): std::optional<T> is a value the reply may hold as `null`
// or, for a block, may not hold at all (e.g. `capture` before a session has one). Counters are
// unsigned integers; durations and times in seconds are doubles, written as doubles even when
// whole (1.0), so a reply read and written again is the same text.
#pragma once

#include "nightsky/stats/layer.hpp"

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace nightsky {

/// A reply that is not a status reply: key names the dotted path, what() what was expected.
class DaemonStatusError : public std::runtime_error {
 public:
  DaemonStatusError(std::string key, const std::string& what)
      : std::runtime_error(what), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/// `device`: the tracker's serial port (node and description empty while it is closed).
struct StatusDevice {
  std::string path, node, description, identification;
  bool open = false;
  std::uint64_t reconnects = 0, losses = 0, open_failures = 0;
  bool operator==(const StatusDevice&) const = default;
};

/// `link`: the front's link counters (protocol/link_tracker.hpp).
struct StatusLink {
  std::uint64_t requests = 0, replies = 0, bad_frames = 0, crc_errors = 0, frames_ok = 0,
                bytes_rx = 0, bytes_tx = 0, solutions = 0, nacks = 0, timeouts = 0,
                crc_rejections = 0;
  bool operator==(const StatusLink&) const = default;
};

/// `acquisition`: the request engine and the tracker-silence warning (operator_warnings.hpp).
struct StatusAcquisition {
  std::string phase;
  double poll_interval_s = 0.0;
  std::uint64_t polls_sent = 0, slots_missed = 0, requests_sent = 0, timeouts_waited = 0,
                send_errors = 0;
  std::optional<double> last_reply_latency_s, last_reply_age_s;
  std::optional<double> tracker_silent_s;  ///< null while the port is closed
  bool tracker_silent = false;
  std::uint64_t host_stalls = 0;
  double longest_host_stall_s = 0.0;
  std::uint64_t silence_warnings = 0;
  double silence_warning_s = 0.0;
  bool operator==(const StatusAcquisition&) const = default;
};

/// `signals`.
struct StatusSignals {
  std::uint64_t hangups = 0;
  bool operator==(const StatusSignals&) const = default;
};

/// `samples`: the back's counts (the headline segment's accepted, the current segment's).
struct StatusSamples {
  std::uint64_t accepted = 0, current_segment_accepted = 0;
  bool operator==(const StatusSamples&) const = default;
};

/// `clock`. The reading's keys (synchronised .. events_written) are there once the kernel clock
/// was read; before that `ok` is null and only read_errors, the steps and segments are.
struct StatusClock {
  std::optional<bool> synchronised;
  std::optional<bool> ok;
  std::optional<std::string> state;
  std::optional<double> esterror_s, maxerror_s, offset_s, frequency_ppm;
  std::optional<std::uint64_t> events_written;
  std::uint64_t read_errors = 0;
  std::uint64_t steps = 0;  ///< clock steps seen by this process (clock_step.hpp)
  double step_threshold_s = 0.0;
  std::optional<double> last_step_s;
  std::optional<std::string> last_step_utc;
  std::uint64_t segments = 0;  ///< clock segments of this session (the back's)
  std::uint64_t headline_segment = 0;
  bool operator==(const StatusClock&) const = default;
};

/// `pps` (null without clock.pps_device).
struct StatusPps {
  std::string device;
  bool open = false;
  std::string error;
  std::optional<std::uint64_t> sequence;
  std::optional<double> offset_s;
  std::optional<std::string> assert_utc;
  bool operator==(const StatusPps&) const = default;
};

/// `session`.
struct StatusSession {
  std::string dir;
  bool resumed = false;
  std::uint64_t stats_writes = 0, stats_write_errors = 0, new_nights = 0, archives_done = 0,
                archive_failures = 0, archives_pending = 0;
  bool operator==(const StatusSession&) const = default;
};

/// `capture` (absent without a capture).
struct StatusCapture {
  std::string path;
  bool ok = false;
  std::uint64_t backlog_bytes = 0;
  std::int64_t last_errno = 0;
  std::uint64_t records = 0, bytes_written = 0, write_errors = 0, dropped_records = 0, syncs = 0,
                sync_errors = 0;
  bool operator==(const StatusCapture&) const = default;
};

/// `socket.sessions_index`.
struct StatusSessionsIndex {
  std::uint64_t scans = 0, stats_reads = 0;
  bool operator==(const StatusSessionsIndex&) const = default;
};

/// `socket` (absent without a control socket).
struct StatusSocket {
  std::string path;
  std::uint64_t clients = 0, watchers = 0, requests = 0, error_replies = 0, dropped_slow = 0,
                dropped_stalled = 0, rejected_too_many = 0, rejected_reserved = 0,
                oversize_replies = 0, marks_refused_rate = 0, marks_refused_budget = 0;
  std::optional<StatusSessionsIndex> sessions_index;
  bool operator==(const StatusSocket&) const = default;
};

/// The `status` reply ("class": "status"; the control server adds "id" when the request had one).
struct DaemonStatus {
  std::string version;
  std::int64_t pid = 0;
  double uptime_s = 0.0;
  StatusDevice device;
  StatusLink link;
  StatusAcquisition acquisition;
  StatusSignals signals;
  StatusSamples samples;
  StatusClock clock;
  std::optional<StatusPps> pps;
  StatusSession session;
  std::optional<StatusCapture> capture;
  std::optional<StatusSocket> socket;
  bool operator==(const DaemonStatus&) const = default;
};

/// A watch line's `last_sample`: the estimator's decision about the latest judged sample.
struct WatchLastSample {
  std::string t;
  std::string result;  ///< "accepted" or "outlier"
  double error_arcsec = 0.0;
  bool operator==(const WatchLastSample&) const = default;
};

/// A `watch` line ("class": "watch"): the loop's facts (t, acquiring, slots_missed) and the
/// back's counts and global figures of the same instant (the headline segment's, no windows).
struct DaemonWatch {
  std::string t;  ///< when the line was asked for, UTC ISO 8601
  std::uint64_t accepted = 0, rejected = 0;
  std::optional<double> cross_boresight_rms_arcsec, z_std_arcsec;
  std::string verdict;
  bool acquiring = false;
  std::uint64_t slots_missed = 0;
  std::optional<WatchLastSample> last_sample;
  bool operator==(const DaemonWatch&) const = default;
};

/// The reply object, with "class": "status".
nlohmann::json to_json(const DaemonStatus& s);
/// Reads a status reply (its "class" and "id" are not read; other unknown keys are ignored).
/// Throws DaemonStatusError naming the first key that is missing or of the wrong type.
DaemonStatus status_from_json(const nlohmann::json& j);
/// The line's object, with "class": "watch".
nlohmann::json to_json(const DaemonWatch& w);
/// Reads a watch line as status_from_json reads a status reply (errors name "watch line").
DaemonWatch watch_from_json(const nlohmann::json& j);

}  // namespace nightsky
