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

}  // namespace nightsky
