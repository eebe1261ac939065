// nightsky's configuration: one aggregate, filled from defaults, then a TOML file, then flags.
// Every key is documented with its default in config/nightsky.toml; unknown keys are errors.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "nightsky/config/layer.hpp"

#include "nightsky/acquisition/acquisition_config.hpp"
#include "nightsky/earth/site_config.hpp"
#include "nightsky/pipeline/export_config.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"

namespace nightsky {

/// The whole configuration: the pipeline's sections (the figures depend on them), the
/// acquisition daemon's (nightsky/acquisition: plain data below this layer, so that a recorded
/// configuration reads back without the daemon) and [export]. Every module owns the struct of its
/// own section; this only aggregates them.
struct Config : PipelineConfig {
  AcquisitionConfig acquisition;
  DaemonConfig daemon;
  SessionConfig session;
  SiteConfig site;
  ExportConfig exports;  ///< [export]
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
/// Every key, after defaults, file and flags, as TOML that load_config_string() reads back to the
/// same configuration (the record nightskyd writes into each capture).
std::string to_toml(const Config& c);
/// The dotted keys whose values differ between a and b, in key order.
std::vector<std::string> config_differences(const Config& a, const Config& b);

/// One `--set KEY=VALUE` (KEY dotted, e.g. tracker.quaternion_order=scalar-last): the value is a
/// TOML value (0x2F, 1.5, true, "text"); a bare word that is not one is read as a string. Checked
/// like the same key in a file; throws ConfigError naming the key.
void apply_assignment(Config& c, const std::string& assignment);

/// Checks ranges of a fully assembled config (after flags); throws ConfigError listing all.
void validate_config(const Config& c);

}  // namespace nightsky
