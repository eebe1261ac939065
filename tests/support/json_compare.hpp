// Recursive comparison of two JSON documents: same keys, same strings and integers, floating
// numbers within a relative tolerance. Returns the first difference as a path, or "".
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

namespace nightsky::test {

inline std::string json_diff(const nlohmann::json& a, const nlohmann::json& b, double rel_tol,
                             double abs_tol, const std::string& path = "$") {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    if (std::abs(x - y) <= rel_tol * std::max(std::abs(x), std::abs(y)) + abs_tol) return "";
    return path + ": " + a.dump() + " vs " + b.dump();
  }
  if (a.type() != b.type()) return path + ": type " + a.type_name() + " vs " + b.type_name();
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (!b.contains(it.key())) return path + "." + it.key() + ": missing on the right";
      auto d = json_diff(it.value(), b[it.key()], rel_tol, abs_tol, path + "." + it.key());
      if (!d.empty()) return d;
    }
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key())) return path + "." + it.key() + ": missing on the left";
    return "";
  }
  if (a.is_array()) {
    if (a.size() != b.size()) return path + ": array sizes differ";
    for (std::size_t i = 0; i < a.size(); ++i) {
      auto d = json_diff(a[i], b[i], rel_tol, abs_tol, path + "[" + std::to_string(i) + "]");
      if (!d.empty()) return d;
    }
    return "";
  }
  return a == b ? "" : path + ": " + a.dump() + " vs " + b.dump();
}

}  // namespace nightsky::test
