#include "report_classes.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <sstream>

namespace nightsky::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::array<const char*, 4> kClassKeys = {"temporal_noise", "pixel_spatial", "fov_spatial",
                                                   "slow"};
constexpr std::array<const char*, 4> kClassLabels = {"temporal noise", "pixel spatial",
                                                     "FOV spatial", "slow (thermal, drift)"};

double number(JsonView v) {
  return v.json().is_number() ? v.json().get<double>() : kNaN;
}

std::string cell(double v, int decimals) {
  return std::isfinite(v) ? svg::fixed(v, decimals) : std::string("n/a");
}

}  // namespace

ClassBounds class_bounds(const ReportData& d) {
  const JsonView c = JsonView(d.stats)["error_classes_arcsec"];
  return {number(c["tau_px_s"]), number(c["tau_fov_s"])};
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
  const double slope = number(
      JsonView(d.stats)["error_classes_arcsec"]["thermal"]
                       [kAxisNames[static_cast<std::size_t>(axis)]]["slope_arcsec_per_degC"]);
  if (!std::isfinite(slope) || samples.n < 2 || !xr.valid()) return;
  const std::vector<double> x = {xr.lo, xr.hi};
  const std::vector<double> y = {samples.mean_y + slope * (xr.lo - samples.mean_x),
                                 samples.mean_y + slope * (xr.hi - samples.mean_x)};
  p.polyline(x, y, "thermal-fit");
}

std::string error_classes_table(const ReportData& d) {
  const JsonView c = JsonView(d.stats)["error_classes_arcsec"];
  std::ostringstream o;
  o << "<table id=\"table-error-classes\"><caption>Error budget by time scale, 1&sigma; "
       "(arcsec; docs/method.md section 10)";
  if (c.json().is_object())
    o << ": &tau;<sub>px</sub> " << cell(number(c["tau_px_s"]), 2) << " s, &tau;<sub>fov</sub> "
      << cell(number(c["tau_fov_s"]), 0) << " s";
  o << "</caption>\n";
  if (!c.json().is_object()) {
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
  const JsonView ci = JsonView(d.stats)["error_classes_ci95_arcsec"];
  for (std::size_t a = 0; a < 3; ++a) {
    const JsonView ax = c[kAxisNames[a]];
    const double total = number(ax["total"]);
    o << "<tr id=\"classes-" << kAxisNames[a] << "\"><td class=\"l\">" << kAxisNames[a] << "</td>";
    std::array<double, 4> v{};
    std::array<bool, 4> insignificant{};
    for (std::size_t k = 0; k < kClassKeys.size(); ++k) {
      v[k] = number(ax[kClassKeys[k]]);
      const JsonView iv = ci[kAxisNames[a]][kClassKeys[k]];
      if (iv.json().is_object() && iv.json().value("significant", true) == false) {
        insignificant[k] = true;
        o << "<td class=\"insig\" title=\"not significant (the night's classes share a 5 % "
             "false-alarm level)\">&lt; "
          << cell(number(iv["upper_bound"]), 3) << "</td>";
      } else if (iv.json().is_object()) {
        o << "<td>" << cell(v[k], 3) << "<br><small>[" << cell(number(iv["ci95"][0]), 3) << ", "
          << cell(number(iv["ci95"][1]), 3) << "]</small></td>";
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
  o << "<tr><td class=\"l\" colspan=\"7\">[lo, hi]: the class's 95 % interval (the lower "
       "ends of the night's twelve share one 2.5 % tail); &lt; u: not significant (its interval "
       "holds zero), u its 95 % upper bound (docs/method.md section 10)</td></tr>\n";
  const JsonView reasons = c["reasons"];
  if (reasons.json().is_object())
    for (const auto& [key, why] : reasons.json().items())
      if (why.is_string())
        o << "<tr><td class=\"l\" colspan=\"7\">" << svg::escape(key)
          << " not published: " << svg::escape(why.get<std::string>()) << "</td></tr>\n";
  o << "<tr><td class=\"l\" colspan=\"7\">bias: not observable in a relative test (it is part "
       "of the fixed frame)</td></tr>\n";
  const JsonView t = c["thermal"];
  if (t.json().is_object()) {
    o << "<tr><th class=\"l\">thermal slope</th><th colspan=\"3\">arcsec per &deg;C [95 % "
         "interval]</th><th colspan=\"3\" class=\"l\">over "
      << cell(number(t["samples"]), 0) << " samples, temperature std "
      << cell(number(t["temperature_std_degC"]), 2) << " &deg;C</th></tr>\n";
    for (std::size_t a = 0; a < 3; ++a) {
      const JsonView ax = t[kAxisNames[a]];
      o << "<tr id=\"thermal-" << kAxisNames[a] << "\"><td class=\"l\">" << kAxisNames[a]
        << "</td><td colspan=\"3\">" << cell(number(ax["slope_arcsec_per_degC"]), 4) << " ["
        << cell(number(ax["ci95"][0]), 4) << ", " << cell(number(ax["ci95"][1]), 4)
        << "]</td><td colspan=\"3\" class=\"l\">n<sub>eff</sub> " << cell(number(ax["n_eff"]), 0)
        << "</td></tr>\n";
    }
  } else {
    o << "<tr><td class=\"l\" colspan=\"7\" id=\"thermal-none\">thermal slope: the capture has "
         "no detector temperatures (hardware telemetry not selected)</td></tr>\n";
  }
  o << "</table>\n";
  return o.str();
}

}  // namespace nightsky::report
