// The campaign document, `nightsky-campaign/1` (docs/campaign-json.md): every night's stats
// document as a one-night replay gives it, or the reason it could not be analysed, and the
// campaign summary (verdict counts, the per-axis std trend, the fixed frame's drift between
// consecutive nights); and its readable summary (nightsky-replay --campaign without --json).
#pragma once

#include "nightsky/campaign/layer.hpp"

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/campaign/campaign_replay.hpp"

namespace nightsky {

/// The nightsky-campaign/1 document of the nights (in their order).
nlohmann::json make_campaign_json(const std::vector<CampaignNight>& nights);

/// The summary block alone (make_campaign_json's "summary").
nlohmann::json campaign_summary(const std::vector<CampaignNight>& nights);

/// The stats document of an analysed night of a campaign document (an entry of its "nights"),
/// read as C++ values. Throws StatsDocumentError when it is not one: its key is the night's
/// (`nights[index].stats.<key>`), its message names the session and what was expected.
StatsSnapshot campaign_night_stats(const nlohmann::json& night, std::size_t index);

/// Readable summary of a campaign document: a line per night and the summary. Throws
/// StatsDocumentError as campaign_night_stats when a night's stats document is not one.
std::string format_campaign_text(const nlohmann::json& campaign);

}  // namespace nightsky
