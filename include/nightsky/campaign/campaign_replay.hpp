// Replaying the nights of a campaign, one night per worker thread, each exactly as
// `nightsky-replay --json` replays it alone: its own recorded configuration (or --config and the
// flags), a Pipeline of its own, the same records in the same order, so its stats document is
// the same to the byte. Nights share nothing but the list they are taken from.
#pragma once

#include "nightsky/campaign/layer.hpp"

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/campaign/campaign_inputs.hpp"
#include "nightsky/config/config.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

struct CampaignOptions {
  std::string config_path;                   ///< --config: replaces every recorded one
  std::function<void(Config&)> apply_flags;  ///< single-key flags (may throw ConfigError)
  unsigned workers = 0;                      ///< 0: std::thread::hardware_concurrency()
};

/// One night's outcome.
struct CampaignNight {
  CampaignNightInput input;
  bool ok = false;
  /// ok: the night's stats document (nightsky-stats/1) as C++ values; to_json() of it is what
  /// `nightsky-replay --json` prints for the night alone.
  StatsSnapshot stats;
  std::string error;  ///< not ok: the reason (the reader's error, with file and offset)
  int exit_code = 0;  ///< not ok: kExitNoInput, kExitDataErr, kExitIoErr or kExitConfig
  std::vector<std::string> notes;     ///< which configuration was used (resolve_replay_config)
  std::vector<std::string> warnings;  ///< the replay's warnings (e.g. a torn last line)
  /// Detector temperature over the accepted samples, deg C (min, max); nullopt: no telemetry.
  std::optional<std::array<double, 2>> temperature_degC;
};

/// The number of workers replay_campaign uses for `nights` nights.
unsigned campaign_workers(const CampaignOptions& options, std::size_t nights);

/// Replays every night (in parallel, campaign_workers() threads); results in the order of
/// `nights`. A night that fails (its input missing, a capture truncated or corrupt, its recorded
/// configuration unreadable) is returned with its reason; the others are unaffected.
std::vector<CampaignNight> replay_campaign(const std::vector<CampaignNightInput>& nights,
                                           const CampaignOptions& options = {});

/// The exit status of a campaign (documented in the man pages): 65 when a night's capture is
/// malformed, truncated or corrupt (or its recorded configuration unreadable), else 66 when a
/// night's input is missing, else 74 for an I/O error reading one, else 1 when a night's
/// Earth-rate check failed, else 0.
int campaign_exit_status(const std::vector<CampaignNight>& nights);

}  // namespace nightsky
