#include "report_classes.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

namespace nightsky::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::array<const char*, 4> kClassKeys = {"temporal_noise", "pixel_spatial", "fov_spatial",
                                                   "slow"};
constexpr std::array<const char*, 4> kClassLabels = {"temporal noise", "pixel spatial",
                                                     "FOV spatial", "slow (thermal, drift)"};

/// Class k (kClassKeys' order) of an axis's budget and of its intervals.
const std::optional<double>& class_std(const StatsClassesAxis& a, std::size_t k) {
  return k == 0 ? a.temporal_noise : k == 1 ? a.pixel_spatial : k == 2 ? a.fov_spatial : a.slow;
}
const std::optional<StatsClassInterval>& class_interval(const StatsClassesCiAxis& a,
                                                        std::size_t k) {
  return k == 0 ? a.temporal_noise : k == 1 ? a.pixel_spatial : k == 2 ? a.fov_spatial : a.slow;
}

double value_or_nan(const std::optional<double>& v) {
  return v.value_or(kNaN);
}

std::string cell(double v, int decimals) {
  return std::isfinite(v) ? svg::fixed(v, decimals) : std::string("n/a");
}

}  // namespace

ClassBounds class_bounds(const ReportData& d) {
  const std::optional<StatsErrorClasses>& c = d.stats.error_classes_arcsec;
  if (!c) return {kNaN, kNaN};
  return {c->tau_px_s, c->tau_fov_s};
}

svg::Range with_class_bounds(svg::Range tau_s, const ReportData& d) {
  const ClassBounds b = class_bounds(d);
  for (double t : {b.tau_px_s, b.tau_fov_s})
    if (std::isfinite(t) && t > 0.0) tau_s = svg::merge(tau_s, {t, t});
  return tau_s;
}

void mark_class_bounds(svg::Plot& p, const ReportData& d) {
  const ClassBounds b = class_bounds(d);
  if (std::isfinite(b.tau_px_s) && b.tau_px_s > 0.0)
    p.vline(b.tau_px_s, "class-bound", "\u03c4px " + svg::fixed(b.tau_px_s, 2) + " s");
  if (std::isfinite(b.tau_fov_s) && b.tau_fov_s > 0.0)
    p.vline(b.tau_fov_s, "class-bound", "\u03c4fov " + svg::fixed(b.tau_fov_s, 0) + " s");
}

void draw_thermal_fit(svg::Plot& p, const ReportData& d, int axis, const RunningLine& samples,
                      svg::Range xr) {
  const std::optional<StatsErrorClasses>& c = d.stats.error_classes_arcsec;
  const double slope =
      c && c->thermal ? (*c->thermal)[static_cast<std::size_t>(axis)].slope_arcsec_per_degC : kNaN;
  if (!std::isfinite(slope) || samples.n < 2 || !xr.valid()) return;
  const std::vector<double> x = {xr.lo, xr.hi};
  const std::vector<double> y = {samples.mean_y + slope * (xr.lo - samples.mean_x),
                                 samples.mean_y + slope * (xr.hi - samples.mean_x)};
  p.polyline(x, y, "thermal-fit");
}

