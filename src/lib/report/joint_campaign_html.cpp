// The joint campaign page (joint_campaign_html.hpp): from the nightsky-joint-campaign/1 document
// alone, with the joint page's cells and std plot (joint_page_parts.hpp).
#include "nightsky/report/joint_campaign_html.hpp"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "joint_page_parts.hpp"
#include "nightsky/report/svg_plot.hpp"
#include "report_css.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;
using joint_page::at;
using joint_page::figure_cell;
using joint_page::num;
using joint_page::StdGroup;
using joint_page::verdict_cell;
using svg::escape;

constexpr const char* kAxes[3] = {"x", "y", "z"};
constexpr const char* kEnu[3] = {"east", "north", "up"};

std::string text_of(const json& v, const char* fallback = "n/a") {
  return v.is_string() ? v.get<std::string>() : std::string(fallback);
}

/// A state directory's short name (its last path component).
std::string tracker_label(const json& doc, std::size_t k) {
  std::string p = doc["inputs"][k].get<std::string>();
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  const std::string name = std::filesystem::path(p).filename().string();
  return name.empty() ? p : name;
}

/// "s1" or "s1 + s2" (a night split into sessions).
std::string sessions_of(const json& member) {
  std::string s;
  for (const auto& x : at(member, "sessions"))
    s += (s.empty() ? "" : " + ") + x["session"].get<std::string>();
  return s.empty() ? text_of(at(member, "session")) : s;
}

/// The joint document's tracker entry of state directory k in a night, or null.
const json& tracker_in(const json& night, std::size_t k) {
  static const json null_json;
  const json& members = night["members"];
  const json& joint = night["joint"];
  for (std::size_t i = 0; i < members.size(); ++i)
    if (members[i]["tracker"].get<std::size_t>() == k && joint.is_object() &&
        i < joint["trackers"].size())
      return joint["trackers"][i];
  return null_json;
}

/// Verdict counts over the nights: "pass 2, fail 0, inconclusive 1, none 0".
std::string tally(const std::vector<std::string>& results) {
  std::string t;
  for (const char* r : {"pass", "fail", "inconclusive", "none"})
    t += (t.empty() ? "" : ", ") + std::string(r) + " " +
         std::to_string(std::count(results.begin(), results.end(), r));
  return t;
}

/// The page's head, title and the line naming the trackers and counting the nights.
void write_page_head(std::ostream& o, const json& doc, const JointCampaignPageOptions& opt) {
  const json& nights = doc["nights"];
  const std::size_t nt = doc["inputs"].size();
  write_page_start(o, opt.title,
                   {report_page_css(), campaign_page_css(), joint_page::kBoldValueCss});
  for (std::size_t k = 0; k < nt; ++k)
    o << (k ? ", " : "trackers: ") << escape(tracker_label(doc, k)) << " (<code>"
      << escape(doc["inputs"][k].get<std::string>()) << "</code>)";
  o << " &middot; <span id=\"jc-count\">" << nights.size() << "</span> joint nights, "
    << doc["unpaired"].size() << " without a joint night, " << doc["errors"].size()
    << " not analysed</p>\n";
}

/// "Joint nights": one row per night with its common part's figures.
void write_nights_table(std::ostream& o, const json& doc, const JointCampaignPageOptions& opt) {
  const json& nights = doc["nights"];
  bool enu = false;
  for (const auto& n : nights) enu = enu || at(at(n["joint"], "common"), "east").is_object();
  o << "<h2>Joint nights</h2>\n<table id=\"jc-nights\"><tr><th class=\"l\">night</th>"
       "<th class=\"l\">span (UTC)</th><th class=\"l\">sessions per tracker</th><th>epochs</th>"
       "<th>common x</th><th>common y</th><th>common z</th>"
    << (enu ? "<th>common east</th><th>common north</th><th>common up</th>" : "") << "</tr>\n";
  for (std::size_t i = 0; i < nights.size(); ++i) {
    const json& n = nights[i];
    const json& j = n["joint"];
    const std::string N = std::to_string(i + 1);
    o << "<tr><td class=\"l\">";
    if (i < opt.night_pages.size() && !opt.night_pages[i].empty())
      o << "<a id=\"jc-night-" << N << "-page\" href=\"" << escape(opt.night_pages[i])
        << "\">night " << N << "</a>";
    else
      o << "night " << N;
    o << "</td><td class=\"l\">" << escape(text_of(at(at(j, "span"), "first_utc"))) << " &ndash; "
      << escape(text_of(at(at(j, "span"), "last_utc"))) << "</td><td class=\"l\">";
    for (const auto& m : n["members"])
      o << escape(tracker_label(doc, m["tracker"].get<std::size_t>())) << ": "
        << escape(sessions_of(m)) << "<br>";
    o << "</td>";
    if (!n["error"].is_null()) {
      o << "<td class=\"failed\" colspan=\"" << (enu ? 7 : 4)
        << "\">no joint figures: " << escape(n["error"].get<std::string>()) << "</td></tr>\n";
      continue;
    }
    o << "<td id=\"jc-epochs-" << N << "\">" << at(j, "epochs").get<std::uint64_t>() << "</td>";
    for (std::size_t a = 0; a < (enu ? 6u : 3u); ++a) {
      const char* name = a < 3 ? kAxes[a] : kEnu[a - 3];
      o << figure_cell(at(j["common"], name), "jc-common-" + N + "-" + name);
    }
    o << "</tr>\n";
  }
  o << "</table>\n";
}

