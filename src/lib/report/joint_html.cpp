// The joint report (joint_report.hpp, docs/report.md): the series from the paired epochs, then
// one page of tables and figures drawn from the nightsky-joint/1 document and those series.
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Dense>

#include "joint_page_parts.hpp"
#include "nightsky/core/linalg.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/joint/joint_json.hpp"
#include "nightsky/report/joint_report.hpp"
#include "nightsky/report/svg_plot.hpp"
#include "report_css.hpp"
#include "report_figures.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;
using svg::escape;
using svg::fixed;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kGapPeriods = 5.0;      ///< as the single report: a gap is > 5 epoch periods
constexpr std::size_t kMeanEpochs = 64;  ///< fewest epochs behind a mean drawn on a series
constexpr const char* kAxes[3] = {"x", "y", "z"};
constexpr const char* kEnu[3] = {"east", "north", "up"};
constexpr const char* kColours[3] = {"c-x", "c-y", "c-z"};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// The own variance a weight is taken from: the estimate when significant, else the upper bound
/// squared (conservative); never below (0.01")^2.
double own_variance_rad2(const HatFigure& h) {
  constexpr double kFloor = (0.01 / kArcsecPerRad) * (0.01 / kArcsecPerRad);
  double v = h.significant ? h.variance
                           : (h.upper_bound_rad ? *h.upper_bound_rad * *h.upper_bound_rad : 0.0);
  return std::max(v, kFloor);
}

}  // namespace

JointSeriesCollector::JointSeriesCollector(std::size_t trackers)
    : nt_(trackers), d_(trackers), angle_(trackers * (trackers - 1) / 2) {}

void JointSeriesCollector::on_epoch(std::span<const Mat3> M, std::span<const UtcNs> t) {
  if (anchor_.empty()) anchor_.assign(M.begin(), M.end());
  // The epoch's time: the mean of its tags (as the accumulator's), about the first tag.
  double off = 0.0;
  for (std::size_t k = 0; k < nt_; ++k) off += static_cast<double>(t[k].ns - t[0].ns);
  t_ns_.push_back(t[0].ns +
                  static_cast<std::int64_t>(std::llround(off / static_cast<double>(nt_))));
  for (std::size_t k = 0; k < nt_; ++k) d_[k].push_back(-so3_log(M[k] * anchor_[k].transpose()));
  std::size_t p = 0;
  for (std::size_t a = 0; a < nt_; ++a)
    for (std::size_t b = a + 1; b < nt_; ++b)
      angle_[p++].push_back(angle_between(M[a].row(2).transpose(), M[b].row(2).transpose()));
}

Expected<JointReportData, std::string> collect_joint_report_data(
    const std::vector<std::string>& inputs, const JointOptions& options) {
  JointSeriesCollector series(inputs.size());
  JointOptions opt = options;
  opt.on_epoch = [&](std::span<const Mat3> M, std::span<const UtcNs> t) {
    series.on_epoch(M, t);
    if (options.on_epoch) options.on_epoch(M, t);
  };
  auto run = run_joint(inputs, opt);
  if (!run) return Unexpected{run.error()};
  return series.finish(std::move(run.value()));
}

