#include "report_figures.hpp"

#include "mark_clusters.hpp"
#include "report_classes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "nightsky/core/units.hpp"
#include "nightsky/estimator/series_stats.hpp"  // RunningLine

namespace nightsky::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kTimePlotHeight = 270;
constexpr int kSmallPlotHeight = 280;
constexpr std::array<const char*, 3> kAxisUpper = {"X", "Y", "Z"};
constexpr std::array<const char*, 3> kAxisRole = {"cross-boresight", "cross-boresight",
                                                  "about the boresight"};

std::string axis_class(const char* base, int axis) {
  return std::string(base) + " c-" + kAxisNames[static_cast<std::size_t>(axis)];
}

std::string arcsec(double v, int decimals = 2) {
  return std::isfinite(v) ? svg::fixed(v, decimals) + "\u2033" : std::string("n/a");
}

/// "10 min", "1.5 min", "20 s".
std::string duration_label(double s) {
  if (s >= 120.0) return svg::fixed(s / 60.0, std::fmod(s, 60.0) == 0.0 ? 0 : 1) + " min";
  return svg::fixed(s, std::fmod(s, 1.0) == 0.0 ? 0 : 1) + " s";
}

std::string sci(double v, const char* f = "%.6e") {
  if (!std::isfinite(v)) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

double spec_1sigma(const ReportData& d, int axis) {
  return axis == 2 ? d.config.spec.boresight_1sigma_arcsec
                   : d.config.spec.cross_boresight_1sigma_arcsec;
}

/// A plot over the night's time axis (UTC).
svg::Plot time_plot(const FigureContext& c, std::string id, int height) {
  svg::Plot p(std::move(id), c.width_px, height);
  p.set_x({c.hours_range, svg::Scale::linear, "time (UTC)", svg::hour_ticks(c.hours_range)});
  return p;
}

void draw_gaps(svg::Plot& p, const FigureContext& c) {
  for (const ReportGap& g : c.data.gaps) p.vband(c.to_hours(g.begin_s), c.to_hours(g.end_s), "gap");
}

/// Operator marks: close ones as one labelled line, labels on rows so they do not overlap.
void draw_marks(svg::Plot& p, const FigureContext& c) {
  std::vector<double> hours;
  hours.reserve(c.data.marks.size());
  for (const ReportMark& m : c.data.marks) hours.push_back(c.to_hours(m.t_s));
  for (const MarkCluster& m : cluster_marks(c.data.marks, hours, c.hours_range, p.data_width_px()))
    p.vline(m.x_h, "mark", m.label, m.row);
}

/// Reconnects and operator marks, on top of the data.
void draw_events(svg::Plot& p, const FigureContext& c) {
  for (double t : c.data.reconnect_t_s) p.vline(c.to_hours(t), "reconnect");
  draw_marks(p, c);
}

std::vector<svg::LegendEntry> with_events(std::vector<svg::LegendEntry> e, const FigureContext& c) {
  if (!c.data.gaps.empty()) e.push_back({"gap", "gap", svg::LegendEntry::Kind::area});
  if (!c.data.reconnect_t_s.empty())
    e.push_back({"reconnect", "reconnect", svg::LegendEntry::Kind::dashed});
  if (!c.data.marks.empty()) e.push_back({"mark", "mark", svg::LegendEntry::Kind::dashed});
  return e;
}

svg::Range log_range(svg::Range r, double factor) {
  if (!(r.lo > 0.0) || !std::isfinite(r.hi)) return {0.1, 10.0};
  if (r.hi <= r.lo) return {r.lo / 10.0, r.lo * 10.0};
  return {r.lo / factor, r.hi * factor};
}

}  // namespace

FigureContext::FigureContext(const ReportData& d, int width)
    : data(d), width_px(width), third_px(width / 3 - 8) {
  hours.reserve(d.t_s.size());
  for (double t : d.t_s) hours.push_back(to_hours(t));
  // The whole capture: accepted samples and every rejected request.
  svg::Range r = svg::finite_range(d.t_s);
  for (const ReportRejection& x : d.rejections) r = svg::merge(r, {x.t_s, x.t_s});
  r = svg::merge(r, svg::finite_range(d.outlier_t_s));
  if (!std::isfinite(r.lo) || r.hi < r.lo) r = {0.0, 0.0};
  if (r.hi - r.lo < 60.0) r.hi = r.lo + 60.0;  // less than a minute: a minute's axis
  hours_range = {to_hours(r.lo), to_hours(r.hi)};
  hours_gap = d.period_s > 0.0 ? ReportData::kGapPeriods * d.period_s / 3600.0
                               : std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < 3; ++a) {
    error_stats[a] = mean_std(d.error_arcsec[a]);
    dec_stats[a] = mean_std(d.dec_dev_arcsec[a]);
  }
}

