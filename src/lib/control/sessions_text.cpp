#include "nightsky/control/sessions_text.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/core/utf8.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <vector>

namespace nightsky::ctl {

namespace {

std::string field(const nlohmann::json& row, const char* key) {
  const auto it = row.find(key);
  if (it == row.end() || it->is_null()) return "-";
  if (it->is_string()) return it->get<std::string>();
  return json_text(*it);
}

std::string hours(const nlohmann::json& row) {
  const auto it = row.find("span_s");
  if (it == row.end() || !it->is_number()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", it->get<double>() / 3600.0);
  return buf;
}

std::string mib(const nlohmann::json& row) {
  const auto it = row.find("capture_bytes");
  if (it == row.end() || !it->is_number()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MiB", it->get<double>() / (1024.0 * 1024.0));
  return buf;
}

}  // namespace

std::string format_sessions_text(const nlohmann::json& reply) {
  const auto it = reply.find("sessions");
  if (it == reply.end() || !it->is_array()) return "no sessions in the reply\n";
  constexpr std::size_t kCols = 9;
  using Row = std::array<std::string, kCols>;
  std::vector<Row> rows = {{"", "session", "first sample", "last sample", "span h", "accepted",
                            "rejected", "verdict", "capture"}};
  for (const auto& r : *it) {
    if (!r.is_object()) continue;
    std::string capture = field(r, "capture");
    if (capture != "-" && !capture.empty()) capture += " (" + mib(r) + ")";
    if (r.contains("stats_error")) capture += "  [" + field(r, "stats_error") + "]";
    rows.push_back({r.value("current", false) ? "*" : "", field(r, "id"), field(r, "first_utc"),
                    field(r, "last_utc"), hours(r), field(r, "accepted"), field(r, "rejected"),
                    field(r, "verdict"), capture});
  }
  std::array<std::size_t, kCols> width{};
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < kCols; ++c) width[c] = std::max(width[c], row[c].size());
  }
  std::string s;
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t c = 0; c < kCols; ++c) {
      line += row[c];
      if (c + 1 < kCols) line.append(width[c] - row[c].size() + 2, ' ');
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    s += line + "\n";
  }
  if (rows.size() == 1) s += "(no sessions)\n";
  return sanitize_utf8(s);  // ids, paths and errors are bytes from the daemon's disk
}

}  // namespace nightsky::ctl