/// The figure of the common part's std per night and ITRS axis.
void write_common_plot(std::ostream& o, const json& nights, const JointCampaignPageOptions& opt) {
  std::vector<StdGroup> common_groups;
  for (std::size_t i = 0; i < nights.size(); ++i)
    for (std::size_t a = 0; a < 3; ++a)
      common_groups.push_back({"night " + std::to_string(i + 1) + " " + kAxes[a], nullptr,
                               &at(at(nights[i]["joint"], "common"), kAxes[a]),
                               a == 0 ? 0.5 : 0.0});
  joint_page::StdPlotLabels common_labels;
  common_labels.x = "night, ITRS axis";
  common_labels.hat = "common part (95 %)";
  common_labels.bound = "common: upper bound";
  o << "<figure>"
    << joint_page::std_plot("plot-jc-common",
                            "The common part's std per night (mount, clock, environment)",
                            common_groups, 0.0, opt.plot_width_px, common_labels)
    << "<figcaption>Per joint night and ITRS axis, the std of the rotation common to the mount "
       "with its 95 % interval (docs/method.md section 11); a variance too small to be "
       "significant is drawn as a bar up to its upper bound.</figcaption></figure>\n";
}

/// "Verdicts per tracker": each tracker's verdicts counted over the nights.
void write_verdict_tally(std::ostream& o, const json& doc) {
  const json& nights = doc["nights"];
  const std::size_t nt = doc["inputs"].size();
  o << "<h2>Verdicts per tracker</h2>\n<table id=\"jc-verdicts\"><tr><th class=\"l\">tracker"
       "</th><th>joint nights</th><th>single-tracker verdicts<br><small>(mount and environment "
       "included)</small></th><th>verdicts on its own noise<br><small>(common part removed)"
       "</small></th></tr>\n";
  for (std::size_t k = 0; k < nt; ++k) {
    std::vector<std::string> single, own;
    for (const auto& n : nights) {
      const json& t = tracker_in(n, k);
      if (!t.is_object()) continue;
      single.push_back(text_of(at(at(t["verdict"], "single"), "result"), "none"));
      own.push_back(text_of(at(at(t["verdict"], "own"), "result"), "none"));
    }
    o << "<tr><td class=\"l\"><a href=\"#jc-tracker-" << k << "\">" << escape(tracker_label(doc, k))
      << "</a></td><td id=\"jc-nights-of-" << k << "\">" << single.size()
      << "</td><td id=\"jc-tally-single-" << k << "\">" << tally(single)
      << "</td><td id=\"jc-tally-own-" << k << "\">" << tally(own) << "</td></tr>\n";
  }
  o << "</table>\n";
}

