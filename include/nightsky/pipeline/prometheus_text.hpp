// The stats document as a Prometheus textfile (the text exposition format 0.0.4, which
// node-exporter's textfile collector reads): nightskyd writes it at every stats interval when
// [export] prometheus_textfile is set. A pure function of the document, so that the file says
// exactly what stats.json says. Metrics and their encoding: docs/monitoring.md.
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "nightsky/core/time.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

/// nightsky_verdict's value for a verdict result: pass 1, inconclusive 0, fail -1; none (or
/// anything else) has no value and the sample is left out.
std::optional<int> prometheus_verdict_value(std::string_view result);

/// The textfile of a stats document (nightsky-stats/1, with the daemon's `daemon` block when
/// there is one), every family with # HELP and # TYPE lines. `now` is when it is written: the
/// age of the last sample is taken against it. Statistics that are null are left out (a
/// Prometheus sample has no null), so is a family whose source block is absent (the daemon's
/// counters from a replay's document).
std::string format_prometheus_textfile(const StatsSnapshot& stats, UtcNs now);
/// The same of stats_from_json(stats): throws StatsDocumentError for a document that is not one.
std::string format_prometheus_textfile(const nlohmann::json& stats, UtcNs now);

}  // namespace nightsky
