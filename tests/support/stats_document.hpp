// A whole stats document for the tests of its readers: the committed night's
// (tests/data/night-faults.expected.json) with the values a test sets.
#pragma once

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace nightsky::test {

/// The committed night's stats document.
inline nlohmann::json committed_stats_document() {
  std::ifstream f(std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.expected.json");
  return nlohmann::json::parse(f);
}

/// The committed document with these samples (the other rejection reasons 0), span and verdict.
inline nlohmann::json stats_document(std::uint64_t accepted, const nlohmann::json& rejected,
                                     const nlohmann::json& first_utc,
                                     const nlohmann::json& last_utc, const nlohmann::json& span_s,
                                     const std::string& verdict) {
  nlohmann::json d = committed_stats_document();
  d["samples"]["accepted"] = accepted;
  for (auto& [k, v] : d["samples"]["rejected"].items()) v = rejected.value(k, 0);
  d["first_utc"] = first_utc;
  d["last_utc"] = last_utc;
  d["span_s"] = span_s;
  d["verdict"]["result"] = verdict;
  return d;
}

}  // namespace nightsky::test
