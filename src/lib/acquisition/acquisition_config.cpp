#include "nightsky/acquisition/acquisition_config.hpp"

#include <algorithm>
#include <iterator>
#include <sstream>

namespace nightsky {

namespace {

// Baud rates a Linux tty accepts by name (termios B* constants); others need custom divisors
// that USB adapters handle inconsistently.
constexpr int kStandardBauds[] = {1200,    2400,    4800,    9600,    19200,   38400,   57600,
                                  115200,  230400,  460800,  500000,  576000,  921600,  1000000,
                                  1152000, 1500000, 2000000, 2500000, 3000000, 3500000, 4000000};

// Below this a stats document does not fit in a client's queue and every `stats` would drop it.
constexpr std::size_t kMinClientQueueBytes = 64 * 1024;
constexpr std::size_t kMaxClientQueueBytes = std::size_t{1} << 30;
// sockaddr_un.sun_path is 108 bytes including the terminating NUL.
constexpr std::size_t kMaxSocketPath = 107;

void check_acquisition(const AcquisitionConfig& a, const SettingProblem& bad) {
  if (std::find(std::begin(kStandardBauds), std::end(kStandardBauds), a.baud) ==
      std::end(kStandardBauds)) {
    std::string list;
    for (int b : kStandardBauds) list += (list.empty() ? "" : ", ") + std::to_string(b);
    bad("acquisition.baud",
        "must be a standard rate (" + list + "; got " + std::to_string(a.baud) + ")");
  }
  check_seconds(bad, "acquisition.poll_interval_s", a.poll_interval_s, 0.01, 3600.0);
  check_seconds(bad, "acquisition.reply_timeout_s", a.reply_timeout_s, 0.001, 60.0);
  check_seconds(bad, "acquisition.silence_warning_s", a.silence_warning_s, 0.1, 86400.0);
}

void check_daemon_limits(const DaemonConfig& d, const SettingProblem& bad) {
  if (d.state_dir.empty()) bad("daemon.state_dir", "must not be empty");
  if (d.socket.size() > kMaxSocketPath) {
    bad("daemon.socket", "must be at most " + std::to_string(kMaxSocketPath) +
                             " bytes (a Unix socket path limit; got " +
                             std::to_string(d.socket.size()) + ")");
  }
  check_seconds(bad, "daemon.fsync_interval_s", d.fsync_interval_s, 0.01, 3600.0);
  check_seconds(bad, "daemon.stats_interval_s", d.stats_interval_s, 0.1, 3600.0);
  if (d.max_clients < 1 || d.max_clients > 1024) {
    bad("daemon.max_clients",
        "must be between 1 and 1024 (got " + std::to_string(d.max_clients) + ")");
  }
  if (d.max_request_bytes < 64 || d.max_request_bytes > (1u << 20)) {
    bad("daemon.max_request_bytes",
        "must be between 64 and 1048576 (got " + std::to_string(d.max_request_bytes) + ")");
  }
  if (d.client_queue_bytes < kMinClientQueueBytes || d.client_queue_bytes > kMaxClientQueueBytes) {
    bad("daemon.client_queue_bytes", "must be between " + std::to_string(kMinClientQueueBytes) +
                                         " and " + std::to_string(kMaxClientQueueBytes) + " (got " +
                                         std::to_string(d.client_queue_bytes) + ")");
  }
  check_seconds(bad, "daemon.client_idle_timeout_s", d.client_idle_timeout_s, 0.1, 604800.0);
}

void check_mark_limits(const DaemonConfig& d, const SettingProblem& bad) {
  const auto between = [&](const char* key, double v, double lo, double hi, const char* what) {
    if (!(v >= lo && v <= hi))
      bad(key, std::string("must be between ") + setting_number(lo) + " and " + setting_number(hi) +
                   " " + what + " (got " + setting_number(v) + ")");
  };
  between("daemon.mark_burst", d.mark_burst, 1.0, 1e6, "marks");
  between("daemon.mark_rate_hz", d.mark_rate_hz, 1e-3, 1e6, "marks per second");
  between("daemon.mark_total_burst", d.mark_total_burst, 1.0, 1e6, "marks");
  between("daemon.mark_total_rate_hz", d.mark_total_rate_hz, 1e-3, 1e6, "marks per second");
  if (d.max_marks_per_session < 1 || d.max_marks_per_session > 10'000'000) {
    bad("daemon.max_marks_per_session",
        "must be between 1 and 10000000 (got " + std::to_string(d.max_marks_per_session) + ")");
  }
}

void check_session(const SessionConfig& s, const SiteConfig& site, const SettingProblem& bad) {
  if (!(s.new_night_after_gap_s >= 0.0 && s.new_night_after_gap_s <= 1e9)) {
    bad("session.new_night_after_gap_s", "must be >= 0 s (0: never) and at most 1e9 (got " +
                                             setting_number(s.new_night_after_gap_s) + ")");
  }
  // Dusk: from sunset (0 deg) to the end of astronomical twilight (-18 deg); +5 deg allows a new
  // night before sunset. Beyond those the Sun is high in the sky or, at -18, the sky is dark.
  if (const auto& h = s.new_night_at_sun_altitude_deg; h) {
    if (!(*h >= -18.0 && *h <= 5.0)) {
      bad("session.new_night_at_sun_altitude_deg",
          "must be between -18 and +5 deg (the Sun's altitude at dusk; got " + setting_number(*h) +
              ")");
    }
    if (!site.latitude_deg) {
      bad("site.latitude_deg",
          "must be set when session.new_night_at_sun_altitude_deg is (the site's geodetic "
          "latitude, deg, north +)");
    }
    if (!site.longitude_deg) {
      bad("site.longitude_deg",
          "must be set when session.new_night_at_sun_altitude_deg is (the site's longitude, deg, "
          "east +)");
    }
  }
}

}  // namespace

std::string setting_number(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

void check_seconds(const SettingProblem& bad, const char* key, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi)) {
    std::ostringstream range;  // the bounds as written here, not to 17 digits
    range << "must be between " << lo << " and " << hi << " s (got " << setting_number(v) << ")";
    bad(key, range.str());
  }
}

void check_acquisition_ranges(const AcquisitionConfig& acquisition, const DaemonConfig& daemon,
                              const SessionConfig& session, const SiteConfig& site,
                              const SettingProblem& bad) {
  check_acquisition(acquisition, bad);
  check_daemon_limits(daemon, bad);
  check_mark_limits(daemon, bad);
  check_session(session, site, bad);
}

}  // namespace nightsky
