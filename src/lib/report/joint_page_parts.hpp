// The parts the joint page (joint_html.cpp) and the joint campaign page
// (joint_campaign_html.cpp) share: the cells of a hat figure and of a verdict, and the plot of
// std figures with their 95 % intervals (or upper bounds) against the specification.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace nightsky::joint_page {

/// What both joint pages add to the report's style sheet: a figure cell's value in bold.
inline constexpr std::string_view kBoldValueCss = "td .v{font-weight:bold}";

/// j[key], or null (j not an object, or without key).
const nlohmann::json& at(const nlohmann::json& j, const char* key);
/// The number with `decimals`, or "n/a".
std::string num(const nlohmann::json& v, int decimals = 3);
/// A cell: "s [lo, hi]" or "&lt; u" (an upper bound) of a hat block (std, std_ci95,
/// upper_bound, limited_by: docs/joint-json-extensions.md), the first number carrying `id`.
std::string figure_cell(const nlohmann::json& h, const std::string& id);
/// A verdict block's result, classed pass / fail / na.
std::string verdict_cell(const nlohmann::json& v, const std::string& id);
/// The result of one axis of a verdict block ("none" when absent).
std::string axis_result(const nlohmann::json& v, const char* axis);
/// pass, fail or na (the cell's class).
const char* result_class(const std::string& r);

/// One position of the std plot: a tick label, the single-tracker figure drawn left (std and
/// std_ci95) and the hat figure drawn right (std and std_ci95, or upper_bound: a bar from 0);
/// either may be null. `gap_before` widens the space before it (a new tracker or night).
struct StdGroup {
  std::string label;
  const nlohmann::json* single = nullptr;
  const nlohmann::json* hat = nullptr;
  double gap_before = 0.0;
};

struct StdPlotLabels {
  std::string x = "tracker, axis";
  std::string single = "single tracker (95 %)";
  std::string hat = "own noise (95 %)";
  std::string bound = "own: upper bound";
};

/// The plot <svg id=id>; spec <= 0: no specification line.
std::string std_plot(const std::string& id, const std::string& title,
                     const std::vector<StdGroup>& groups, double spec, int width,
                     const StdPlotLabels& labels = {});

}  // namespace nightsky::joint_page
