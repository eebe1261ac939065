// A night split into two sessions, for the tests: a capture's records cut before a request (a tx
// record), as a daemon restart or `new_session` between two polls leaves them. Each half keeps the
// capture's header lines.
#pragma once

#include <cstddef>
#include <fstream>
#include <string>
#include <vector>

namespace nightsky::test {

struct CaptureHalves {
  std::string header;          ///< the `#` lines
  std::string first, second;   ///< the records before and from the cut
  std::string first_t, cut_t;  ///< time tags of the first record and of the cut's request
};

/// Cuts at the first request at or after `fraction` of the records.
inline CaptureHalves cut_capture(const std::string& path, double fraction = 0.5) {
  CaptureHalves h;
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> records;
  while (std::getline(in, line)) {
    if (line.rfind('#', 0) == 0)
      h.header += line + "\n";
    else
      records.push_back(line + "\n");
  }
  if (records.empty()) return h;
  std::size_t cut = static_cast<std::size_t>(fraction * static_cast<double>(records.size()));
  while (cut < records.size() && records[cut].find(" tx ") == std::string::npos) ++cut;
  for (std::size_t i = 0; i < records.size(); ++i) (i < cut ? h.first : h.second) += records[i];
  const auto tag = [](const std::string& r) { return r.substr(0, r.find(' ')); };
  h.first_t = tag(records.front());
  h.cut_t = cut < records.size() ? tag(records[cut]) : std::string();
  return h;
}

}  // namespace nightsky::test
