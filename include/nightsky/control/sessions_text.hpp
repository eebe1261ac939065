// `nightskyctl sessions` for a person: one line per night from the daemon's sessions reply
// ({"class":"sessions","sessions":[row...]}, daemon/session_catalog.hpp). Pure.
#pragma once

#include "nightsky/control/layer.hpp"

#include <string>

#include <nlohmann/json.hpp>

namespace nightsky::ctl {

/// A header and one aligned line per session: "*" for the current one, id, first..last sample
/// (UTC), span (h), accepted, rejected, verdict, capture file and size; "-" where unknown.
std::string format_sessions_text(const nlohmann::json& reply);

}  // namespace nightsky::ctl