MeanStd mean_std(const std::vector<double>& v) {
  // Two passes (mean, then squared deviations): exact to rounding, and no division per sample.
  double sum = 0.0;
  std::size_t n = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    sum += x;
    ++n;
  }
  if (n == 0) return {kNaN, kNaN, 0};
  const double mean = sum / static_cast<double>(n);
  double ss = 0.0;
  for (double x : v)
    if (std::isfinite(x)) ss += (x - mean) * (x - mean);
  return {mean, n > 1 ? std::sqrt(ss / static_cast<double>(n - 1)) : kNaN, n};
}

std::string error_vs_time(const FigureContext& c, int axis) {
  const auto k = static_cast<std::size_t>(axis);
  const std::vector<double>& e = c.data.error_arcsec[k];
  const MeanStd& ms = c.error_stats[k];
  const double spec = spec_1sigma(c.data, axis);
  svg::Plot p = time_plot(c, std::string("plot-error-") + kAxisNames[k], kTimePlotHeight);
  svg::Range yr = svg::finite_range(e);
  if (std::isfinite(ms.std)) {
    yr = svg::merge(yr, {ms.mean - 3.3 * ms.std, ms.mean + 3.3 * ms.std});
    yr = svg::merge(yr, {ms.mean - 3.0 * spec, ms.mean + 3.0 * spec});
  }
  p.set_y({svg::padded(yr, 0.04),
           svg::Scale::linear,
           std::string("error about ") + kAxisUpper[k] + " (arcsec)",
           {}});
  p.set_title(std::string(kAxisUpper[k]) + " error (" + kAxisRole[k] + ") vs time:  \u03c3 " +
              arcsec(ms.std) + ",  3\u03c3 " + arcsec(3.0 * ms.std) + ",  spec 1\u03c3 " +
              arcsec(spec));
  if (std::isfinite(ms.std)) p.hband(ms.mean - 3.0 * ms.std, ms.mean + 3.0 * ms.std, "band3s");
  draw_gaps(p, c);
  p.envelope(svg::decimate_minmax(c.hours, e, c.hours_range, p.data_width_px(), c.hours_gap),
             axis_class("env", axis));
  if (std::isfinite(ms.std)) {
    // The band's edges on top of the data, where the envelope would hide the band itself.
    p.hline(ms.mean, "meanline");
    p.hline(ms.mean - 3.0 * ms.std, "sigma3");
    p.hline(ms.mean + 3.0 * ms.std, "sigma3");
    p.hline(ms.mean - 3.0 * spec, "spec");
    p.hline(ms.mean + 3.0 * spec, "spec");
  }
  draw_events(p, c);
  if (ms.n == 0) p.message("no accepted samples");
  p.set_legend(with_events(
      {{axis_class("env", axis), "min/max per pixel column", svg::LegendEntry::Kind::area},
       {"sigma3", "mean \u00b1 3\u03c3", svg::LegendEntry::Kind::line},
       {"spec", "mean \u00b1 3\u00d7spec", svg::LegendEntry::Kind::dashed}},
      c));
  return p.render();
}

std::string declination_vs_time(const FigureContext& c, int axis) {
  const auto k = static_cast<std::size_t>(axis);
  const std::vector<double>& dev = c.data.dec_dev_arcsec[k];
  const MeanStd& ms = c.dec_stats[k];
  svg::Plot p = time_plot(c, std::string("plot-dec-") + kAxisNames[k], 220);
  p.set_y({svg::padded(svg::finite_range(dev), 0.05),
           svg::Scale::linear,
           "Dec \u2212 mean (arcsec)",
           {}});
  p.set_title(std::string("Declination of the body ") + kAxisUpper[k] +
              " axis minus its mean (CIRS):  std " + arcsec(ms.std));
  draw_gaps(p, c);
  p.envelope(svg::decimate_minmax(c.hours, dev, c.hours_range, p.data_width_px(), c.hours_gap),
             axis_class("env", axis));
  p.hline(0.0, "meanline");
  draw_events(p, c);
  if (ms.n == 0) p.message("no accepted samples");
  p.set_legend(with_events(
      {{axis_class("env", axis), "min/max per pixel column", svg::LegendEntry::Kind::area}}, c));
  return p.render();
}

