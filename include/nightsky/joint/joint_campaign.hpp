// `nightsky-replay --campaign --joint STATE_A STATE_B [...]`: several trackers of one mount over
// weeks, one state directory (or list of captures) per tracker. Each tracker's inputs are grouped
// into sessions as a campaign's nights are (campaign/campaign_inputs.hpp); a tracker's sessions
// less than kJointSessionGapNs apart (a daemon restart, a reset, `new_session` in the night) are
// one night of that tracker, replayed as one input (run_joint_nights). The nights of different
// trackers whose spans (first to last tx/rx record) overlap are one joint night, replayed with
// run_joint_nights (joint_replay.hpp). A night no other tracker overlaps is listed as unpaired,
// with the reason.
#pragma once

#include "nightsky/joint/layer.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/joint/joint_replay.hpp"

namespace nightsky {

/// Sessions of one tracker this close (the end of one to the start of the next) are one night: a
/// restart or `new_session` leaves minutes, a day between two nights leaves many hours.
inline constexpr std::int64_t kJointSessionGapNs = 6LL * 3600 * 1000000000;

/// One session of a tracker's night.
struct JointCampaignSession {
  std::string session;
  std::vector<std::string> captures;  ///< in time order (a session split over files)
  std::int64_t first_ns = 0, last_ns = 0;
};

/// One tracker's night: one session, or several (a night split into sessions).
struct JointCampaignMember {
  std::size_t tracker = 0;                     ///< index of its state directory on the command line
  std::string session;                         ///< the first session's id
  std::string input;                           ///< the first capture run_joint_nights reads
  std::int64_t first_ns = 0, last_ns = 0;      ///< of the whole night
  std::vector<JointCampaignSession> sessions;  ///< in time order
  /// Every capture of the night, in time order (the tracker's input of the joint replay).
  std::vector<std::string> captures() const;
};

struct JointCampaignNight {
  std::vector<JointCampaignMember> members;  ///< tracker order
  std::optional<JointRun> run;
  std::string error;  ///< non-empty: no joint figures, and why
  int exit_code = 0;  ///< with error (core/exit_codes.hpp)
};

/// A tracker's night without a joint night, and why.
struct JointCampaignUnpaired {
  JointCampaignMember member;
  std::string reason;
};

struct JointCampaign {
  std::vector<std::string> dirs;
  std::vector<JointCampaignNight> nights;       ///< in time order
  std::vector<JointCampaignUnpaired> unpaired;  ///< nights no other tracker overlaps
  std::vector<std::string> errors;              ///< nights that cannot be read (with the reason)
  int exit_code = 0;  ///< 0, else 65 over 66 over 74 (a night or input that failed)
};

/// Groups and replays (one state directory, session directory or capture list per tracker).
JointCampaign run_joint_campaign(const std::vector<std::string>& dirs, const JointOptions& options);

/// The grouping alone: nights with their members (no run yet), unpaired nights, errors.
JointCampaign group_joint_campaign(const std::vector<std::string>& dirs);
/// Replays one of c's nights (run, or error and exit_code; c.exit_code updated). options.on_epoch
/// sees its paired epochs (the report's series).
void replay_joint_night(JointCampaign& c, JointCampaignNight& night, const JointOptions& options);

/// `nightsky-joint-campaign/1` (docs/joint-json-extensions.md): every night's nightsky-joint/1.
nlohmann::json make_joint_campaign_json(const JointCampaign& c);
std::string format_joint_campaign_text(const JointCampaign& c);

}  // namespace nightsky