Expected<JointReportData, std::string> JointSeriesCollector::finish(JointRun run) {
  const std::size_t nt = nt_;
  const auto& t_ns = t_ns_;
  const auto& anchor = anchor_;
  const auto& d = d_;
  const auto& angle = angle_;
  JointReportData r;
  r.run = std::move(run);
  r.doc = make_joint_json(r.run);
  if (!r.run.figures || t_ns.size() < 2)
    return Unexpected{
        std::string("fewer than 2 paired epochs: nothing to draw (the trackers' "
                    "samples do not pair within --max-skew-s, or a night is empty)")};
  const JointFigures& f = *r.run.figures;
  const std::size_t n = t_ns.size();
  r.t0 = UtcNs{t_ns.front()};
  const std::int64_t day_ns = 86400 * kNsPerSecond;
  r.day_offset_h = static_cast<double>(((t_ns.front() % day_ns) + day_ns) % day_ns) / 3.6e12;
  r.t_s.resize(n);
  std::vector<double> dt;
  dt.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.t_s[i] = static_cast<double>(t_ns[i] - t_ns.front()) * 1e-9;
    if (i) dt.push_back(r.t_s[i] - r.t_s[i - 1]);
  }
  r.period_s = median(dt);

  // The common part's estimate per epoch, weighted by the inverse own covariances (ITRS).
  std::vector<Mat3> R(nt), W(nt);
  Mat3 Wsum = Mat3::Zero();
  for (std::size_t k = 0; k < nt; ++k) {
    R[k] = r.run.trackers[k].summary.figures.C_body_itrs_opt;
    Vec3 inv;
    for (int a = 0; a < 3; ++a)
      inv[a] = 1.0 / own_variance_rad2(f.own[k][static_cast<std::size_t>(a)]);
    W[k] = R[k].transpose() * inv.asDiagonal() * R[k];
    Wsum += W[k];
  }
  const Mat3 P = Wsum.inverse();  // the estimate's own-noise covariance, ITRS
  r.common_enu = r.run.C_enu_itrs.has_value();
  const Mat3 T = r.common_enu ? *r.run.C_enu_itrs : Mat3::Identity();
  const Mat3 TP = T * P * T.transpose();
  for (int a = 0; a < 3; ++a)
    r.common_residual_std_arcsec[static_cast<std::size_t>(a)] =
        std::sqrt(std::max(TP(a, a), 0.0)) * kArcsecPerRad;
  for (auto& v : r.common_arcsec) v.resize(n);
  AllanAccumulator allan(r.period_s > 0.0 ? r.period_s : 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 s = Vec3::Zero();
    for (std::size_t k = 0; k < nt; ++k) {
      const Mat3 M = so3_exp(-d[k][i]) * anchor[k];
      const Vec3 e = -so3_log(M * R[k].transpose());
      s += W[k] * (R[k].transpose() * e);
    }
    const Vec3 c = T * (P * s);
    for (int a = 0; a < 3; ++a)
      r.common_arcsec[static_cast<std::size_t>(a)][i] = c[a] * kArcsecPerRad;
    if (i && r.t_s[i] - r.t_s[i - 1] > kGapPeriods * r.period_s) allan.break_continuity();
    allan.add(c);
  }
  r.common_allan = allan.result();
  r.angle_dev_arcsec.resize(angle.size());
  for (std::size_t p = 0; p < angle.size(); ++p) {
    double mean = 0.0;
    for (double x : angle[p]) mean += x;
    mean /= static_cast<double>(angle[p].size());
    r.angle_dev_arcsec[p].reserve(angle[p].size());
    for (double x : angle[p]) r.angle_dev_arcsec[p].push_back((x - mean) * kArcsecPerRad);
  }
  return r;
}

namespace {

using joint_page::at;
using joint_page::axis_result;
using joint_page::figure_cell;
using joint_page::num;
using joint_page::verdict_cell;

/// Mean of the samples in each pixel column (NaN for an empty column), at the column centres.
void column_means(std::span<const double> x, std::span<const double> y, svg::Range xr, int cols,
                  std::vector<double>& cx, std::vector<double>& cy) {
  std::vector<double> s(static_cast<std::size_t>(cols), 0.0);
  std::vector<std::size_t> m(static_cast<std::size_t>(cols), 0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(y[i])) continue;
    const int c = static_cast<int>(std::floor((x[i] - xr.lo) / xr.span() * cols));
    if (c < 0 || c >= cols) continue;
    s[static_cast<std::size_t>(c)] += y[i];
    ++m[static_cast<std::size_t>(c)];
  }
  cx.clear();
  cy.clear();
  for (int c = 0; c < cols; ++c) {
    cx.push_back(xr.lo + (c + 0.5) * xr.span() / cols);
    const auto cs = static_cast<std::size_t>(c);
    cy.push_back(m[cs] ? s[cs] / static_cast<double>(m[cs]) : kNaN);
  }
}