/// Tracker k's section: its figures and verdicts per night and axis, and their two plots.
void write_tracker_section(std::ostream& o, const json& doc, std::size_t k,
                           const JointCampaignPageOptions& opt) {
  const json& nights = doc["nights"];
  const std::string K = std::to_string(k);
  json spec;
  o << "<section class=\"night\" id=\"jc-tracker-" << K << "\"><h2>Tracker " << K << ": "
    << escape(tracker_label(doc, k)) << "</h2>\n<table id=\"jc-tracker-" << K
    << "-table\"><tr><th class=\"l\">night</th><th class=\"l\">sessions</th><th>axis</th>"
       "<th>spec</th><th>single</th><th>own noise</th><th>verdict single</th>"
       "<th>verdict own</th></tr>\n";
  std::vector<StdGroup> cross, bore;
  for (std::size_t i = 0; i < nights.size(); ++i) {
    const json& t = tracker_in(nights[i], k);
    if (!t.is_object()) continue;
    const std::string N = std::to_string(i + 1);
    const json& vs = at(t["verdict"], "single");
    const json& vo = at(t["verdict"], "own");
    if (spec.is_null()) spec = at(vs, "spec_1sigma_arcsec");
    std::string sessions;
    for (const auto& m : nights[i]["members"])
      if (m["tracker"].get<std::size_t>() == k) sessions = sessions_of(m);
    for (std::size_t a = 0; a < 3; ++a) {
      const char* ax = kAxes[a];
      o << "<tr>";
      if (a == 0)
        o << "<td class=\"l\" rowspan=\"3\">night " << N << "</td><td class=\"l\" rowspan=\"3\">"
          << escape(sessions) << "</td>";
      o << "<td>" << ax << "</td><td>" << num(at(at(vs, "spec_1sigma_arcsec"), ax), 1) << "</td>"
        << figure_cell(t["single"][ax], "jc-single-" + K + "-" + N + "-" + ax)
        << figure_cell(at(t["own"], ax), "jc-own-" + K + "-" + N + "-" + ax);
      const std::string rs = joint_page::axis_result(vs, ax);
      const std::string ro = joint_page::axis_result(vo, ax);
      o << "<td class=\"" << joint_page::result_class(rs) << "\">" << escape(rs)
        << "</td><td class=\"" << joint_page::result_class(ro) << "\">" << escape(ro)
        << "</td></tr>\n";
      (a == 2 ? bore : cross)
          .push_back({"night " + N + " " + ax, &t["single"][ax], &at(t["own"], ax),
                      a == 0 || a == 2 ? 0.5 : 0.0});
    }
    o << "<tr><td class=\"l\" colspan=\"6\">night " << N << ", whole verdict</td>"
      << verdict_cell(vs, "jc-verdict-single-" + K + "-" + N)
      << verdict_cell(vo, "jc-verdict-own-" + K + "-" + N) << "</tr>\n";
  }
  o << "</table>\n";
  const double spec_cross = at(spec, "x").is_number() ? spec["x"].get<double>() : 0.0;
  const double spec_bore = at(spec, "z").is_number() ? spec["z"].get<double>() : 0.0;
  joint_page::StdPlotLabels labels;
  labels.x = "night, body axis";
  o << "<figure>"
    << joint_page::std_plot("plot-jc-tracker-" + K + "-cross",
                            "Cross-boresight axes (x, y) per night", cross, spec_cross,
                            opt.plot_width_px, labels)
    << joint_page::std_plot("plot-jc-tracker-" + K + "-boresight",
                            "About the boresight (z) per night", bore, spec_bore, opt.plot_width_px,
                            labels)
    << "<figcaption>Per night and axis: left (purple) the single-tracker std over all its "
       "samples, which holds the common part; right (blue) its own noise from that night's "
       "joint figures, each with its 95 % interval (orange: an upper bound). Red dashed: the "
       "specified 1&sigma; (its [spec]).</figcaption></figure>\n</section>\n";
}

/// "Nights without a joint night" and, if any, the inputs not analysed.
void write_unpaired_and_errors(std::ostream& o, const json& doc) {
  o << "<h2>Nights without a joint night</h2>\n";
  if (doc["unpaired"].empty()) {
    o << "<p id=\"jc-unpaired-none\">None: every tracker's night had another tracker's beside "
         "it.</p>\n";
  } else {
    o << "<table id=\"jc-unpaired\"><tr><th class=\"l\">tracker</th><th class=\"l\">sessions"
         "</th><th class=\"l\">span (UTC)</th><th class=\"l\">why</th></tr>\n";
    for (const auto& u : doc["unpaired"])
      o << "<tr><td class=\"l\">" << escape(tracker_label(doc, u["tracker"].get<std::size_t>()))
        << "</td><td class=\"l\">" << escape(sessions_of(u)) << "</td><td class=\"l\">"
        << escape(text_of(u["first_utc"])) << " &ndash; " << escape(text_of(u["last_utc"]))
        << "</td><td class=\"l reason\">" << escape(text_of(at(u, "reason"))) << "</td></tr>\n";
    o << "</table>\n";
  }
  if (!doc["errors"].empty()) {
    o << "<h2>Not analysed</h2>\n<ul id=\"jc-errors\">\n";
    for (const auto& e : doc["errors"])
      o << "<li class=\"reason\">" << escape(e.get<std::string>()) << "</li>\n";
    o << "</ul>\n";
  }
}

}  // namespace

std::string render_joint_campaign_html(const json& doc, const JointCampaignPageOptions& opt) {
  std::ostringstream o;
  write_page_head(o, doc, opt);
  write_nights_table(o, doc, opt);
  write_common_plot(o, doc["nights"], opt);
  write_verdict_tally(o, doc);
  for (std::size_t k = 0; k < doc["inputs"].size(); ++k) write_tracker_section(o, doc, k, opt);
  write_unpaired_and_errors(o, doc);
  o << "<footer>nightsky " << NIGHTSKY_VERSION
    << "; the figures are those of nightsky-replay --campaign --joint --json "
       "(nightsky-joint-campaign/1, docs/joint-json-extensions.md); method: docs/method.md "
       "section 11.</footer>\n</main></body></html>\n";
  return o.str();
}

}  // namespace nightsky
