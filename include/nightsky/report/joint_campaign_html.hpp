// The joint campaign page (`nightsky-report --campaign --joint STATE_A STATE_B ... -o
// joint-campaign.html`, docs/report.md): several trackers of one mount over many nights, drawn
// from the nightsky-joint-campaign/1 document alone (docs/joint-json-extensions.md), so that it
// shows exactly what `nightsky-replay --campaign --joint --json` prints: a table of the joint
// nights (their sessions, paired epochs, the common part's std per axis, a link to each night's
// joint page when written alongside), per tracker its single and own std per axis and night with
// their 95 % intervals against the specification and the verdict on its own noise beside the
// single-tracker verdict, and the nights without a joint night with the reason.
#pragma once

#include "nightsky/report/layer.hpp"

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace nightsky {

struct JointCampaignPageOptions {
  std::string title = "Several star trackers on one mount: joint campaign";
  int plot_width_px = 1160;
  /// Per night of the document (its order): the joint page written alongside (a relative link),
  /// or empty (none).
  std::vector<std::string> night_pages;
};

/// The page (self-contained, no scripts). Ids the tests read: jc-epochs-N, jc-common-N-AXIS,
/// jc-night-N-page (the link), jc-single-K-N-A, jc-own-K-N-A, jc-verdict-single-K-N,
/// jc-verdict-own-K-N (K the tracker's index in `inputs`, N the night from 1, A x|y|z), the tables
/// jc-nights, jc-verdicts, jc-tracker-K-table, jc-unpaired, the plots plot-jc-common,
/// plot-jc-tracker-K-cross, plot-jc-tracker-K-boresight.
std::string render_joint_campaign_html(const nlohmann::json& doc,
                                       const JointCampaignPageOptions& options = {});

}  // namespace nightsky