struct TimeAxis {
  std::vector<double> hours;
  svg::Range range;
  double gap_h = 0.0;
};

/// A series against UTC: its min/max envelope per pixel column, the column means (a line), zero,
/// and optionally +-band (dashed).
std::string series_plot(const std::string& id, const std::string& title, const TimeAxis& ta,
                        std::span<const double> y, const std::string& ylabel, const char* colour,
                        double band, const std::string& band_label, int width) {
  svg::Plot p(id, width, 260);
  p.set_title(title);
  const svg::Range yr = svg::padded(svg::finite_range(y), 0.08);
  p.set_x({ta.range, svg::Scale::linear, "UTC", svg::hour_ticks(ta.range)});
  p.set_y({yr, svg::Scale::linear, ylabel, {}});
  const svg::Envelope env =
      svg::decimate_minmax(ta.hours, y, ta.range, p.data_width_px(), ta.gap_h);
  p.envelope(env, std::string("env ") + colour);
  // The means over bins of at least kMeanEpochs epochs (a pixel column when the night is long):
  // the own noise averaged down, the slow motion left.
  std::vector<double> cx, cy;
  const int bins = std::clamp(static_cast<int>(y.size() / kMeanEpochs), 1, p.data_width_px());
  column_means(ta.hours, y, ta.range, bins, cx, cy);
  p.hline(0.0, "meanline");
  p.polyline(cx, cy, "fit");
  std::vector<svg::LegendEntry> legend = {
      {std::string("env ") + colour, "min/max per pixel column", svg::LegendEntry::Kind::area},
      {"fit", "mean per " + fixed(ta.range.span() * 3600.0 / bins, 0) + " s",
       svg::LegendEntry::Kind::line}};
  if (band > 0.0) {
    p.hline(band, "ref");
    p.hline(-band, "ref");
    legend.push_back({"ref", band_label, svg::LegendEntry::Kind::dashed});
  }
  p.set_legend(std::move(legend));
  return p.render();
}

/// The std plot's positions: per tracker its axes (single and own).
std::vector<joint_page::StdGroup> tracker_groups(const json& doc, const std::vector<int>& axes) {
  std::vector<joint_page::StdGroup> g;
  for (const auto& t : doc["trackers"])
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const char* ax = kAxes[axes[i]];
      g.push_back({t["name"].get<std::string>() + " " + ax, &t["single"][ax], &at(t["own"], ax),
                   i == 0 ? 0.5 : 0.0});
    }
  return g;
}