std::string earth_rate_residual(const FigureContext& c) {
  const ReportData& d = c.data;
  const std::size_t n = d.t_s.size();
  // Residual about the reference Earth-rotation line (slope kEraRateRadPerS, intercept fitted):
  // a rate error shows as a slope, which the fitted line (least squares over the same samples)
  // makes explicit.
  RunningLine fit;
  std::vector<double> resid(n);
  double mean = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    fit.add(d.t_s[i], d.ra_z_rad[i]);
    resid[i] = d.ra_z_rad[i] - kEraRateRadPerS * d.t_s[i];
    mean += (resid[i] - mean) / static_cast<double>(i + 1);
  }
  for (double& r : resid) r = rad_to_arcsec(r - mean);
  const auto slope = fit.slope();
  std::vector<double> line_h, line_y;
  if (slope) {
    for (double h : {c.hours_range.lo, c.hours_range.hi}) {
      const double t = (h - d.day_offset_h) * 3600.0;
      line_h.push_back(h);
      line_y.push_back(rad_to_arcsec((*slope - kEraRateRadPerS) * (t - fit.mean_x)));
    }
  }
  svg::Plot p = time_plot(c, "plot-earth-rate", kTimePlotHeight);
  p.set_y({svg::padded(svg::merge(svg::finite_range(resid), svg::finite_range(line_y)), 0.05),
           svg::Scale::linear,
           "RA residual (arcsec of RA)",
           {}});
  const StatsEarthRate& er = d.stats.earth_rate;
  const std::string verdict = er.check.value_or("insufficient");
  const double measured = er.measured_rad_s.value_or(kNaN);
  const double rel = er.relative_error.value_or(kNaN);
  p.set_title("Earth-rate check: boresight RA minus the Earth-rotation line:  measured " +
              sci(measured, "%.9e") + " rad/s, relative error " + sci(rel, "%.2e") + "  [" +
              verdict + "]");
  draw_gaps(p, c);
  p.envelope(svg::decimate_minmax(c.hours, resid, c.hours_range, p.data_width_px(), c.hours_gap),
             "env c-z");
  p.hline(0.0, "meanline");
  p.polyline(line_h, line_y, "fit");
  draw_events(p, c);
  if (n == 0) p.message("no accepted samples");
  p.set_legend(
      with_events({{"env c-z", "RA(Z) \u2212 reference line", svg::LegendEntry::Kind::area},
                   {"fit", "fitted rate \u2212 reference", svg::LegendEntry::Kind::line}},
                  c));
  return p.render();
}

std::string histogram(const FigureContext& c, int axis) {
  const auto k = static_cast<std::size_t>(axis);
  const std::vector<double>& e = c.data.error_arcsec[k];
  const MeanStd& ms = c.error_stats[k];
  svg::Plot p(std::string("plot-hist-") + kAxisNames[k], c.third_px, kSmallPlotHeight);
  p.add_class("small");
  p.set_title(std::string(kAxisUpper[k]) + " error histogram");
  p.set_legend({{axis_class("bar", axis), "samples", svg::LegendEntry::Kind::area},
                {"fit", "normal fit", svg::LegendEntry::Kind::line}});
  const svg::Range r = svg::finite_range(e);
  if (ms.n < 2 || !r.valid() || !(ms.std > 0.0)) {
    p.set_x({svg::padded(r, 0.1), svg::Scale::linear, "error (arcsec)", {}});
    p.set_y({{0.0, 1.0}, svg::Scale::linear, "samples per bin", {}});
    p.message("too few samples");
    return p.render();
  }
  const int bins = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(ms.n))), 10, 60);
  const double bw = r.span() / bins;
  std::vector<double> edges(static_cast<std::size_t>(bins) + 1),
      counts(static_cast<std::size_t>(bins));
  for (int i = 0; i <= bins; ++i) edges[static_cast<std::size_t>(i)] = r.lo + i * bw;
  for (double x : e) {
    if (!std::isfinite(x)) continue;
    const int b = std::min(bins - 1, static_cast<int>((x - r.lo) / bw));
    counts[static_cast<std::size_t>(b)] += 1.0;
  }
  // The fitted normal curve: N * bin width * pdf(mean, std).
  std::vector<double> cx, cy;
  const double scale = static_cast<double>(ms.n) * bw / (ms.std * std::sqrt(2.0 * kPi));
  for (int i = 0; i <= 200; ++i) {
    const double x = r.lo + r.span() * i / 200.0;
    const double z = (x - ms.mean) / ms.std;
    cx.push_back(x);
    cy.push_back(scale * std::exp(-0.5 * z * z));
  }
  const double top = std::max(*std::max_element(counts.begin(), counts.end()), scale);
  p.set_x({r, svg::Scale::linear, "error (arcsec)", svg::linear_ticks(r, 5)});
  const svg::Range yr{0.0, 1.08 * top};
  p.set_y({yr, svg::Scale::linear, "samples per bin", svg::linear_ticks(yr, 5, 1.0)});
  p.bars(edges, counts, axis_class("bar", axis));
  p.polyline(cx, cy, "fit");
  return p.render();
}

