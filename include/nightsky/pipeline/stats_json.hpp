// The stats document, `nightsky-stats/1` (stats-json.md and docs/stats-json-extensions.md): the
// same from nightsky-replay --json and from the daemon's socket (its readable summary:
// control/stats_text.hpp).
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/estimator/estimator.hpp"
#include "nightsky/estimator/verdict.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

class PipelineBack;
struct ClockSegmentInfo;

/// The night's verdict against [spec] (method.md section 9); when nothing can be judged, its
/// reasons name the cause (e.g. every sample rejected because the clock is not synchronised).
Verdict night_verdict(const EstimatorSummary& s, const PipelineBack& p);

/// The stats document's `verdict` block of a verdict (also the joint document's, per tracker).
nlohmann::json verdict_json(const Verdict& v);

/// The stats document's values from the pieces (without clock_segments and daemon, which the
/// pipeline and the daemon add).
StatsSnapshot make_stats_snapshot(const EstimatorSummary& s, const PipelineBack& p,
                                  const std::string& source);

/// to_json(make_stats_snapshot(...)) (used by PipelineBack::stats_json).
nlohmann::json make_stats_json(const EstimatorSummary& s, const PipelineBack& p,
                               const std::string& source);

/// One clock segment's entry of `clock_segments.segments` (docs/stats-json-extensions.md).
StatsClockSegment make_segment(const EstimatorSummary& s, const PipelineBack& p,
                               const ClockSegmentInfo& info);

}  // namespace nightsky
