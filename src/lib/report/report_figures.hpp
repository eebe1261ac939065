// The report's figures, one function each (report.hpp, docs/report.md). Private to the report:
// report_html.cpp lays them out; each returns the <svg> markup (or a note when there is no data).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "nightsky/report/report.hpp"
#include "nightsky/report/svg_plot.hpp"

namespace nightsky::report {

/// Mean and standard deviation (N-1) of the finite values; NaN when there are too few (mean:
/// none, std: fewer than 2).
/// An Allan result's points that have a 95 % interval, per axis (allan.hpp: a point without one
/// has too few degrees of freedom and is not drawn). The night's page and the joint page.
struct AllanPoints {
  std::array<std::vector<double>, 3> tau, adev, lo, hi;
};
AllanPoints allan_points(const AllanResult& a);

struct MeanStd {
  double mean;
  double std;
  std::size_t n;
};
MeanStd mean_std(const std::vector<double>& v);

/// What every figure needs: the data, the layout and the time axis of the night.
struct FigureContext {
  const ReportData& data;
  int width_px;                        ///< a full-width plot
  int third_px;                        ///< one of three plots side by side
  std::vector<double> hours;           ///< accepted samples: hours since 00:00 UTC of day 1
  svg::Range hours_range;              ///< the whole capture (every request), hours
  double hours_gap;                    ///< a gap on the time axis, hours (kGapPeriods)
  std::array<MeanStd, 3> error_stats;  ///< of data.error_arcsec (computed once)
  std::array<MeanStd, 3> dec_stats;    ///< of data.dec_dev_arcsec

  FigureContext(const ReportData& d, int width);
  double to_hours(double t_s) const { return data.day_offset_h + t_s / 3600.0; }
};

inline constexpr std::array<const char*, 3> kAxisNames = {"x", "y", "z"};

std::string error_vs_time(const FigureContext& c, int axis);         ///< plot-error-{x,y,z}
std::string declination_vs_time(const FigureContext& c, int axis);   ///< plot-dec-{x,y,z}
std::string earth_rate_residual(const FigureContext& c);             ///< plot-earth-rate
std::string histogram(const FigureContext& c, int axis);             ///< plot-hist-{x,y,z}
std::string rolling_sigma(const FigureContext& c);                   ///< plot-rolling-sigma
std::string allan_deviation(const FigureContext& c);                 ///< plot-allan
std::string error_vs_temperature(const FigureContext& c, int axis);  ///< plot-temp-{x,y,z}
std::string temperature_vs_time(const FigureContext& c);             ///< plot-temp-time
std::string rejections_vs_time(const FigureContext& c);              ///< plot-rejections

/// The rolling-window length the rolling-sigma figure uses for this night, seconds.
double rolling_window_s(const ReportData& d);

}  // namespace nightsky::report