std::string common_allan_plot(const JointReportData& d, int width) {
  const AllanResult& a = d.common_allan;
  const char* const* names = d.common_enu ? kEnu : kAxes;
  svg::Plot p("plot-common-allan", width, 340);
  p.set_title(
      "Allan deviation of the common part's estimate (overlapping, 95 % intervals); "
      "dashed: its own-noise residual as white noise");
  const auto [tau, adev, lo, hi] = report::allan_points(a);
  std::array<std::vector<double>, 3> ref;
  svg::Range yr{std::numeric_limits<double>::infinity(), 0.0};
  double tau0 = std::numeric_limits<double>::infinity(), tau1 = 0.0;
  for (std::size_t k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < tau[k].size(); ++i) {
      tau0 = std::min(tau0, tau[k][i]);
      tau1 = std::max(tau1, tau[k][i]);
      for (double x : {adev[k][i], lo[k][i], hi[k][i]})
        if (x > 0.0) yr = svg::merge(yr, {x, x});
    }
  std::vector<svg::LegendEntry> legend;
  for (std::size_t k = 0; k < 3; ++k)
    legend.push_back({std::string("line ") + kColours[k], names[k], svg::LegendEntry::Kind::line});
  legend.push_back({"ref", "own-noise residual \u03c3 \u00b7 (\u03c40/\u03c4)^1/2",
                    svg::LegendEntry::Kind::dashed});
  p.set_legend(std::move(legend));
  if (!(tau1 > 0.0)) {
    p.set_x({{0.1, 1000.0}, svg::Scale::log10, "averaging time \u03c4 (s)", {}});
    p.set_y({{0.1, 100.0}, svg::Scale::log10, "Allan deviation (arcsec)", {}});
    p.message("too few samples");
    return p.render();
  }
  const double t0 = a.tau_s.front();
  const std::vector<double> ref_tau = {tau0, tau1};
  for (std::size_t k = 0; k < 3; ++k) {
    const double s = d.common_residual_std_arcsec[k];
    ref[k] = {s * std::sqrt(t0 / tau0), s * std::sqrt(t0 / tau1)};
    for (double x : ref[k])
      if (x > 0.0) yr = svg::merge(yr, {x, x});
  }
  const auto log_pad = [](svg::Range r) {
    if (!(r.lo > 0.0) || !(r.hi > r.lo)) return svg::Range{0.1, 10.0};
    return svg::Range{r.lo / 1.4, r.hi * 1.4};
  };
  p.set_x({log_pad({tau0, tau1 > tau0 ? tau1 : tau0 * 2.0}),
           svg::Scale::log10,
           "averaging time \u03c4 (s)",
           {}});
  p.set_y({log_pad(yr), svg::Scale::log10, "Allan deviation (arcsec)", {}});
  for (std::size_t k = 0; k < 3; ++k) {
    if (tau[k].empty()) continue;
    p.polyline(ref_tau, ref[k], std::string("ref ") + kColours[k]);
    p.polyline(tau[k], adev[k], std::string("line ") + kColours[k]);
    p.error_bars(tau[k], lo[k], hi[k], std::string("err ") + kColours[k]);
    p.markers(tau[k], adev[k], std::string("mk ") + kColours[k], 5.0);
  }
  return p.render();
}

void figure(std::ostringstream& o, const char* id, const std::string& heading,
            const std::string& svgs, const std::string& caption) {
  o << "<figure id=\"" << id << "\"><h2>" << heading << "</h2>\n"
    << svgs << "\n<figcaption>" << caption << "</figcaption></figure>\n";
}

}  // namespace

