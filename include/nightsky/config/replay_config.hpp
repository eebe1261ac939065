// The configuration a replay runs under. nightskyd records its effective configuration in the
// capture (a ConfigEvent when a session starts or resumes); nightsky-replay and nightsky-report
// use it by default, so the morning figures are the live ones. A --config file replaces it and
// flags override single keys; then the keys that differ from the recording are reported (on
// stderr and in the stats document's "config" block).
#pragma once

#include "nightsky/config/layer.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_record.hpp"
#include "nightsky/config/config.hpp"
#include "nightsky/core/result.hpp"

namespace nightsky {

/// The first configuration recorded in `captures` (in order), or nullopt for captures written
/// before configurations were recorded (or by another tool). A capture's records are read up to
/// its first tx/rx record: nightskyd writes the configuration before any traffic. `-` (standard
/// input, which can be read only once) is not looked into.
Expected<std::optional<ConfigEvent>, CaptureError> find_recorded_config(
    const std::vector<std::string>& captures);

struct ReplayConfig {
  Config config;
  ConfigProvenance provenance;
  std::vector<std::string> notes;  ///< for stderr: what was used, which keys differ
};

/// recorded (parsed), else defaults; a non-empty config_path replaces it; then apply_flags.
/// Throws ConfigError (a bad file, a recorded configuration this version cannot read, or bad
/// flags), like load_config_file.
ReplayConfig resolve_replay_config(const std::optional<ConfigEvent>& recorded,
                                   const std::string& config_path,
                                   const std::function<void(Config&)>& apply_flags = {});

/// Why a replay stops before its first record: the text for stderr (after the program's name and
/// ": ") and the exit status.
struct ReplayStartError {
  std::string message;
  int exit_code = 0;
};

/// The start of one night's replay (nightsky-replay, nightsky-report): the streams among
/// `captures` spooled (capture/stream_inputs.hpp: 66 when one is missing, else 74), then the
/// configuration resolved as resolve_replay_config() does, from what the captures record (78 for
/// a ConfigError). A capture that cannot be read is left to the replay itself, so that a bad
/// configuration is named first.
Expected<ReplayConfig, ReplayStartError> start_night_replay(
    const std::vector<std::string>& captures, const std::string& config_path,
    const std::function<void(Config&)>& apply_flags);

/// --config and the flags alone, as a campaign takes them for every night: checked once, before
/// any night is read. The ConfigError as ReplayStartError (78), or nothing.
std::optional<ReplayStartError> check_campaign_config(
    const std::string& config_path, const std::function<void(Config&)>& apply_flags);

}  // namespace nightsky