double rolling_window_s(const ReportData& d) {
  const double span = d.t_s.size() > 1 ? d.t_s.back() - d.t_s.front() : 0.0;
  if (span >= 1800.0) return 600.0;
  return std::max(span / 5.0, 10.0 * d.period_s);
}

std::string rolling_sigma(const FigureContext& c) {
  const ReportData& d = c.data;
  const std::size_t n = d.t_s.size();
  const double window = rolling_window_s(d);
  const double step = window / 10.0;
  // Prefix sums of the errors centred on the night's mean (no cancellation), per axis. The
  // std about the window's mean is, to first order, the std about the window's own optimal
  // frame (method.md section 4, rolling windows).
  std::array<std::vector<double>, 3> s1, s2;
  for (std::size_t k = 0; k < 3; ++k) {
    const double m = c.error_stats[k].mean;
    s1[k].assign(n + 1, 0.0);
    s2[k].assign(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const double x = d.error_arcsec[k][i] - m;
      s1[k][i + 1] = s1[k][i] + x;
      s2[k][i + 1] = s2[k][i] + x * x;
    }
  }
  const double expected = d.period_s > 0.0 ? window / d.period_s : 0.0;
  const auto min_count = static_cast<std::size_t>(std::max(10.0, 0.25 * expected));
  std::vector<double> xh;
  std::array<std::vector<double>, 3> sigma;
  if (n > 1 && window > 0.0) {
    std::size_t i0 = 0, i1 = 0;
    for (double end = d.t_s.front() + window; end <= d.t_s.back() + 1e-9; end += step) {
      while (i1 < n && d.t_s[i1] <= end) ++i1;
      while (i0 < i1 && d.t_s[i0] <= end - window) ++i0;
      const std::size_t m = i1 - i0;
      xh.push_back(c.to_hours(end - 0.5 * window));
      for (std::size_t k = 0; k < 3; ++k) {
        double v = kNaN;
        if (m >= min_count && m >= 2) {
          const double a = s1[k][i1] - s1[k][i0], b = s2[k][i1] - s2[k][i0];
          const double md = static_cast<double>(m);
          v = std::sqrt(std::max(0.0, (b - a * a / md) / (md - 1.0)));
        }
        sigma[k].push_back(v);
      }
    }
  }
  const double spec_cross = d.config.spec.cross_boresight_1sigma_arcsec;
  const double spec_z = d.config.spec.boresight_1sigma_arcsec;
  svg::Range yr{spec_cross, spec_z};
  if (yr.hi < yr.lo) std::swap(yr.lo, yr.hi);
  for (const auto& s : sigma) {
    const svg::Range r = svg::finite_range(s);
    if (r.lo > 0.0) yr = svg::merge(yr, r);
  }
  svg::Plot p = time_plot(c, "plot-rolling-sigma", 300);
  p.set_y({log_range(yr, 1.3), svg::Scale::log10, "\u03c3 (arcsec, log scale)", {}});
  p.set_title("Rolling \u03c3 per axis: " + duration_label(window) + " windows every " +
              duration_label(step) + ", about each window's mean");
  draw_gaps(p, c);
  p.hline(spec_cross, "spec spec-cross");
  p.hline(spec_z, "spec spec-z");
  for (int a = 0; a < 3; ++a)
    p.polyline(xh, sigma[static_cast<std::size_t>(a)], axis_class("line", a));
  draw_events(p, c);
  if (xh.empty()) p.message("too few samples for a rolling window");
  p.set_legend(with_events({{"line c-x", "\u03c3x", svg::LegendEntry::Kind::line},
                            {"line c-y", "\u03c3y", svg::LegendEntry::Kind::line},
                            {"line c-z", "\u03c3z", svg::LegendEntry::Kind::line},
                            {"spec spec-cross", "spec x, y", svg::LegendEntry::Kind::dashed},
                            {"spec spec-z", "spec z", svg::LegendEntry::Kind::dashed}},
                           c));
  return p.render();
}

