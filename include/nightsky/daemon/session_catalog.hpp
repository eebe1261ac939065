// The nights under a state directory, as nightskyd lists them (`nightskyctl sessions`) and as it
// finds the finished ones to archive at start-up. Cheap: each session is described by its
// stats.json (rewritten every daemon.stats_interval_s and once more when the session closes) and
// the names of its files; no capture is read.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace nightsky {

struct SessionEntry {
  std::string id;    ///< the directory's name (its UTC start, session.hpp)
  std::string path;  ///< state_dir/id
  bool current = false;
  bool has_capture = false;         ///< `capture` (plain)
  bool has_archive = false;         ///< `capture.zst`
  bool has_partial_tmp = false;     ///< `capture.zst.tmp`: an interrupted archive, never complete
  std::uint64_t capture_bytes = 0;  ///< of the file a reader takes (session_capture.hpp)
};

/// The session directories of `state_dir` (directories holding a capture, an archive or a
/// stats.json; `current` is the one the `current` link names), by name (= by start time).
std::vector<SessionEntry> scan_sessions(const std::string& state_dir);

/// Sessions to archive: not current, with a plain `capture` (also those with both files: an
/// archive interrupted after its rename).
std::vector<SessionEntry> sessions_to_archive(const std::vector<SessionEntry>& sessions);

/// One row of `nightskyctl sessions`: id, current, first/last sample time and span, samples
/// accepted and rejected, verdict (from `stats`, a stats document: stats.json or the live one;
/// null fields when it is missing or unreadable, with "stats_error"), the capture file and size.
nlohmann::json session_row(const SessionEntry& s, const std::optional<nlohmann::json>& stats,
                           const std::string& stats_error = {});

/// session_row of each session, reading each stats.json (the current one's from `live_stats`).
nlohmann::json sessions_document(const std::vector<SessionEntry>& sessions,
                                 const nlohmann::json& live_stats);

}  // namespace nightsky
