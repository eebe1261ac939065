#include "nightsky/daemon/session_catalog.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "nightsky/capture/session_capture.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

namespace fs = std::filesystem;

std::vector<SessionEntry> scan_sessions(const std::string& state_dir) {
  std::vector<SessionEntry> out;
  std::error_code ec;
  std::string current;
  if (const auto target = fs::canonical(state_dir + "/current", ec); !ec) {
    current = target.filename().string();
  }
  for (fs::directory_iterator it(state_dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code e2;
    if (it->is_symlink(e2) || !it->is_directory(e2)) continue;
    SessionEntry s;
    s.id = it->path().filename().string();
    s.path = it->path().string();
    const auto file = [&](const char* name, std::uint64_t* bytes) {
      std::error_code e3;
      const fs::path p = it->path() / name;
      if (!fs::is_regular_file(p, e3)) return false;
      if (bytes) *bytes = fs::file_size(p, e3);
      return true;
    };
    std::uint64_t plain_bytes = 0, zst_bytes = 0;
    s.has_capture = file(kSessionCaptureName, &plain_bytes);
    s.has_archive = file(kSessionArchiveName, &zst_bytes);
    s.has_partial_tmp = file("capture.zst.tmp", nullptr);
    const bool has_stats = file("stats.json", nullptr);
    if (!s.has_capture && !s.has_archive && !has_stats) continue;
    s.capture_bytes = s.has_capture ? plain_bytes : zst_bytes;
    s.current = s.id == current;
    out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end(),
            [](const SessionEntry& a, const SessionEntry& b) { return a.id < b.id; });
  return out;
}

std::vector<SessionEntry> sessions_to_archive(const std::vector<SessionEntry>& sessions) {
  std::vector<SessionEntry> out;
  for (const auto& s : sessions) {
    if (!s.current && s.has_capture) out.push_back(s);
  }
  return out;
}

nlohmann::json session_row(const SessionEntry& s, const std::optional<nlohmann::json>& stats,
                           const std::string& stats_error) {
  using nlohmann::json;
  json row = {{"id", s.id},
              {"current", s.current},
              {"capture", s.has_capture   ? kSessionCaptureName
                          : s.has_archive ? kSessionArchiveName
                                          : ""},
              {"capture_bytes", s.capture_bytes},
              {"archived", s.has_archive && !s.has_capture}};
  // Read as the typed document; one that is not one is named, its figures null ({}: none yet).
  std::optional<StatsSnapshot> doc;
  std::string error = stats_error;
  if (stats && stats->is_object() && !stats->empty()) {
    try {
      doc = stats_from_json(*stats);
    } catch (const StatsDocumentError& e) {
      if (error.empty()) error = e.what();
    }
  }
  const auto or_null = [](const auto& v) { return v ? json(*v) : json(nullptr); };
  row["first_utc"] = doc ? or_null(doc->first_utc) : json(nullptr);
  row["last_utc"] = doc ? or_null(doc->last_utc) : json(nullptr);
  row["span_s"] = doc ? or_null(doc->span_s) : json(nullptr);
  row["accepted"] = doc ? json(doc->samples.accepted) : json(nullptr);
  row["rejected"] = doc ? json(doc->samples.rejected.total()) : json(nullptr);
  row["verdict"] = doc && doc->verdict ? json(doc->verdict->result) : json(nullptr);
  if (!error.empty()) row["stats_error"] = error;
  return row;
}

nlohmann::json sessions_document(const std::vector<SessionEntry>& sessions,
                                 const nlohmann::json& live_stats) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& s : sessions) {
    if (s.current) {
      rows.push_back(session_row(s, live_stats));
      continue;
    }
    std::ifstream f(s.path + "/stats.json");
    if (!f) {
      rows.push_back(session_row(s, std::nullopt, "no stats.json"));
      continue;
    }
    std::stringstream ss;
    ss << f.rdbuf();
    auto j = nlohmann::json::parse(ss.str(), nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      rows.push_back(session_row(s, std::nullopt, "stats.json is not a JSON object"));
      continue;
    }
    rows.push_back(session_row(s, j));
  }
  return rows;
}

}  // namespace nightsky