AllanPoints allan_points(const AllanResult& a) {
  AllanPoints p;
  for (std::size_t k = 0; k < 3; ++k) {
    for (std::size_t i = 0; i < a.tau_s.size(); ++i) {
      const auto& ci = a.ci95_arcsec[k][i];
      if (!ci) continue;
      p.tau[k].push_back(a.tau_s[i]);
      p.adev[k].push_back(a.adev_arcsec[k][i]);
      p.lo[k].push_back((*ci)[0]);
      p.hi[k].push_back((*ci)[1]);
    }
  }
  return p;
}

std::string allan_deviation(const FigureContext& c) {
  const AllanResult& a = c.data.allan;
  svg::Plot p("plot-allan", c.width_px, 340);
  p.set_title("Allan deviation per axis (overlapping, octave \u03c4, \u03c40 = " +
              svg::fixed(a.tau_s.empty() ? c.data.period_s : a.tau_s.front(), 3) +
              " s) with 95 % intervals; dashed: white noise \u03c4^\u22121/2");
  p.set_legend({{"line c-x", "x", svg::LegendEntry::Kind::line},
                {"line c-y", "y", svg::LegendEntry::Kind::line},
                {"line c-z", "z", svg::LegendEntry::Kind::line},
                {"ref", "white noise \u03c4^\u22121/2", svg::LegendEntry::Kind::dashed}});
  auto [tau, adev, lo, hi] = allan_points(a);
  if (tau[0].empty() && tau[1].empty() && tau[2].empty()) {
    p.set_x({{0.1, 1000.0}, svg::Scale::log10, "averaging time \u03c4 (s)", {}});
    p.set_y({{0.1, 100.0}, svg::Scale::log10, "Allan deviation (arcsec)", {}});
    p.message("too few samples");
    return p.render();
  }
  double tau0 = std::numeric_limits<double>::infinity(), tau1 = 0.0;
  for (const auto& t : tau)
    if (!t.empty()) {
      tau0 = std::min(tau0, t.front());
      tau1 = std::max(tau1, t.back());
    }
  std::array<std::vector<double>, 3> ref;
  svg::Range yr{std::numeric_limits<double>::infinity(), 0.0};
  for (std::size_t k = 0; k < 3; ++k) {
    if (adev[k].empty()) continue;
    const double a0 = adev[k].front() * std::sqrt(tau[k].front() / tau0);
    ref[k] = {a0, a0 * std::sqrt(tau0 / tau1)};
    for (const auto* v : {&adev[k], &lo[k], &hi[k], &ref[k]})
      for (double x : *v)
        if (x > 0.0) yr = svg::merge(yr, {x, x});
  }
  p.set_x({log_range(with_class_bounds({tau0, tau1}, c.data), 1.4),
           svg::Scale::log10,
           "averaging time \u03c4 (s)",
           {}});
  p.set_y({log_range(yr, 1.4), svg::Scale::log10, "Allan deviation (arcsec)", {}});
  mark_class_bounds(p, c.data);
  const std::vector<double> ref_tau = {tau0, tau1};
  for (int k = 0; k < 3; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    if (adev[ks].empty()) continue;
    p.polyline(ref_tau, ref[ks], axis_class("ref", k));
    p.polyline(tau[ks], adev[ks], axis_class("line", k));
    p.error_bars(tau[ks], lo[ks], hi[ks], axis_class("err", k));
    p.markers(tau[ks], adev[ks], axis_class("mk", k), 5.0);
  }
  return p.render();
}

