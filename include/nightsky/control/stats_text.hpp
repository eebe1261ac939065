// The readable summary of a stats document (`nightsky-stats/1`): nightsky-replay's default output
// and `nightskyctl stats`. It reads the document only, so a program that prints it needs nothing
// of the estimator. Pure.
#pragma once

#include "nightsky/control/layer.hpp"

#include <string>

#include <nlohmann/json.hpp>

namespace nightsky {

/// Readable summary of a stats document; "-" where a figure is absent.
std::string format_stats_text(const nlohmann::json& stats);

}  // namespace nightsky
