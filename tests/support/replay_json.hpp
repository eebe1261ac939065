// The stats document of captures replayed through the pipeline, for the unit tests that compare
// documents (nightsky-replay --json without the program).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"

namespace nightsky::test {

/// Replays `paths` in order into one pipeline; a replay error is a test failure.
inline nlohmann::json replay_json(const std::vector<std::string>& paths,
                                  const PipelineConfig& cfg = {}) {
  Pipeline p(cfg, Pipeline::Source::replay);
  auto r = replay_captures(paths, p);
  EXPECT_TRUE(r) << (r ? "" : r.error().to_string());
  return p.stats_json();
}

}  // namespace nightsky::test
