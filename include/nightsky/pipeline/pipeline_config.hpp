// What the pipeline (link bytes -> figures) is configured by: the sections of nightsky.toml that
// decide a figure, so that live acquisition and replay given the same PipelineConfig agree.
#pragma once

#include "nightsky/earth/earth_config.hpp"
#include "nightsky/estimator/estimator_config.hpp"
#include "nightsky/pipeline/clock_rule.hpp"
#include "nightsky/pipeline/layer.hpp"
#include "nightsky/protocol/protocol_config.hpp"

namespace nightsky {

struct PipelineConfig {
  EarthConfig earth;
  EstimatorConfig estimator;
  TrackerConfig tracker;
  ClockConfig clock;
  SpecConfig spec;
};

}  // namespace nightsky
