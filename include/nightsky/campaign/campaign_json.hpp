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

/// The summary block alone, from the document's nights array (each an entry of
/// make_campaign_json's "nights").
nlohmann::json campaign_summary(const nlohmann::json& nights);

/// Readable summary of a campaign document: a line per night and the summary.
std::string format_campaign_text(const nlohmann::json& campaign);

}  // namespace nightsky
