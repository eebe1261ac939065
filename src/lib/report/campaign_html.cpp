// The campaign page: drawn from the campaign document alone, so that it shows exactly what
// `nightsky-replay --campaign --json` prints.
#include "nightsky/report/campaign_html.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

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

std::string std_cell(const json& axis) {
  std::string s = num_text(axis["std"], 2);
  const json& ci = axis.value("std_ci95", json(nullptr));
  if (ci.is_array() && ci.size() == 2)
    s += " [" + num_text(ci[0], 2) + ", " + num_text(ci[1], 2) + "]";
  return s;
}

std::uint64_t rejected_total(const json& stats) {
  std::uint64_t n = 0;
  for (const auto& [k, v] : stats["samples"]["rejected"].items()) n += v.get<std::uint64_t>();
  return n;
}

std::string date_of(const json& stats) {
  const json& f = stats["first_utc"];
  return f.is_string() ? f.get<std::string>().substr(0, 10) : std::string("n/a");
}

std::string verdict_class(const std::string& v) {
  return v == "pass" ? "pass" : v == "fail" ? "fail" : "na";
}

/// Days since the first analysed night's start, per night (NaN: failed or no time).
std::vector<double> night_days(const json& nights) {
  std::vector<double> d;
  std::optional<double> t0;
  for (const json& n : nights) {
    double v = kNaN;
    if (n.value("ok", false) && n["stats"]["first_utc"].is_string())
      if (auto t = parse_utc_iso(n["stats"]["first_utc"].get<std::string>())) {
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

void night_section(std::ostringstream& o, const json& n, std::size_t index) {
  o << "<section class=\"night\" id=\"night-" << index << "\"><h2>Night " << index << ": "
    << escape(n["session"].get<std::string>()) << "</h2>\n<p class=\"sub\">Inputs:";
  for (const json& in : n["inputs"]) o << " <code>" << escape(in.get<std::string>()) << "</code>";
  o << "</p>\n";
  if (!n.value("ok", false)) {
    o << "<p>Not analysed (exit status " << n.value("exit_status", 0)
      << "):</p>\n<p class=\"reason\">" << escape(n["error"].get<std::string>())
      << "</p>\n</section>\n";
    return;
  }
  const json& s = n["stats"];
  const json& e = s["error_arcsec"];
  o << "<table><tr><th class=\"l\">axis</th><th>std (arcsec)</th><th>95 % interval</th>"
       "<th>n_eff</th><th>rms</th><th>3-sigma</th><th>verdict</th></tr>\n";
  for (const char* k : kAxes) {
    const json& a = e[k];
    const json& ci = a.value("std_ci95", json(nullptr));
    const std::string v = s["verdict"][k].value("result", "none");
    o << "<tr><td class=\"l\">" << k << "</td><td>" << num_text(a["std"], 3) << "</td><td>"
      << (ci.is_array() && ci.size() == 2 ? std::string("[")
                                                .append(num_text(ci[0], 3))
                                                .append(", ")
                                                .append(num_text(ci[1], 3))
                                                .append("]")
                                          : std::string("n/a"))
      << "</td><td>" << num_text(a.value("n_eff", json(nullptr)), 0) << "</td><td>"
      << num_text(a["rms"], 3) << "</td><td>" << num_text(a["three_sigma"], 3)
      << "</td><td class=\"" << verdict_class(v) << "\">" << escape(v) << "</td></tr>\n";
  }
  o << "</table>\n<p>"
    << escape(s["first_utc"].is_string() ? s["first_utc"].get<std::string>() : "n/a") << " .. "
    << escape(s["last_utc"].is_string() ? s["last_utc"].get<std::string>() : "n/a") << "; "
    << s["samples"]["accepted"].get<std::uint64_t>() << " samples accepted, " << rejected_total(s)
    << " rejected; verdict <b>" << escape(s["verdict"].value("result", "none"))
    << "</b>; Earth-rate check " << escape(s["earth_rate"].value("check", "n/a"))
    << "; cross-boresight rms " << num_text(e["cross_boresight"]["rms"], 3) << "&Prime;.</p>\n";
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
  const std::vector<double> days = night_days(nights);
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
    const json& s = n["stats"];
    const json& t = n["temperature_degC"];
    const std::string v = s["verdict"].value("result", "none");
    o << "<td class=\"l\">" << escape(date_of(s)) << "</td><td>"
      << (s["span_s"].is_number() ? fixed(s["span_s"].get<double>() / 3600.0, 2) : "n/a")
      << "</td><td>" << s["samples"]["accepted"].get<std::uint64_t>() << "</td><td>"
      << rejected_total(s) << "</td>";
    for (const char* k : kAxes) o << "<td>" << std_cell(s["error_arcsec"][k]) << "</td>";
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
  for (std::size_t i = 0; i < nights.size(); ++i) night_section(o, nights[i], i + 1);
  o << "<footer>nightsky " << NIGHTSKY_VERSION
    << "; the figures are those of nightsky-replay --campaign --json (docs/campaign-json.md)."
       "</footer>\n</main></body></html>\n";
  return o.str();
}

}  // namespace nightsky
