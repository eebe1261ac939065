// The readable summary of a stats document (`nightsky-stats/1`): nightsky-replay's default output
// and `nightskyctl stats`. It reads the typed document (stats/stats_snapshot.hpp) only, so a
// program that prints it needs nothing of the estimator. Pure.
#pragma once

#include "nightsky/control/layer.hpp"

#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

/// Readable summary of a stats document; "-" where a figure is absent (null).
std::string format_stats_text(const StatsSnapshot& stats);
/// format_stats_text(stats_from_json(stats)): throws StatsDocumentError for a document that is not
/// one (naming the key).
std::string format_stats_text(const nlohmann::json& stats);

}  // namespace nightsky