std::string error_vs_temperature(const FigureContext& c, int axis) {
  const auto k = static_cast<std::size_t>(axis);
  const ReportData& d = c.data;
  const std::vector<double>& e = d.error_arcsec[k];
  const std::vector<double>& temp = d.detector_temp_c;
  svg::Plot p(std::string("plot-temp-") + kAxisNames[k], c.third_px, kSmallPlotHeight);
  p.add_class("small");
  RunningLine fit;
  for (std::size_t i = 0; i < e.size(); ++i)
    if (std::isfinite(temp[i])) fit.add(temp[i], e[i]);
  const auto slope = fit.slope();
  std::string title = std::string(kAxisUpper[k]) + " vs temperature: ";
  if (slope) {
    if (*slope >= 0) title += '+';
    title += svg::fixed(*slope, 3) + "\u2033/\u00b0C";
  } else {
    title += "no slope";
  }
  p.set_title(title);
  svg::Range xr = svg::finite_range(temp);
  xr = xr.valid() ? svg::padded(xr, 0.03) : svg::padded(xr, 0.0);
  if (!xr.valid() || xr.span() < 1.0)
    xr = {0.5 * (xr.lo + xr.hi) - 0.5, 0.5 * (xr.lo + xr.hi) + 0.5};
  const svg::Range yr = svg::padded(svg::finite_range(e), 0.04);
  p.set_x({xr, svg::Scale::linear, "detector temperature (\u00b0C)", svg::linear_ticks(xr, 5)});
  p.set_y({yr, svg::Scale::linear, "error (arcsec)", {}});
  p.set_legend({{axis_class("mk", axis), "samples", svg::LegendEntry::Kind::marker},
                {"fit", "bin mean", svg::LegendEntry::Kind::line},
                {"thermal-fit", "slope", svg::LegendEntry::Kind::dashed}});
  // Decimated scatter: one mark per occupied 2 x 2 px cell, so every sample's place is shown at
  // a size bounded by the plot's area, not by N.
  constexpr int kCellPx = 2;
  const int cols = p.data_width_px() / kCellPx;
  const int rows = (kSmallPlotHeight - svg::Plot::kTop - svg::Plot::kBottom) / kCellPx;
  std::vector<std::uint8_t> occupied(static_cast<std::size_t>(cols * rows), 0);
  // Bin means over ~30 temperature bins (the telemetry is quantised to 0.1 degC).
  const int tbins = 30;
  std::vector<double> bsum(tbins, 0.0), bn(tbins, 0.0);
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (!std::isfinite(temp[i]) || !std::isfinite(e[i])) continue;
    const double u = (temp[i] - xr.lo) / xr.span(), v = (yr.hi - e[i]) / yr.span();
    const int cx = std::clamp(static_cast<int>(u * cols), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>(v * rows), 0, rows - 1);
    occupied[static_cast<std::size_t>(cy * cols + cx)] = 1;
    const int b = std::clamp(static_cast<int>(u * tbins), 0, tbins - 1);
    bsum[static_cast<std::size_t>(b)] += e[i];
    bn[static_cast<std::size_t>(b)] += 1.0;
  }
  std::vector<double> mx, my;
  for (int cy = 0; cy < rows; ++cy) {
    for (int cx = 0; cx < cols; ++cx) {
      if (!occupied[static_cast<std::size_t>(cy * cols + cx)]) continue;
      mx.push_back(xr.lo + (cx + 0.5) / cols * xr.span());
      my.push_back(yr.hi - (cy + 0.5) / rows * yr.span());
    }
  }
  p.markers(mx, my, axis_class("mk", axis), 2.0);
  std::vector<double> bx, by;
  for (int b = 0; b < tbins; ++b) {
    const auto bs = static_cast<std::size_t>(b);
    if (bn[bs] < 10.0) continue;
    bx.push_back(xr.lo + (b + 0.5) / tbins * xr.span());
    by.push_back(bsum[bs] / bn[bs]);
  }
  p.polyline(bx, by, "fit");
  draw_thermal_fit(p, d, axis, fit, xr);
  if (fit.n == 0) p.message("no temperature telemetry");
  return p.render();
}