namespace {

/// The rows of the thermal slope (docs/method.md section 10), or why there is none.
void thermal_rows(std::ostringstream& o, const std::optional<StatsThermal>& t) {
  if (!t) {
    o << "<tr><td class=\"l\" colspan=\"7\" id=\"thermal-none\">thermal slope: the capture has "
         "no detector temperatures (hardware telemetry not selected)</td></tr>\n";
    return;
  }
  o << "<tr><th class=\"l\">thermal slope</th><th colspan=\"3\">arcsec per &deg;C [95 % "
       "interval]</th><th colspan=\"3\" class=\"l\">over "
    << cell(static_cast<double>(t->samples), 0) << " samples, temperature std "
    << cell(value_or_nan(t->temperature_std_degC), 2) << " &deg;C</th></tr>\n";
  for (std::size_t a = 0; a < 3; ++a) {
    const StatsThermalAxis& ax = (*t)[a];
    o << "<tr id=\"thermal-" << kAxisNames[a] << "\"><td class=\"l\">" << kAxisNames[a]
      << "</td><td colspan=\"3\">" << cell(ax.slope_arcsec_per_degC, 4) << " ["
      << cell(ax.ci95[0], 4) << ", " << cell(ax.ci95[1], 4)
      << "]</td><td colspan=\"3\" class=\"l\">n<sub>eff</sub> " << cell(value_or_nan(ax.n_eff), 0)
      << "</td></tr>\n";
  }
}

/// One axis's row: each class's std (with its interval, or "< upper bound" when not
/// significant), the total, and the stacked bar of the variance shares.
void class_row(std::ostringstream& o, std::size_t a, const StatsClassesAxis& ax,
               const StatsClassesCiAxis* ci) {
  const double total = ax.total;
  o << "<tr id=\"classes-" << kAxisNames[a] << "\"><td class=\"l\">" << kAxisNames[a] << "</td>";
  std::array<double, 4> v{};
  std::array<bool, 4> insignificant{};
  for (std::size_t k = 0; k < kClassKeys.size(); ++k) {
    v[k] = value_or_nan(class_std(ax, k));
    const StatsClassInterval* iv =
        ci && class_interval(*ci, k) ? &*class_interval(*ci, k) : nullptr;
    if (iv && !iv->significant) {
      insignificant[k] = true;
      o << "<td class=\"insig\" title=\"not significant (the night's classes share a 5 % "
           "false-alarm level)\">&lt; "
        << cell(value_or_nan(iv->upper_bound), 3) << "</td>";
    } else if (iv) {
      o << "<td>" << cell(v[k], 3) << "<br><small>[" << cell(iv->ci95[0], 3) << ", "
        << cell(iv->ci95[1], 3) << "]</small></td>";
    } else {
      o << "<td>" << cell(v[k], 3) << "</td>";
    }
  }
  o << "<td>" << cell(total, 3) << "</td><td class=\"l\"><div class=\"stack\">";
  // Widths are variance shares: the classes' variances add up to the total's.
  if (std::isfinite(total) && total > 0.0) {
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (!std::isfinite(v[k])) continue;
      const double share = 100.0 * v[k] * v[k] / (total * total);
      o << "<span class=\"cls-" << k << (insignificant[k] ? " insig" : "")
        << "\" style=\"width:" << svg::fixed(share, 1) << "%\" title=\"" << kClassLabels[k] << " "
        << svg::fixed(share, 1) << " %" << (insignificant[k] ? ", not significant" : "")
        << "\"></span>";
    }
  }
  o << "</div></td></tr>\n";
}

}  // namespace

std::string error_classes_table(const ReportData& d) {
  const std::optional<StatsErrorClasses>& c = d.stats.error_classes_arcsec;
  std::ostringstream o;
  o << "<table id=\"table-error-classes\"><caption>Error budget by time scale, 1&sigma; "
       "(arcsec; docs/method.md section 10)";
  if (c)
    o << ": &tau;<sub>px</sub> " << cell(c->tau_px_s, 2) << " s, &tau;<sub>fov</sub> "
      << cell(c->tau_fov_s, 0) << " s";
  o << "</caption>\n";
  if (!c) {
    o << "<tr><td class=\"l\" id=\"classes-none\">fewer than 3 accepted samples: no budget"
         "</td></tr>\n</table>\n";
    return o.str();
  }
  o << "<tr><th class=\"l\">axis</th>";
  for (std::size_t k = 0; k < kClassLabels.size(); ++k)
    o << "<th><span class=\"swatch cls-" << k << "\"></span>" << kClassLabels[k] << "</th>";
  o << "<th>total</th><th class=\"l\">share of the variance</th></tr>\n";
  // The classes' 95 % intervals: a class whose interval holds zero is "< upper bound", never a
  // bare number, and its bar segment is marked (hatched) as not significant.
  const std::optional<StatsErrorClassesCi>& ci = d.stats.error_classes_ci95_arcsec;
  for (std::size_t a = 0; a < 3; ++a) class_row(o, a, (*c)[a], ci ? &(*ci)[a] : nullptr);
  o << "<tr><td class=\"l\" colspan=\"7\">[lo, hi]: the class's 95 % interval (the lower "
       "ends of the night's twelve share one 2.5 % tail); &lt; u: not significant (its interval "
       "holds zero), u its 95 % upper bound (docs/method.md section 10)</td></tr>\n";
  for (const auto& [key, why] : c->reasons)
    o << "<tr><td class=\"l\" colspan=\"7\">" << svg::escape(key)
      << " not published: " << svg::escape(why) << "</td></tr>\n";
  o << "<tr><td class=\"l\" colspan=\"7\">bias: not observable in a relative test (it is part "
       "of the fixed frame)</td></tr>\n";
  thermal_rows(o, c->thermal);
  o << "</table>\n";
  return o.str();
}

}  // namespace nightsky::report
