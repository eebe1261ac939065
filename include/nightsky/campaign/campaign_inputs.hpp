// The nights of a campaign (docs/campaign-json.md): the command line's captures (plain or .zst)
// and session directories grouped by session. nightskyd records one session per night in
// `<state>/<session-id>/capture` (or `capture.zst` once archived) and writes the session's id in
// its session events; captures with the same id are one night (a night split over files),
// replayed in time order; different ids are different nights. A capture without an id takes the
// name of its session directory (`.../<id>/capture`), else its own path.
#pragma once

#include "nightsky/campaign/layer.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace nightsky {

/// One night to replay, or one that cannot be (error set).
struct CampaignNightInput {
  std::string session;                     ///< the session id (or the directory / file name)
  std::vector<std::string> captures;       ///< in time order
  std::optional<std::int64_t> first_t_ns;  ///< time tag of its first record (ordering)
  std::string error;                       ///< non-empty: the night cannot be analysed, and why
  int exit_code = 0;                       ///< with error: kExitNoInput, kExitDataErr or kExitIoErr
};

/// Groups `inputs` (capture files, session directories, or state directories holding session
/// directories) into nights, ordered by their first record's time; nights whose time is unknown
/// (an input missing or unreadable from its first line) follow, in command-line order. Reads
/// each capture's first records only (up to its first tx/rx record), so not standard input.
std::vector<CampaignNightInput> group_campaign_inputs(const std::vector<std::string>& inputs);

}  // namespace nightsky
