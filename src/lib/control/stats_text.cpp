#include "nightsky/control/stats_text.hpp"

#include <cstdio>
#include <sstream>

namespace nightsky {

using json = nlohmann::json;

namespace {

std::string fmt(const nlohmann::json& v, const char* f = "%.3f") {
  if (!v.is_number()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v.get<double>());
  return buf;
}

/// "marks  N (M older not kept)" and the last few with their times.
void format_marks_text(const nlohmann::json& s, std::ostringstream& o) {
  const auto it = s.find("marks");
  if (it == s.end() || !it->is_array()) return;
  const auto& marks = *it;
  const auto count = [&](const char* key, std::uint64_t fallback) {
    const auto k = s.find(key);
    return k != s.end() && k->is_number_unsigned() ? k->get<std::uint64_t>() : fallback;
  };
  const std::uint64_t total = count("marks_total", marks.size());
  const std::uint64_t dropped = count("marks_dropped", 0);
  if (total == 0) return;
  o << "  marks      " << total;
  if (dropped > 0) o << " (" << dropped << " oldest not kept)";
  if (marks.empty()) {
    o << "\n";
    return;
  }
  constexpr std::size_t kShown = 5;
  const std::size_t first = marks.size() > kShown ? marks.size() - kShown : 0;
  o << (first > 0 ? "; the last " + std::to_string(kShown) + ":" : ":") << "\n";
  for (std::size_t i = first; i < marks.size(); ++i) {
    const auto& m = marks[i];
    o << "    " << (m.contains("utc") && m["utc"].is_string() ? m["utc"].get<std::string>() : "-")
      << "  " << (m.contains("text") && m["text"].is_string() ? m["text"].get<std::string>() : "")
      << "\n";
  }
}

constexpr const char* kKeys[3] = {"x", "y", "z"};

/// Source, span, samples, link and the aberration correction.
void format_summary_head_text(const nlohmann::json& s, std::ostringstream& o) {
  const auto& smp = s["samples"];
  o << "nightsky " << s.value("source", "") << " summary\n";
  o << "  span       " << (s["first_utc"].is_string() ? s["first_utc"].get<std::string>() : "-")
    << " .. " << (s["last_utc"].is_string() ? s["last_utc"].get<std::string>() : "-") << "  ("
    << fmt(s["span_s"], "%.1f") << " s)\n";
  o << "  samples    " << smp["accepted"].get<std::uint64_t>() << " accepted; rejected:";
  for (const auto& [k, v] : smp["rejected"].items()) o << ' ' << k << ' ' << v.get<std::uint64_t>();
  o << "\n  link       " << s["link"]["bad_frames"].get<std::uint64_t>() << " bad frames\n";
  o << "  aberration " << s["corrections"]["aberration"].get<std::string>() << "\n\n";
}

/// The error table: one row per axis, and the cross-boresight line.
void format_error_table_text(const nlohmann::json& s, std::ostringstream& o) {
  // The header by the rows' own format, so that each title sits right-aligned over its column.
  constexpr const char* kRow = "%-21s %9s %9s %9s %9s %9s   %-20s %9s\n";
  {
    char header[200];
    std::snprintf(header, sizeof header, kRow, "  error (arcsec)", "mean", "rms", "std", "3-sigma",
                  "max|e|", "std 95 % interval", "n_eff");
    o << header;
  }
  const auto& e = s["error_arcsec"];
  const char* label[3] = {"  x (cross-boresight)", "  y (cross-boresight)",
                          "  z (about boresight)"};
  const auto ci_text = [](const nlohmann::json& a) {
    const auto it = a.find("std_ci95");
    if (it == a.end() || !it->is_array() || it->size() != 2) return std::string("-");
    // Appended, not "[" + ...: GCC 12 at -O3 warns falsely (-Wrestrict) on a literal + string.
    return std::string("[").append(fmt((*it)[0])).append(", ").append(fmt((*it)[1])).append("]");
  };
  for (int k = 0; k < 3; ++k) {
    const auto& a = e[kKeys[k]];
    char line[200];
    std::snprintf(line, sizeof line, kRow, label[k], fmt(a["mean"]).c_str(), fmt(a["rms"]).c_str(),
                  fmt(a["std"]).c_str(), fmt(a["three_sigma"]).c_str(), fmt(a["max_abs"]).c_str(),
                  ci_text(a).c_str(), fmt(a.value("n_eff", nlohmann::json()), "%.0f").c_str());
    o << line;
  }
  o << "  cross-boresight     rms " << fmt(e["cross_boresight"]["rms"]) << "   3-sigma "
    << fmt(e["cross_boresight"]["three_sigma"]) << "\n";
}

/// The verdict per axis against the specification, and its reasons.
void format_verdict_text(const nlohmann::json& s, std::ostringstream& o) {
  if (!s.contains("verdict")) return;
  const auto& v = s["verdict"];
  o << "  verdict (95 %)      " << v.value("result", "none");
  for (const char* k : kKeys) {
    const auto& a = v[k];
    o << "   " << k << " " << a.value("result", "none");
    if (a.value("result", "") == "inconclusive") {
      const auto& h = a["hours_to_conclusive"];
      o << (h.is_number() ? " (" + fmt(h, "%.1f") + " h more)" : std::string(" (never)"));
    }
  }
  o << "   [spec " << fmt(v["spec_1sigma_arcsec"]["x"], "%g") << "\" / "
    << fmt(v["spec_1sigma_arcsec"]["z"], "%g") << "\" 1-sigma]\n";
  for (const auto& r : v["reasons"]) o << "  !! " << r.get<std::string>() << "\n";
}

/// The error classes per axis, their reasons and the thermal slope.
void format_error_classes_text(const nlohmann::json& s, std::ostringstream& o) {
  if (!s.contains("error_classes_arcsec") || !s["error_classes_arcsec"].is_object()) return;
  const auto& c = s["error_classes_arcsec"];
  o << "  error classes (arcsec, std)  temporal     pixel       fov      slow     total"
       "   [tau_px "
    << fmt(c["tau_px_s"], "%.2f") << " s, tau_fov " << fmt(c["tau_fov_s"], "%.0f") << " s]\n";
  const json& ci =
      s.contains("error_classes_ci95_arcsec") ? s["error_classes_ci95_arcsec"] : json(nullptr);
  for (const char* k : kKeys) {
    const auto& a = c[k];
    // A class that is not significant is shown as "< upper bound", never as a bare number.
    const auto cls = [&](const char* key) {
      const json* iv = ci.is_object() && ci[k].is_object() ? &ci[k][key] : nullptr;
      if (iv && iv->is_object() && !iv->value("significant", true))
        return std::string("<").append(fmt((*iv)["upper_bound"]));
      return fmt(a[key]);
    };
    char line[200];
    std::snprintf(line, sizeof line, "    %s %24s %9s %9s %9s %9s\n", k,
                  cls("temporal_noise").c_str(), cls("pixel_spatial").c_str(),
                  cls("fov_spatial").c_str(), cls("slow").c_str(), fmt(a["total"]).c_str());
    o << line;
  }
  o << "    (\"<u\": not significant, the class's 95 % upper bound; docs/method.md section 10)\n";
  for (const auto& [cls, why] : c["reasons"].items())
    o << "    (" << cls << ": " << why.get<std::string>() << ")\n";
  if (c.contains("thermal")) {
    o << "  thermal slope (arcsec/degC)";
    for (const char* k : kKeys) {
      const auto& t = c["thermal"][k];
      o << "   " << k << " " << fmt(t["slope_arcsec_per_degC"]) << " [" << fmt(t["ci95"][0]) << ", "
        << fmt(t["ci95"][1]) << "]";
    }
    o << "\n";
  }
}

/// The paper's axis angles, the earth-rate check and the declination std.
void format_earth_text(const nlohmann::json& s, std::ostringstream& o) {
  const auto& aa = s["axis_angle_arcsec"];
  o << "  paper axis angles   alpha " << fmt(aa["x"]["rms"]) << "  beta " << fmt(aa["y"]["rms"])
    << "  epsilon " << fmt(aa["z"]["rms"]) << " (rms)\n\n";
  const auto& er = s["earth_rate"];
  o << "  earth rate  measured " << fmt(er["measured_rad_s"], "%.9e") << " rad/s, reference "
    << fmt(er["reference_rad_s"], "%.9e") << ", relative error "
    << fmt(er["relative_error"], "%.2e") << "  [" << er.value("check", "") << "]\n";
  if (!er.value("reason", "").empty()) o << "  !! " << er["reason"].get<std::string>() << "\n";
  o << "  dec std (arcsec)    x " << fmt(s["axes"]["x"]["dec_std_arcsec"]) << "  y "
    << fmt(s["axes"]["y"]["dec_std_arcsec"]) << "  z " << fmt(s["axes"]["z"]["dec_std_arcsec"])
    << "\n";
}

/// The clock's steps and each segment's figures.
void format_clock_segments_text(const nlohmann::json& s, std::ostringstream& o) {
  const auto cs = s.find("clock_segments");
  if (cs == s.end() || !cs->is_object()) return;
  o << "  clock      " << cs->value("steps", 0) << " step(s): figures above are of segment "
    << cs->value("headline", 0) << " (" << cs->value("headline_rule", "") << ")\n";
  for (const auto& g : (*cs)["segments"]) {
    const auto& ge = g["error_arcsec"];
    o << "    segment " << g.value("index", 0) << ": "
      << (g["step_before_s"].is_number() ? "after a step of " + fmt(g["step_before_s"], "%+.3f") +
                                               " s at " + g["began_utc"].get<std::string>()
                                         : std::string("from the start"))
      << ", " << g["samples"]["accepted"].get<std::uint64_t>() << " accepted, x std "
      << fmt(ge["x"]["std"]) << "  y std " << fmt(ge["y"]["std"]) << "  z std "
      << fmt(ge["z"]["std"]) << "\n";
  }
}

/// The windows' figures.
void format_windows_text(const nlohmann::json& s, std::ostringstream& o) {
  if (!s.contains("windows")) return;
  for (const auto& [name, w] : s["windows"].items()) {
    o << "  " << name << " (" << w["samples"].get<std::uint64_t>() << " samples): x std "
      << fmt(w["error_arcsec"]["x"]["std"]) << "  y std " << fmt(w["error_arcsec"]["y"]["std"])
      << "  z std " << fmt(w["error_arcsec"]["z"]["std"]) << "\n";
  }
}

}  // namespace

std::string format_stats_text(const nlohmann::json& s) {
  std::ostringstream o;
  format_summary_head_text(s, o);
  format_error_table_text(s, o);
  format_verdict_text(s, o);
  format_error_classes_text(s, o);
  format_earth_text(s, o);
  format_marks_text(s, o);
  format_clock_segments_text(s, o);
  format_windows_text(s, o);
  return o.str();
}

}  // namespace nightsky
