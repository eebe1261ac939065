// The report's view of the error budget by time scale (docs/method.md section 10, docs/report.md):
// the per-axis table with its stacked bars of variance shares, the tau_px / tau_fov boundaries on
// the Allan deviation plot, and the thermal slope's fitted line on the error-vs-temperature plots.
// Everything is read from the stats document (error_classes_arcsec), so the report shows the
// published numbers.
#pragma once

#include <string>

#include "nightsky/estimator/series_stats.hpp"
#include "report_figures.hpp"

namespace nightsky::report {

/// <table id="table-error-classes">: per axis the std of each class, the total, a stacked bar of
/// the variance shares, and the thermal slope with its 95 % interval (or why there is none).
std::string error_classes_table(const ReportData& d);

/// tau_px and tau_fov of the night (stats document), NaN when not published.
struct ClassBounds {
  double tau_px_s;
  double tau_fov_s;
};
ClassBounds class_bounds(const ReportData& d);

/// The averaging-time range of the Allan plot widened to show the class boundaries.
svg::Range with_class_bounds(svg::Range tau_s, const ReportData& d);

/// Vertical lines at tau_px and tau_fov on the Allan deviation plot (class "class-bound").
void mark_class_bounds(svg::Plot& p, const ReportData& d);

/// The published thermal slope of `axis` as a line through the plotted samples' means (class
/// "thermal-fit"), over the temperature range xr; nothing when no slope is published.
void draw_thermal_fit(svg::Plot& p, const ReportData& d, int axis, const RunningLine& samples,
                      svg::Range xr);

}  // namespace nightsky::report
