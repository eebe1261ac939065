// What the pipeline (link bytes -> figures) is configured by: the sections of nightsky.toml that
// decide a figure, so that live acquisition and replay given the same PipelineConfig agree.
#pragma once

#include "nightsky/earth/earth_config.hpp"
#include "nightsky/estimator/estimator_config.hpp"
#include "nightsky/pipeline/clock_rule.hpp"
#include "nightsky/pipeline/layer.hpp"

#include <string>
#include <vector>
#include "nightsky/protocol/protocol_config.hpp"

namespace nightsky {

struct PipelineConfig {
  EarthConfig earth;
  EstimatorConfig estimator;
  TrackerConfig tracker;
  ClockConfig clock;
  SpecConfig spec;
};

/// Where the configuration of a run came from (the stats document's "config" block):
/// `capture` (recorded in the capture, or the live daemon's own), `file` or `flags` (a replay
/// overriding the recording), `defaults` (no recording and no file); and the dotted keys that
/// differ from the recorded configuration.
struct ConfigProvenance {
  std::string source = "defaults";
  std::vector<std::string> differs_from_capture;
};

}  // namespace nightsky
