// Operator marks on a time plot, legible when close together: marks closer than a few pixels
// become one line labelled "N marks", and labels that would overlap go on lower rows. Private to
// the report (report_figures.cpp draws what this returns).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "nightsky/report/report.hpp"
#include "nightsky/report/svg_plot.hpp"

namespace nightsky::report {

struct MarkCluster {
  double x_h = 0.0;       ///< where the line is drawn: the first mark of the cluster, hours
  std::size_t count = 0;  ///< marks in the cluster
  std::string label;      ///< the mark's text (shortened), or "N marks"
  int row = 0;            ///< label row, 0 = top
};

inline constexpr double kMarkClusterPx = 4.0;  ///< marks closer than this share a line
inline constexpr int kMarkLabelRows = 3;

/// `hours[i]` is marks[i]'s time on a linear axis `range` drawn `data_width_px` wide.
std::vector<MarkCluster> cluster_marks(const std::vector<ReportMark>& marks,
                                       const std::vector<double>& hours, svg::Range range,
                                       int data_width_px);

}  // namespace nightsky::report
