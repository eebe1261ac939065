// The campaign page (docs/report.md, "The campaign page"): one self-contained HTML page over the
// nights of a campaign, drawn from its nightsky-campaign/1 document (docs/campaign-json.md): a
// table with a row per night, the trend of the per-night std with its 95 % intervals, the fixed
// frame's drift between nights, and a section per night (its headline figures, or why it could
// not be analysed).
#pragma once

#include "nightsky/report/layer.hpp"

#include <string>

#include <nlohmann/json.hpp>

namespace nightsky {

struct CampaignPageOptions {
  std::string title = "Star tracker relative accuracy: night-sky campaign";
  int plot_width_px = 1160;
};

/// The page. Plots: <svg id="plot-campaign-std"> and <svg id="plot-campaign-drift">; the table
/// <table id="campaign-nights">, each row linking to its night's <section id="night-N"> (N from
/// 1, in the document's order). Each analysed night's stats are read as a StatsSnapshot
/// (campaign_night_stats): one that is not a stats document throws StatsDocumentError naming
/// the night and the key.
std::string render_campaign_html(const nlohmann::json& campaign,
                                 const CampaignPageOptions& options = {});

}  // namespace nightsky