namespace joint_page {

const json& at(const json& j, const char* key) {
  static const json null_json;
  if (!j.is_object()) return null_json;
  const auto it = j.find(key);
  return it == j.end() ? null_json : *it;
}

std::string num(const json& v, int decimals) {
  return v.is_number() ? fixed(v.get<double>(), decimals) : std::string("n/a");
}

std::string figure_cell(const json& h, const std::string& id) {
  std::ostringstream o;
  if (at(h, "std").is_number()) {
    const json& ci = at(h, "std_ci95");
    o << "<td id=\"" << id << "\"><span class=\"v\">" << num(h["std"]) << "</span>";
    if (ci.is_array() && ci.size() == 2) o << " [" << num(ci[0]) << ", " << num(ci[1]) << "]";
  } else if (at(h, "upper_bound").is_number()) {
    o << "<td id=\"" << id << "\">&lt; <span class=\"v\">" << num(h["upper_bound"]) << "</span>";
  } else {
    return "<td id=\"" + id + "\" class=\"na\">n/a</td>";
  }
  if (at(h, "limited_by").is_string())
    o << " <small>(" << escape(h["limited_by"].get<std::string>()) << ")</small>";
  o << "</td>";
  return o.str();
}

const char* result_class(const std::string& r) {
  return r == "pass" ? "pass" : r == "fail" ? "fail" : "na";
}

std::string verdict_cell(const json& v, const std::string& id) {
  const std::string r = at(v, "result").is_string() ? v["result"].get<std::string>() : "none";
  return "<td id=\"" + id + "\" class=\"" + result_class(r) + "\">" + escape(r) + "</td>";
}

std::string axis_result(const json& v, const char* axis) {
  return at(at(v, axis), "result").is_string() ? v[axis]["result"].get<std::string>() : "none";
}

std::string std_plot(const std::string& id, const std::string& title,
                     const std::vector<StdGroup>& groups, double spec, int width,
                     const StdPlotLabels& labels) {
  svg::Plot p(id, width, 300);
  p.set_title(title);
  std::vector<double> sx, sy, slo, shi, ox, oy, olo, ohi, ux, uy, ulo;
  std::vector<svg::Tick> ticks;
  double top = std::max(spec, 0.0);
  double g = 0.0;
  // A figure's std and interval (NaN bounds without one); false without a std.
  const auto take = [&](const json* f, double x, std::vector<double>& xs, std::vector<double>& ys,
                        std::vector<double>& lo, std::vector<double>& hi) {
    if (!f || !at(*f, "std").is_number()) return false;
    xs.push_back(x);
    ys.push_back((*f)["std"].get<double>());
    const json& ci = at(*f, "std_ci95");
    lo.push_back(ci.is_array() ? ci[0].get<double>() : kNaN);
    hi.push_back(ci.is_array() ? ci[1].get<double>() : kNaN);
    top = std::max({top, ys.back(), std::isfinite(hi.back()) ? hi.back() : 0.0});
    return true;
  };
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const StdGroup& grp = groups[i];
    if (i) g += 1.0 + grp.gap_before;
    ticks.push_back({g, grp.label});
    take(grp.single, g - 0.18, sx, sy, slo, shi);
    if (!take(grp.hat, g + 0.18, ox, oy, olo, ohi) && grp.hat &&
        at(*grp.hat, "upper_bound").is_number()) {
      ux.push_back(g + 0.18);
      uy.push_back((*grp.hat)["upper_bound"].get<double>());
      ulo.push_back(0.0);
      top = std::max(top, uy.back());
    }
  }
  p.set_x({{-0.6, std::max(g + 0.6, 0.6)}, svg::Scale::linear, labels.x, ticks});
  p.set_y({{0.0, (top > 0.0 ? top : 1.0) * 1.15}, svg::Scale::linear, "1\u03c3 std (arcsec)", {}});
  if (spec > 0.0) p.hline(spec, "spec");
  p.error_bars(sx, slo, shi, "err c-t");
  p.markers(sx, sy, "mk c-t", 7.0);
  p.error_bars(ox, olo, ohi, "err c-x");
  p.markers(ox, oy, "mk c-x", 7.0);
  p.error_bars(ux, ulo, uy, "err c-y");
  p.markers(ux, uy, "mk c-y", 7.0);
  std::vector<svg::LegendEntry> legend;
  if (!sx.empty()) legend.push_back({"mk c-t", labels.single, svg::LegendEntry::Kind::marker});
  legend.push_back({"mk c-x", labels.hat, svg::LegendEntry::Kind::marker});
  legend.push_back({"mk c-y", labels.bound, svg::LegendEntry::Kind::marker});
  if (spec > 0.0)
    legend.push_back({"spec", "specification 1\u03c3", svg::LegendEntry::Kind::dashed});
  p.set_legend(std::move(legend));
  if (groups.empty()) p.message("no joint night");
  return p.render();
}

}  // namespace joint_page