std::string temperature_vs_time(const FigureContext& c) {
  const std::vector<double>& temp = c.data.detector_temp_c;
  svg::Plot p = time_plot(c, "plot-temp-time", 220);
  svg::Range yr = svg::finite_range(temp);
  if (!yr.valid() || yr.span() < 1.0) {
    const double mid = std::isfinite(yr.lo) ? 0.5 * (yr.lo + yr.hi) : 0.0;
    yr = {mid - 0.5, mid + 0.5};
  }
  p.set_y({svg::padded(yr, 0.05), svg::Scale::linear, "temperature (\u00b0C)", {}});
  p.set_title("Detector temperature through the night (hardware telemetry)");
  draw_gaps(p, c);
  p.envelope(svg::decimate_minmax(c.hours, temp, c.hours_range, p.data_width_px(), c.hours_gap),
             "env c-t");
  draw_events(p, c);
  p.set_legend(with_events({{"env c-t", "detector temperature", svg::LegendEntry::Kind::area}}, c));
  return p.render();
}

std::string rejections_vs_time(const FigureContext& c) {
  const ReportData& d = c.data;
  // Bin width: the shortest of 1 .. 60 min that keeps at most ~150 bins over the night.
  const double span_h = c.hours_range.span();
  double bin_min = 60.0;
  for (double b : {1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 60.0}) {
    if (span_h * 60.0 / b <= 150.0) {
      bin_min = b;
      break;
    }
  }
  const double bin_h = bin_min / 60.0;
  const double h0 = std::floor(c.hours_range.lo / bin_h) * bin_h;
  const auto bins = static_cast<std::size_t>(std::ceil((c.hours_range.hi - h0) / bin_h)) + 1;
  // One stack per bin, by reason in Rejection order; the outlier slot holds the post-hoc
  // outliers (error about the final frame above the gate).
  constexpr std::size_t kKinds = kRejectionCount;
  std::array<std::vector<double>, kKinds> counts;
  for (auto& v : counts) v.assign(bins, 0.0);
  const auto bin_of = [&](double t_s) {
    return std::min(bins - 1,
                    static_cast<std::size_t>(std::max(0.0, (c.to_hours(t_s) - h0) / bin_h)));
  };
  for (const ReportRejection& r : d.rejections)
    counts[static_cast<std::size_t>(r.reason)][bin_of(r.t_s)] += 1.0;
  for (double t : d.outlier_t_s)
    counts[static_cast<std::size_t>(Rejection::outlier)][bin_of(t)] += 1.0;

  std::vector<double> edges(bins + 1);
  for (std::size_t i = 0; i <= bins; ++i) edges[i] = h0 + static_cast<double>(i) * bin_h;
  std::vector<double> total(bins, 0.0);
  for (const auto& v : counts)
    for (std::size_t i = 0; i < bins; ++i) total[i] += v[i];
  const double top = std::max(1.0, *std::max_element(total.begin(), total.end()));

  svg::Plot p = time_plot(c, "plot-rejections", 230);
  const svg::Range yr{0.0, 1.1 * top};
  p.set_y({yr, svg::Scale::linear, "rejected per bin", svg::linear_ticks(yr, 5, 1.0)});
  p.set_title("Rejected samples per " + svg::fixed(bin_min, 0) + " min, by reason (" +
              std::to_string(d.rejections.size() + d.outlier_t_s.size()) + " in all)");
  draw_gaps(p, c);
  // Stacked bars by painting cumulative sums from the tallest down.
  std::vector<svg::LegendEntry> legend;
  std::vector<double> cum = total;
  for (std::size_t r = kKinds; r-- > 0;) {
    const bool any =
        std::any_of(counts[r].begin(), counts[r].end(), [](double v) { return v > 0; });
    if (any) {
      const std::string cls = "bar r-" + std::string(kRejectionNames[r]);
      p.bars(edges, cum, cls);
      legend.insert(legend.begin(),
                    {cls, std::string(kRejectionNames[r]), svg::LegendEntry::Kind::area});
    }
    for (std::size_t i = 0; i < bins; ++i) cum[i] -= counts[r][i];
  }
  draw_events(p, c);
  if (legend.empty()) p.message("no rejected samples");
  p.set_legend(with_events(std::move(legend), c));
  return p.render();
}

}  // namespace nightsky::report
