// `nightsky-replay --campaign --joint STATE_A STATE_B [...]`: several trackers of one mount over
// weeks, one state directory (or list of captures) per tracker. Each tracker's inputs are grouped
// into nights as a campaign's are (campaign/campaign_inputs.hpp); the nights of different
// trackers whose spans (first to last record) overlap are one joint night, replayed with
// run_joint (joint_replay.hpp). A night no other tracker overlaps is listed as unpaired.
#pragma once

#include "nightsky/joint/layer.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/joint/joint_replay.hpp"

namespace nightsky {

struct JointCampaignMember {
  std::size_t tracker = 0;  ///< index of its state directory on the command line
  std::string session;
  std::string input;  ///< the capture run_joint reads
  std::int64_t first_ns = 0, last_ns = 0;
};

struct JointCampaignNight {
  std::vector<JointCampaignMember> members;  ///< tracker order
  std::optional<JointRun> run;
  std::string error;  ///< non-empty: no joint figures, and why
  int exit_code = 0;  ///< with error (core/exit_codes.hpp)
};

struct JointCampaign {
  std::vector<std::string> dirs;
  std::vector<JointCampaignNight> nights;     ///< in time order
  std::vector<JointCampaignMember> unpaired;  ///< nights no other tracker overlaps
  std::vector<std::string> errors;            ///< nights that cannot be read (with the reason)
  int exit_code = 0;  ///< 0, else 65 over 66 over 74 (a night or input that failed)
};

/// Groups and replays (one state directory, session directory or capture list per tracker).
JointCampaign run_joint_campaign(const std::vector<std::string>& dirs, const JointOptions& options);

/// `nightsky-joint-campaign/1` (docs/joint-json-extensions.md): every night's nightsky-joint/1.
nlohmann::json make_joint_campaign_json(const JointCampaign& c);
std::string format_joint_campaign_text(const JointCampaign& c);

}  // namespace nightsky
