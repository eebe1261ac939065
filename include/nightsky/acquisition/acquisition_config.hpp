// Settings of the acquisition daemon nightskyd ([acquisition], [daemon] and [session] in
// nightsky.toml) and their ranges. Plain data below config: config's parser fills them (a
// capture records them, and nightsky-replay reads a recorded configuration back), the daemon
// runs on them, and neither has to link the other.
#pragma once

#include "nightsky/acquisition/layer.hpp"

#include <cstddef>
#include <functional>
#include <optional>
#include <string>

#include "nightsky/earth/site_config.hpp"

namespace nightsky {

struct AcquisitionConfig {
  std::string device;            ///< [acquisition.device] e.g. /dev/serial/by-id/...
  int baud = 115200;             ///< [acquisition.baud]
  double poll_interval_s = 0.5;  ///< [acquisition.poll_interval_s] COMBINATION period
  double reply_timeout_s = 1.0;  ///< [acquisition.reply_timeout_s]
  bool send_init = true;         ///< [acquisition.send_init] INIT at start-up
  /// [acquisition.silence_warning_s] no valid reply for this long: one warning (and a line on
  /// recovery); well above the reply timeout, so that a single lost reply says nothing.
  double silence_warning_s = 10.0;
  /// [acquisition.align_to_utc] Poll slots at whole multiples of poll_interval_s in UTC (the
  /// system clock), so that several daemons' samples pair to within the link latency
  /// (daemon/utc_grid.hpp). Off when the key is absent (the grid then starts when the PING is
  /// answered, as before); the shipped nightsky.toml and nightsky-probe's fragment set it.
  bool align_to_utc = false;
};

struct DaemonConfig {
  std::string state_dir = "/var/lib/nightsky";  ///< [daemon.state_dir]
  std::string socket;              ///< [daemon.socket] default $RUNTIME_DIRECTORY/nightsky.sock
  double fsync_interval_s = 5.0;   ///< [daemon.fsync_interval_s]
  double stats_interval_s = 10.0;  ///< [daemon.stats_interval_s] stats.json rewrite period
  std::size_t max_clients = 32;    ///< [daemon.max_clients]
  std::size_t max_request_bytes = 4096;      ///< [daemon.max_request_bytes]
  std::size_t client_queue_bytes = 1 << 20;  ///< [daemon.client_queue_bytes] slow clients dropped
  double client_idle_timeout_s = 600.0;      ///< [daemon.client_idle_timeout_s]
  /// `mark` limits (daemon/mark_limiter.hpp): per connection, for all together, per session.
  double mark_burst = 10.0;                  ///< [daemon.mark_burst]
  double mark_rate_hz = 1.0;                 ///< [daemon.mark_rate_hz]
  double mark_total_burst = 30.0;            ///< [daemon.mark_total_burst]
  double mark_total_rate_hz = 5.0;           ///< [daemon.mark_total_rate_hz]
  std::size_t max_marks_per_session = 2000;  ///< [daemon.max_marks_per_session]
};

/// When nightskyd closes a session and starts the next one by itself ([session]).
struct SessionConfig {
  /// [session.new_night_after_gap_s] A sample that reaches the estimator at least this long after
  /// the previous one starts a new session (a new night); 0 = never. 3 h: longer than any cloud
  /// a night is kept through, shorter than the shortest day between two nights.
  double new_night_after_gap_s = 10800.0;
  /// [session.new_night_at_sun_altitude_deg] The first sample after the Sun set through this
  /// altitude (deg, geometric, no refraction; at [site]) since the previous sample starts a new
  /// session; unset = off. Either rule starts a new night. For a site where the tracker keeps
  /// solving at dawn, so that the day is no gap (docs/method.md, "Nights").
  std::optional<double> new_night_at_sun_altitude_deg;
};

/// Reports one out-of-range value: the dotted key and what is wrong with it.
using SettingProblem = std::function<void(std::string key, std::string message)>;

/// A value as a problem quotes it: to 17 significant digits, so that it reads back the same.
std::string setting_number(double v);

/// An interval or limit in seconds: below `lo` a timer spins a core, above `hi` it never fires
/// (or overflows the nanosecond clock); outside [lo, hi] is one problem for `key`.
void check_seconds(const SettingProblem& bad, const char* key, double v, double lo, double hi);

/// The ranges of [acquisition], [daemon] and [session] (and the [site] keys a dusk rule needs),
/// each problem reported through `bad` (config/config.cpp collects them with the others).
void check_acquisition_ranges(const AcquisitionConfig& acquisition, const DaemonConfig& daemon,
                              const SessionConfig& session, const SiteConfig& site,
                              const SettingProblem& bad);

}  // namespace nightsky
