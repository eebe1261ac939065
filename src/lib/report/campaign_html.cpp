// The campaign page: drawn from the campaign document alone, so that it shows exactly what
// `nightsky-replay --campaign --json` prints.
#include "nightsky/report/campaign_html.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

#include "nightsky/campaign/campaign_json.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/report/svg_plot.hpp"
#include "report_css.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;
using svg::escape;
using svg::fixed;

constexpr const char* kAxes[3] = {"x", "y", "z"};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

constexpr const char* kCampaignCss = R"css(
td.failed{color:#7f1d1d;text-align:left;white-space:normal}
section.night{background:#fff;border:1px solid var(--line);border-radius:6px;padding:4px 14px 10px;margin:14px 0}
section.night h2{border:none}
.reason{color:#7f1d1d;font-family:monospace;white-space:pre-wrap}
)css";

std::string num_text(const json& v, int decimals) {
  return v.is_number() ? fixed(v.get<double>(), decimals) : std::string("n/a");
}

std::string num_text(const std::optional<double>& v, int decimals) {
  return v ? fixed(*v, decimals) : std::string("n/a");
}

/// "[lo, hi]" of a 95 % interval, `none` without one.
std::string interval_text(const std::optional<std::array<double, 2>>& ci, int decimals) {
  if (!ci) return {};
  return std::string("[")
      .append(fixed((*ci)[0], decimals))
      .append(", ")
      .append(fixed((*ci)[1], decimals))
      .append("]");
}

std::string std_cell(const StatsAxisError& axis) {
  std::string s = num_text(axis.std, 2);
  if (axis.std_ci95) s += " " + interval_text(axis.std_ci95, 2);
  return s;
}

std::string date_of(const StatsSnapshot& stats) {
  return stats.first_utc ? stats.first_utc->substr(0, 10) : std::string("n/a");
}

std::string verdict_of(const StatsSnapshot& stats) {
  return stats.verdict ? stats.verdict->result : std::string("none");
}

std::string axis_verdict_of(const StatsSnapshot& stats, std::size_t k) {
  return stats.verdict ? (*stats.verdict)[k].result : std::string("none");
}

/// Each night's stats document read once (nullopt: the night was not analysed).
std::vector<std::optional<StatsSnapshot>> nights_stats(const json& nights) {
  std::vector<std::optional<StatsSnapshot>> out;
  for (std::size_t i = 0; i < nights.size(); ++i)
    out.push_back(nights[i].value("ok", false)
                      ? std::optional<StatsSnapshot>(campaign_night_stats(nights[i], i))
                      : std::nullopt);
  return out;
}

std::string verdict_class(const std::string& v) {
  return v == "pass" ? "pass" : v == "fail" ? "fail" : "na";
}

/// Days since the first analysed night's start, per night (NaN: failed or no time).
std::vector<double> night_days(const std::vector<std::optional<StatsSnapshot>>& stats) {
  std::vector<double> d;
  std::optional<double> t0;
  for (const auto& s : stats) {
    double v = kNaN;
    if (s && s->first_utc)
      if (auto t = parse_utc_iso(*s->first_utc)) {
        v = static_cast<double>(t->ns) * 1e-9 / 86400.0;
        if (!t0) t0 = v;
        v -= *t0;
      }
    d.push_back(v);
  }
  return d;
}

std::string std_plot(const json& c, const std::vector<double>& days, int width) {
  svg::Plot p("plot-campaign-std", width, 340);
  p.set_title("Per-night std per axis, with its 95 % interval");
  svg::Range xr = svg::finite_range(days);
  svg::Range yr{kNaN, kNaN};
  const json& s = c["summary"]["std_arcsec"];
  for (const char* k : kAxes)
    for (const json& ci : s[k]["ci95"])
      if (ci.is_array() && ci.size() == 2)
        yr = svg::merge(yr, svg::Range{ci[0].get<double>(), ci[1].get<double>()});
  if (!xr.valid() && !std::isnan(xr.lo)) xr = {xr.lo - 0.5, xr.lo + 0.5};
  p.set_x(
      {svg::padded(xr, 0.05), svg::Scale::linear, "night start (days since the first night)", {}});
  p.set_y({svg::padded(svg::Range{std::min(0.0, yr.lo), yr.hi}, 0.05),
           svg::Scale::linear,
           "std (arcsec)",
           {}});
  std::vector<svg::LegendEntry> legend;
  bool any = false;
  for (std::size_t a = 0; a < 3; ++a) {
    const std::string cls = std::string("c-") + kAxes[a];
    std::vector<double> x, y, bx, by;
    const json& per = s[kAxes[a]]["per_night"];
    const json& ci = s[kAxes[a]]["ci95"];
    for (std::size_t i = 0; i < per.size() && i < days.size(); ++i) {
      if (!per[i].is_number() || std::isnan(days[i])) continue;
      x.push_back(days[i]);
      y.push_back(per[i].get<double>());
      if (ci[i].is_array() && ci[i].size() == 2) {
        // An error bar: a vertical segment, broken from the next by a NaN.
        bx.insert(bx.end(), {days[i], days[i], kNaN});
        by.insert(by.end(), {ci[i][0].get<double>(), ci[i][1].get<double>(), kNaN});
      }
    }
    if (x.empty()) continue;
    any = true;
    p.polyline(bx, by, "line " + cls);
    p.polyline(x, y, "ref " + cls);
    p.markers(x, y, "mk " + cls, 6.0);
    legend.push_back({"mk " + cls, std::string(kAxes[a]) + " std", svg::LegendEntry::Kind::marker});
  }
  if (!any) p.message("no analysed night");
  p.set_legend(legend);
  return p.render();
}

std::string drift_plot(const json& c, const json& nights, const std::vector<double>& days,
                       int width) {
  svg::Plot p("plot-campaign-drift", width, 300);
  p.set_title("Fixed frame drift from the previous night (angle of C_body_itrs between nights)");
  std::vector<double> x, y;
  for (const json& d : c["summary"]["frame_drift"]) {
    for (std::size_t i = 0; i < nights.size() && i < days.size(); ++i)
      if (nights[i]["session"] == d["to"] && !std::isnan(days[i])) {
        x.push_back(days[i]);
        y.push_back(d["angle_arcsec"].get<double>());
        break;
      }
  }
  svg::Range xr = svg::finite_range(days);
  if (!xr.valid() && !std::isnan(xr.lo)) xr = {xr.lo - 0.5, xr.lo + 0.5};
  svg::Range yr = svg::finite_range(y);
  p.set_x(
      {svg::padded(xr, 0.05), svg::Scale::linear, "night start (days since the first night)", {}});
  p.set_y({svg::padded(svg::Range{0.0, yr.valid() ? yr.hi : (y.empty() ? 1.0 : y[0] + 1.0)}, 0.05),
           svg::Scale::linear,
           "drift (arcsec)",
           {}});
  if (x.empty()) {
    p.message("fewer than two analysed nights");
  } else {
    p.polyline(x, y, "ref c-t");
    p.markers(x, y, "mk c-t", 6.0);
    p.set_legend({{"mk c-t", "angle from the previous night", svg::LegendEntry::Kind::marker}});
  }
  return p.render();
}

void night_section(std::ostringstream& o, const json& n, const StatsSnapshot* stats,
                   std::size_t index) {
  o << "<section class=\"night\" id=\"night-" << index << "\"><h2>Night " << index << ": "
    << escape(n["session"].get<std::string>()) << "</h2>\n<p class=\"sub\">Inputs:";
  for (const json& in : n["inputs"]) o << " <code>" << escape(in.get<std::string>()) << "</code>";
  o << "</p>\n";
  if (!stats) {
    o << "<p>Not analysed (exit status " << n.value("exit_status", 0)
      << "):</p>\n<p class=\"reason\">" << escape(n["error"].get<std::string>())
      << "</p>\n</section>\n";
    return;
  }
  const StatsSnapshot& s = *stats;
  const StatsErrorBlock& e = s.error_arcsec;
  o << "<table><tr><th class=\"l\">axis</th><th>std (arcsec)</th><th>95 % interval</th>"
       "<th>n_eff</th><th>rms</th><th>3-sigma</th><th>verdict</th></tr>\n";
  for (std::size_t k = 0; k < 3; ++k) {
    const StatsAxisError& a = e[k];
    const std::string v = axis_verdict_of(s, k);
    o << "<tr><td class=\"l\">" << kAxes[k] << "</td><td>" << num_text(a.std, 3) << "</td><td>"
      << (a.std_ci95 ? interval_text(a.std_ci95, 3) : std::string("n/a")) << "</td><td>"
      << num_text(a.n_eff, 0) << "</td><td>" << num_text(a.rms, 3) << "</td><td>"
      << num_text(a.three_sigma, 3) << "</td><td class=\"" << verdict_class(v) << "\">" << escape(v)
      << "</td></tr>\n";
  }
  o << "</table>\n<p>" << escape(s.first_utc.value_or("n/a")) << " .. "
    << escape(s.last_utc.value_or("n/a")) << "; " << s.samples.accepted << " samples accepted, "
    << s.samples.rejected.total() << " rejected; verdict <b>" << escape(verdict_of(s))
    << "</b>; Earth-rate check " << escape(s.earth_rate.check.value_or("n/a"))
    << "; cross-boresight rms " << num_text(e.cross_boresight.rms, 3) << "&Prime;.</p>\n";
  for (const json& w : n.value("warnings", json::array()))
    o << "<p class=\"note\">warning: " << escape(w.get<std::string>()) << "</p>\n";
  o << "</section>\n";
}

}  // namespace

std::string_view campaign_page_css() {
  return kCampaignCss;
}

std::string render_campaign_html(const json& c, const CampaignPageOptions& opt) {
  const json& nights = c["nights"];
  const json& sum = c["summary"];
  const std::vector<std::optional<StatsSnapshot>> stats = nights_stats(nights);
  const std::vector<double> days = night_days(stats);
  std::ostringstream o;
  write_page_start(o, opt.title, {report_page_css(), campaign_page_css()});
  o << sum["nights"].get<std::size_t>() << " nights: " << sum["ok"].get<std::size_t>()
    << " analysed, " << sum["failed"].get<std::size_t>() << " failed. Verdicts: pass "
    << sum["verdicts"]["pass"].get<int>() << ", fail " << sum["verdicts"]["fail"].get<int>()
    << ", inconclusive " << sum["verdicts"]["inconclusive"].get<int>() << ", none "
    << sum["verdicts"]["none"].get<int>() << ". Largest frame drift between nights "
    << num_text(sum["frame_drift_max_arcsec"], 2) << "&Prime;.</p>\n";

  o << "<h2>Nights</h2>\n<table id=\"campaign-nights\"><tr><th class=\"l\">night</th>"
       "<th class=\"l\">date (UTC)</th><th>span (h)</th><th>accepted</th><th>rejected</th>"
       "<th>x std [95 %] (&Prime;)</th><th>y std [95 %] (&Prime;)</th>"
       "<th>z std [95 %] (&Prime;)</th><th>verdict</th><th>temperature (&deg;C)</th></tr>\n";
  for (std::size_t i = 0; i < nights.size(); ++i) {
    const json& n = nights[i];
    o << "<tr><td class=\"l\"><a href=\"#night-" << i + 1 << "\">"
      << escape(n["session"].get<std::string>()) << "</a></td>";
    if (!n.value("ok", false)) {
      o << "<td class=\"failed\" colspan=\"9\">not analysed: "
        << escape(n["error"].get<std::string>()) << "</td></tr>\n";
      continue;
    }
    const StatsSnapshot& s = *stats[i];
    const json& t = n["temperature_degC"];
    const std::string v = verdict_of(s);
    o << "<td class=\"l\">" << escape(date_of(s)) << "</td><td>"
      << (s.span_s ? fixed(*s.span_s / 3600.0, 2) : "n/a") << "</td><td>" << s.samples.accepted
      << "</td><td>" << s.samples.rejected.total() << "</td>";
    for (std::size_t k = 0; k < 3; ++k) o << "<td>" << std_cell(s.error_arcsec[k]) << "</td>";
    o << "<td class=\"" << verdict_class(v) << "\">" << escape(v) << "</td><td>"
      << (t.is_object() ? num_text(t["min"], 1) + " .. " + num_text(t["max"], 1)
                        : std::string("n/a"))
      << "</td></tr>\n";
  }
  o << "</table>\n";

  o << "<figure>" << std_plot(c, days, opt.plot_width_px)
    << "<figcaption>Each analysed night's std per axis (markers) with its 95 % interval (bars, "
       "docs/method.md section 9); trend (least squares) x "
    << num_text(sum["std_arcsec"]["x"]["trend_arcsec_per_day"], 4) << ", y "
    << num_text(sum["std_arcsec"]["y"]["trend_arcsec_per_day"], 4) << ", z "
    << num_text(sum["std_arcsec"]["z"]["trend_arcsec_per_day"], 4)
    << " arcsec per day.</figcaption></figure>\n";
  o << "<figure>" << drift_plot(c, nights, days, opt.plot_width_px)
    << "<figcaption>The angle between consecutive analysed nights' fixed frames C_body_itrs "
       "(stats document fixed_frame.q_body_itrs): the mount's stability between nights. A "
       "night's frame is known to about its std / sqrt(n_eff).</figcaption></figure>\n";

  o << "<h2>Each night</h2>\n";
  for (std::size_t i = 0; i < nights.size(); ++i)
    night_section(o, nights[i], stats[i] ? &*stats[i] : nullptr, i + 1);
  o << "<footer>nightsky " << NIGHTSKY_VERSION
    << "; the figures are those of nightsky-replay --campaign --json (docs/campaign-json.md)."
       "</footer>\n</main></body></html>\n";
  return o.str();
}

}  // namespace nightsky
