#include "mark_clusters.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

namespace nightsky::report {

namespace {

constexpr std::size_t kLabelChars = 28;
constexpr double kCharPx = 6.2;  ///< average advance of the 11 px label font
constexpr double kLabelGapPx = 6.0;

/// At most kLabelChars characters (UTF-8 aware), an ellipsis when cut.
std::string short_label(const std::string& text) {
  std::size_t chars = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if ((static_cast<unsigned char>(text[i]) & 0xC0) == 0x80) continue;  // continuation byte
    if (++chars == kLabelChars) return text.substr(0, i) + "\u2026";
  }
  return text;
}

double label_px(const std::string& label) {
  std::size_t chars = 0;
  for (const char ch : label) chars += (static_cast<unsigned char>(ch) & 0xC0) != 0x80;
  return static_cast<double>(chars) * kCharPx;
}

}  // namespace

std::vector<MarkCluster> cluster_marks(const std::vector<ReportMark>& marks,
                                       const std::vector<double>& hours, svg::Range range,
                                       int data_width_px) {
  std::vector<MarkCluster> out;
  const std::size_t n = std::min(marks.size(), hours.size());
  if (n == 0) return out;
  const double span = range.hi - range.lo;
  const double px_per_h =
      span > 0.0 && data_width_px > 0 ? static_cast<double>(data_width_px) / span : 0.0;
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return hours[a] < hours[b]; });
  std::vector<std::size_t> first_of;  // per cluster: its first mark
  for (const std::size_t i : order) {
    if (!std::isfinite(hours[i])) continue;
    // Against the cluster's first mark, so a chain of close marks cannot grow one cluster
    // across the whole plot.
    if (!out.empty() && (hours[i] - out.back().x_h) * px_per_h < kMarkClusterPx) {
      ++out.back().count;
      continue;
    }
    out.push_back({hours[i], 1, {}, 0});
    first_of.push_back(i);
  }
  std::array<double, kMarkLabelRows> row_end_px;
  row_end_px.fill(-std::numeric_limits<double>::infinity());
  for (std::size_t c = 0; c < out.size(); ++c) {
    MarkCluster& m = out[c];
    m.label =
        m.count == 1 ? short_label(marks[first_of[c]].text) : std::to_string(m.count) + " marks";
    const double x = (m.x_h - range.lo) * px_per_h;
    int row = 0;
    for (int r = 0; r < kMarkLabelRows; ++r) {
      if (row_end_px[static_cast<std::size_t>(r)] + kLabelGapPx <= x) {
        row = r;
        break;
      }
      // None free: the row whose label ends first.
      if (row_end_px[static_cast<std::size_t>(r)] < row_end_px[static_cast<std::size_t>(row)])
        row = r;
    }
    m.row = row;
    row_end_px[static_cast<std::size_t>(row)] = x + 3.0 + label_px(m.label);
  }
  return out;
}

}  // namespace nightsky::report