namespace {

/// The page's head and title, the line naming the trackers and the span, and the note on what
/// the own figures assume.
void write_joint_head(std::ostringstream& o, const json& doc, const JointReportOptions& opt) {
  const std::size_t nt = doc["trackers"].size();
  write_page_start(o, opt.title, {report_page_css(), joint_page::kBoldValueCss});
  for (std::size_t k = 0; k < nt; ++k)
    o << (k ? ", " : "trackers: ") << escape(doc["trackers"][k]["name"].get<std::string>()) << " ("
      << escape(doc["trackers"][k]["input"].get<std::string>()) << ")";
  o << " &middot; "
    << escape(at(doc["span"], "first_utc").is_string() ? doc["span"]["first_utc"].get<std::string>()
                                                       : "n/a")
    << " &ndash; "
    << escape(at(doc["span"], "last_utc").is_string() ? doc["span"]["last_utc"].get<std::string>()
                                                      : "n/a")
    << " &middot; <span id=\"epochs\">" << doc["epochs"].get<std::uint64_t>()
    << "</span> paired epochs (max skew " << fixed(doc["max_skew_s"].get<double>(), 3)
    << " s)</p>\n";
  o << "<p class=\"note\" id=\"assumption\">" << escape(doc["assumption"].get<std::string>())
    << (nt < 3 ? ". With two trackers only their difference is measured: the own figures and the "
                 "verdict on them split it equally between the two, an assumption, not a "
                 "measurement; the pair figures below are measured."
               : ". Each tracker's own noise is separated from the common part (mount, clock, "
                 "environment) without an external reference (docs/method.md section 11).")
    << "</p>\n";
}

/// The verdict per tracker against its specification, single and on its own noise.
void write_verdict_table(std::ostringstream& o, const json& doc) {
  const std::size_t nt = doc["trackers"].size();
  o << "<section id=\"summary\"><div class=\"tables\"><div>\n<table id=\"verdicts\"><caption>"
       "Verdict per tracker against its specification</caption>\n<tr><th class=\"l\">tracker</th>"
       "<th>single-tracker verdict<br><small>(all its samples; mount and environment "
       "included)</small></th><th>verdict on its own noise<br><small>(common part removed)"
       "</small></th><th class=\"l\">basis</th></tr>\n";
  for (std::size_t k = 0; k < nt; ++k) {
    const json& t = doc["trackers"][k];
    const json& v = t["verdict"];
    const std::string ks = std::to_string(k);
    o << "<tr><td class=\"l\">" << escape(t["name"].get<std::string>()) << "</td>"
      << verdict_cell(v["single"], "verdict-single-" + ks)
      << verdict_cell(v["own"], "verdict-own-" + ks) << "<td class=\"l\">"
      << escape(at(v["own"], "basis").is_string() ? v["own"]["basis"].get<std::string>() : "n/a")
      << "</td></tr>\n";
  }
  o << "</table></div></div>\n";
}

/// Single-tracker and own std per tracker and body axis, with the verdict on each.
void write_axis_table(std::ostringstream& o, const json& doc) {
  const std::size_t nt = doc["trackers"].size();
  o << "<div class=\"tables\"><div>\n<table id=\"own-table\"><caption>Single-tracker and own std "
       "per body axis, arcsec (1&sigma;, 95 % interval; &lt; u: upper bound)</caption>\n"
       "<tr><th class=\"l\">tracker</th><th>axis</th><th>spec</th><th>single</th>"
       "<th>single, paired epochs</th><th>own noise</th><th>verdict single</th>"
       "<th>verdict own</th></tr>\n";
  for (std::size_t k = 0; k < nt; ++k) {
    const json& t = doc["trackers"][k];
    const json& spec = at(t["verdict"]["single"], "spec_1sigma_arcsec");
    for (const char* ax : kAxes) {
      const std::string id = std::to_string(k) + "-" + ax;
      const std::string rs = axis_result(t["verdict"]["single"], ax);
      const std::string ro = axis_result(t["verdict"]["own"], ax);
      o << "<tr><td class=\"l\">" << escape(t["name"].get<std::string>()) << "</td><td>" << ax
        << "</td><td>" << num(at(spec, ax), 1) << "</td>"
        << figure_cell(t["single"][ax], "single-" + id) << "<td>"
        << num(at(t["single"][ax], "std_paired")) << "</td>"
        << figure_cell(at(t["own"], ax), "own-" + id) << "<td class=\""
        << joint_page::result_class(rs) << "\">" << rs << "</td><td class=\""
        << joint_page::result_class(ro) << "\">" << ro << "</td></tr>\n";
    }
  }
  o << "</table></div></div>\n";
}

/// The common part's table, the pairs' table and the check single² = own² + common².
void write_common_and_pairs(std::ostringstream& o, const json& doc) {
  o << "<div class=\"tables\"><div>\n<table id=\"common-table\"><caption>Common part (mount, "
       "clock, environment), arcsec</caption>\n<tr><th class=\"l\">axis</th><th>std</th></tr>\n";
  for (const char* ax : {"x", "y", "z", "east", "north", "up"})
    if (at(doc["common"], ax).is_object())
      o << "<tr><td class=\"l\">" << (std::string(ax).size() == 1 ? "ITRS " : "") << ax << "</td>"
        << figure_cell(doc["common"][ax], std::string("common-") + ax) << "</tr>\n";
  o << "</table></div><div>\n<table id=\"pairs-table\"><caption>Pairs (measured, free of the "
       "common part)</caption>\n<tr><th class=\"l\">pair</th><th>relative std x / y / z "
       "(ITRS, arcsec)</th><th>inter-boresight angle (deg)</th><th>its std (arcsec)</th>"
       "<th>max deviation (arcsec)</th><th>frame drift (arcsec/h)</th></tr>\n";
  for (const auto& p : doc["pairs"]) {
    const std::size_t a = p["a"].get<std::size_t>(), b = p["b"].get<std::size_t>();
    const std::string id = "pair-" + std::to_string(a) + "-" + std::to_string(b);
    const json& r = p["relative_std_arcsec"];
    const json& g = p["inter_boresight_angle_arcsec"];
    o << "<tr><td class=\"l\">" << escape(doc["trackers"][a]["name"].get<std::string>())
      << " &ndash; " << escape(doc["trackers"][b]["name"].get<std::string>())
      << "</td><td><span id=\"" << id << "-x\">" << num(r["x"]) << "</span> / <span id=\"" << id
      << "-y\">" << num(r["y"]) << "</span> / <span id=\"" << id << "-z\">" << num(r["z"])
      << "</span></td><td id=\"" << id << "-angle-mean\">"
      << (g["mean"].is_number() ? fixed(g["mean"].get<double>() / 3600.0, 4) : "n/a")
      << "</td><td id=\"" << id << "-angle-std\">" << num(g["std"]) << "</td><td id=\"" << id
      << "-angle-max\">" << num(g["max_abs_dev"]) << "</td><td id=\"" << id << "-drift\">"
      << num(p["relative_frame_drift_arcsec_per_h"]) << "</td></tr>\n";
  }
  o << "</table></div></div>\n";
  const bool ok = doc["checks"]["single_equals_own_plus_common"].get<bool>();
  o << "<p class=\"note\" id=\"checks\">Check single&sup2; = own&sup2; + common&sup2; per tracker "
       "and axis (family-wise 95 %): <b>"
    << (ok ? "met" : "NOT MET") << "</b>";
  for (const auto& r : doc["checks"]["reasons"]) o << "<br>" << escape(r.get<std::string>());
  o << "</p>\n</section>\n";
}

/// The hours of the paired epochs, their plotted range and the gap that breaks a line.
TimeAxis time_axis_of(const JointReportData& d) {
  TimeAxis ta;
  ta.hours.reserve(d.t_s.size());
  for (double t : d.t_s) ta.hours.push_back(d.day_offset_h + t / 3600.0);
  ta.range = svg::padded({ta.hours.front(), ta.hours.back()}, 0.0);
  if (!ta.range.valid()) ta.range = {ta.hours.front() - 0.01, ta.hours.front() + 0.01};
  ta.gap_h = kGapPeriods * d.period_s / 3600.0;
  return ta;
}

/// The single-tracker and own std against the specification.
void write_std_figure(std::ostringstream& o, const JointReportData& d,
                      const JointReportOptions& opt) {
  const json& doc = d.doc;
  const auto& tr0 = d.run.trackers.front().config.spec;
  figure(o, "fig-std", "Single-tracker and own noise against the specification",
         joint_page::std_plot("plot-joint-std-cross", "Cross-boresight axes (x, y)",
                              tracker_groups(doc, {0, 1}), tr0.cross_boresight_1sigma_arcsec,
                              opt.plot_width_px) +
             joint_page::std_plot("plot-joint-std-boresight", "About the boresight (z)",
                                  tracker_groups(doc, {2}), tr0.boresight_1sigma_arcsec,
                                  opt.plot_width_px),
         "Per tracker and axis: left (purple) the single-tracker std over all its samples, which "
         "holds the common part; right (blue) the tracker's own noise from the joint figures, "
         "each with its 95 % interval; an own variance too small to be significant is drawn as "
         "a bar up to its upper bound (orange). Red dashed: the specified 1&sigma; (the first "
         "tracker's [spec]).");
}

/// The common part through the night, and its Allan deviation.
void write_common_figures(std::ostringstream& o, const JointReportData& d, const TimeAxis& ta,
                          const JointReportOptions& opt) {
  const char* const* cn = d.common_enu ? kEnu : kAxes;
  std::string common_svgs;
  for (std::size_t a = 0; a < 3; ++a)
    common_svgs +=
        series_plot(std::string("plot-common-") + cn[a],
                    std::string("Common part about ") + (d.common_enu ? "" : "ITRS ") + cn[a] +
                        " (estimate per epoch)",
                    ta, d.common_arcsec[a], "arcsec", kColours[a], d.common_residual_std_arcsec[a],
                    "\u00b11\u03c3 own-noise residual (" +
                        fixed(d.common_residual_std_arcsec[a], 2) + "\u2033)",
                    opt.plot_width_px);
  figure(o, "fig-common", "The common part through the night", common_svgs,
         "The rotation common to the mount at each paired epoch: the trackers' errors in Earth-"
         "fixed axes averaged with weights from their own noise (the inverse of each tracker's "
         "own covariance), so that each axis is decided by the trackers quiet about it. It "
         "still holds a residual of the own noise (dashed: its &plusmn;1&sigma;); the column "
         "means show the slow common motion (tilt, drift, clock rate) above it.");
  figure(o, "fig-common-allan", "Allan deviation of the common part",
         common_allan_plot(d, opt.plot_width_px),
         "Where the curve lies above the dashed line (the own-noise residual, averaging down as "
         "white noise) the common motion dominates at that averaging time.");
}

/// Each pair's inter-boresight angle through the night.
void write_angle_figure(std::ostringstream& o, const JointReportData& d, const TimeAxis& ta,
                        const JointReportOptions& opt) {
  const json& doc = d.doc;
  std::string angle_svgs;
  for (std::size_t p = 0; p < d.angle_dev_arcsec.size(); ++p) {
    const json& pj = doc["pairs"][p];
    const std::size_t a = pj["a"].get<std::size_t>(), b = pj["b"].get<std::size_t>();
    angle_svgs += series_plot(
        "plot-angle-" + std::to_string(a) + "-" + std::to_string(b),
        "Inter-boresight angle " + doc["trackers"][a]["name"].get<std::string>() + " \u2013 " +
            doc["trackers"][b]["name"].get<std::string>() + " minus its mean (" +
            fixed(pj["inter_boresight_angle_arcsec"]["mean"].get<double>() / 3600.0, 4) + "\u00b0)",
        ta, d.angle_dev_arcsec[p], "arcsec", kColours[p % 3], 0.0, {}, opt.plot_width_px);
  }
  figure(o, "fig-angles", "Inter-boresight angles through the night", angle_svgs,
         "The angle between two trackers' boresights at every paired epoch, minus its mean: free "
         "of the common part, it holds the two trackers' cross-boresight noise; a trend is the "
         "mount deforming between them (the pair's frame drift in the table).");
}

}  // namespace

std::string render_joint_report_html(const JointReportData& d, const JointReportOptions& opt) {
  const json& doc = d.doc;
  std::ostringstream o;
  write_joint_head(o, doc, opt);
  write_verdict_table(o, doc);
  write_axis_table(o, doc);
  write_common_and_pairs(o, doc);
  write_std_figure(o, d, opt);
  const TimeAxis ta = time_axis_of(d);
  write_common_figures(o, d, ta, opt);
  write_angle_figure(o, d, ta, opt);
  o << "<footer>nightsky-report --joint &middot; nightsky-joint/1 (docs/joint-json-extensions.md)"
       " &middot; method: docs/method.md section 11</footer>\n</main></body></html>\n";
  return o.str();
}

}  // namespace nightsky
