// nightsky's configuration: one struct, filled from defaults, then a TOML file, then flags.
// Every key is documented with its default in config/nightsky.toml; unknown keys are errors.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "nightsky/core/rotation.hpp"
#include "nightsky/protocol/protocol_config.hpp"

namespace nightsky {

enum class AberrationMode { annual, none };

struct EarthConfig {
  double dut1_s = 0.0;           ///< [earth.dut1_s] UT1 - UTC, seconds (|dut1| < 0.9)
  double xp_arcsec = 0.0;        ///< [earth.xp_arcsec] polar motion x
  double yp_arcsec = 0.0;        ///< [earth.yp_arcsec] polar motion y
  double bpn_node_interval_s = 600.0;  ///< [earth.bpn_node_interval_s] precession-nutation cache
};

struct EstimatorConfig {
  AberrationMode aberration = AberrationMode::annual;  ///< [estimator.aberration] "annual"|"none"
  double outlier_gate_arcsec = 300.0;    ///< [estimator.outlier_gate_arcsec]
  std::size_t startup_samples = 5;        ///< [estimator.startup_samples] consensus at start-up
  std::vector<double> windows_s = {600.0, 3600.0};  ///< [estimator.windows_s] rolling windows
  double earth_rate_tolerance = 1e-3;    ///< [estimator.earth_rate_tolerance] relative, check fails above
};

struct TrackerConfig {
  TrackerConvention convention;          ///< [tracker.quaternion_order], [tracker.quaternion_direction]
  nsp::ProtocolConfig protocol;          ///< [protocol.*]
};

struct AcquisitionConfig {
  std::string device;                    ///< [acquisition.device] e.g. /dev/serial/by-id/...
  int baud = 115200;                     ///< [acquisition.baud]
  double poll_interval_s = 0.5;          ///< [acquisition.poll_interval_s] COMBINATION period
  double reply_timeout_s = 1.0;          ///< [acquisition.reply_timeout_s]
  bool send_init = true;                 ///< [acquisition.send_init] INIT at start-up
};

struct DaemonConfig {
  std::string state_dir = "/var/lib/nightsky";  ///< [daemon.state_dir]
  std::string socket;                    ///< [daemon.socket] default $RUNTIME_DIRECTORY/nightsky.sock
  double fsync_interval_s = 5.0;         ///< [daemon.fsync_interval_s]
  double stats_interval_s = 10.0;        ///< [daemon.stats_interval_s] stats.json rewrite period
  std::size_t max_clients = 32;          ///< [daemon.max_clients]
  std::size_t max_request_bytes = 4096;  ///< [daemon.max_request_bytes]
  std::size_t client_queue_bytes = 1 << 20;  ///< [daemon.client_queue_bytes] slow clients dropped
  double client_idle_timeout_s = 600.0;  ///< [daemon.client_idle_timeout_s]
};

struct ClockConfig {
  double check_interval_s = 2.0;         ///< [clock.check_interval_s] adjtimex period
  double max_error_s = 1e-3;             ///< [clock.max_error_s] reject samples above this esterror
  bool require_sync = true;              ///< [clock.require_sync] reject when unsynchronised
  std::string pps_device;                ///< [clock.pps_device] e.g. /dev/pps0, empty = off
};

struct SpecConfig {
  double cross_boresight_1sigma_arcsec = 5.0;  ///< [spec.cross_boresight_1sigma_arcsec]
  double boresight_1sigma_arcsec = 55.0;       ///< [spec.boresight_1sigma_arcsec] about +Z (roll)
};

struct Config {
  EarthConfig earth;
  EstimatorConfig estimator;
  TrackerConfig tracker;
  AcquisitionConfig acquisition;
  DaemonConfig daemon;
  ClockConfig clock;
  SpecConfig spec;
};

/// All problems found in a configuration, each naming its key; thrown at start-up only.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(std::vector<std::string> problems);
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

/// Reads a TOML file over `base` (defaults). Unknown keys, wrong types and out-of-range values
/// are all collected and thrown together as one ConfigError.
Config load_config_file(const std::string& path, const Config& base = Config{});
/// Same, from TOML text (`origin` names it in messages).
Config load_config_string(const std::string& toml_text, const std::string& origin,
                          const Config& base = Config{});
/// Checks ranges of a fully assembled config (after flags); throws ConfigError listing all.
void validate_config(const Config& c);

std::optional<AberrationMode> parse_aberration_mode(const std::string& s);
std::string to_string(AberrationMode m);

}  // namespace nightsky
