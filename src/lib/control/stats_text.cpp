#include "nightsky/control/stats_text.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string_view>

namespace nightsky {

namespace {

/// "-" for a figure the document does not hold (null, or a non-finite number written as null).
std::string fmt(double v, const char* f = "%.3f") {
  if (std::isnan(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string fmt(const std::optional<double>& v, const char* f = "%.3f") {
  return v ? fmt(*v, f) : std::string("-");
}

/// "marks  N (M older not kept)" and the last few with their times.
void format_marks_text(const StatsSnapshot& s, std::ostringstream& o) {
  if (!s.marks) return;
  const auto& marks = *s.marks;
  const std::uint64_t total = s.marks_total.value_or(marks.size());
  const std::uint64_t dropped = s.marks_dropped.value_or(0);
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
  for (std::size_t i = first; i < marks.size(); ++i)
    o << "    " << marks[i].utc << "  " << marks[i].text << "\n";
}

constexpr const char* kKeys[3] = {"x", "y", "z"};

/// Source, span, samples, link and the aberration correction.
void format_summary_head_text(const StatsSnapshot& s, std::ostringstream& o) {
  o << "nightsky " << s.source << " summary\n";
  o << "  span       " << s.first_utc.value_or("-") << " .. " << s.last_utc.value_or("-") << "  ("
    << fmt(s.span_s, "%.1f") << " s)\n";
  o << "  samples    " << s.samples.accepted << " accepted; rejected:";
  // By name, as the document's keys are.
  std::map<std::string_view, std::uint64_t> rejected;
  for (std::size_t i = 0; i < kRejectionCount; ++i)
    rejected[kRejectionNames[i]] = s.samples.rejected.n[i];
  for (const auto& [k, v] : rejected) o << ' ' << k << ' ' << v;
  o << "\n  link       " << s.link.bad_frames << " bad frames\n";
  o << "  aberration " << s.corrections.aberration << "\n\n";
}

/// The error table: one row per axis, and the cross-boresight line.
void format_error_table_text(const StatsSnapshot& s, std::ostringstream& o) {
  // The header by the rows' own format, so that each title sits right-aligned over its column.
  constexpr const char* kRow = "%-21s %9s %9s %9s %9s %9s   %-20s %9s\n";
  {
    char header[200];
    std::snprintf(header, sizeof header, kRow, "  error (arcsec)", "mean", "rms", "std", "3-sigma",
                  "max|e|", "std 95 % interval", "n_eff");
    o << header;
  }
  const StatsErrorBlock& e = s.error_arcsec;
  const char* label[3] = {"  x (cross-boresight)", "  y (cross-boresight)",
                          "  z (about boresight)"};
  const auto ci_text = [](const StatsAxisError& a) {
    if (!a.std_ci95) return std::string("-");
    // Appended, not "[" + ...: GCC 12 at -O3 warns falsely (-Wrestrict) on a literal + string.
    return std::string("[")
        .append(fmt((*a.std_ci95)[0]))
        .append(", ")
        .append(fmt((*a.std_ci95)[1]))
        .append("]");
  };
  for (std::size_t k = 0; k < 3; ++k) {
    const StatsAxisError& a = e[k];
    char line[200];
    std::snprintf(line, sizeof line, kRow, label[k], fmt(a.mean).c_str(), fmt(a.rms).c_str(),
                  fmt(a.std).c_str(), fmt(a.three_sigma).c_str(), fmt(a.max_abs).c_str(),
                  ci_text(a).c_str(), fmt(a.n_eff, "%.0f").c_str());
    o << line;
  }
  o << "  cross-boresight     rms " << fmt(e.cross_boresight.rms) << "   3-sigma "
    << fmt(e.cross_boresight.three_sigma) << "\n";
}

/// The verdict per axis against the specification, and its reasons.
void format_verdict_text(const StatsSnapshot& s, std::ostringstream& o) {
  if (!s.verdict) return;
  const StatsVerdict& v = *s.verdict;
  o << "  verdict (95 %)      " << v.result;
  for (std::size_t k = 0; k < 3; ++k) {
    const StatsAxisVerdict& a = v[k];
    o << "   " << kKeys[k] << " " << a.result;
    if (a.result == "inconclusive") {
      o << (a.hours_to_conclusive ? " (" + fmt(a.hours_to_conclusive, "%.1f") + " h more)"
                                  : std::string(" (never)"));
    }
  }
  o << "   [spec " << fmt(v.spec_1sigma_arcsec.x, "%g") << "\" / "
    << fmt(v.spec_1sigma_arcsec.z, "%g") << "\" 1-sigma]\n";
  for (const std::string& r : v.reasons) o << "  !! " << r << "\n";
}

/// A class's std, or "<upper bound" when its interval does not exclude zero (never a bare
/// number for a class that is not significant).
std::string class_text(const std::optional<double>& value,
                       const std::optional<StatsClassInterval>& iv) {
  if (iv && !iv->significant) return std::string("<").append(fmt(iv->upper_bound));
  return fmt(value);
}

/// The error classes per axis, their reasons and the thermal slope.
void format_error_classes_text(const StatsSnapshot& s, std::ostringstream& o) {
  if (!s.error_classes_arcsec) return;
  const StatsErrorClasses& c = *s.error_classes_arcsec;
  o << "  error classes (arcsec, std)  temporal     pixel       fov      slow     total"
       "   [tau_px "
    << fmt(c.tau_px_s, "%.2f") << " s, tau_fov " << fmt(c.tau_fov_s, "%.0f") << " s]\n";
  for (std::size_t k = 0; k < 3; ++k) {
    const StatsClassesAxis& a = c[k];
    const StatsClassesCiAxis ci =
        s.error_classes_ci95_arcsec ? (*s.error_classes_ci95_arcsec)[k] : StatsClassesCiAxis{};
    char line[200];
    std::snprintf(line, sizeof line, "    %s %24s %9s %9s %9s %9s\n", kKeys[k],
                  class_text(a.temporal_noise, ci.temporal_noise).c_str(),
                  class_text(a.pixel_spatial, ci.pixel_spatial).c_str(),
                  class_text(a.fov_spatial, ci.fov_spatial).c_str(),
                  class_text(a.slow, ci.slow).c_str(), fmt(a.total).c_str());
    o << line;
  }
  o << "    (\"<u\": not significant, the class's 95 % upper bound; docs/method.md section 10)\n";
  for (const auto& [cls, why] : c.reasons) o << "    (" << cls << ": " << why << ")\n";
  if (c.thermal) {
    o << "  thermal slope (arcsec/degC)";
    for (std::size_t k = 0; k < 3; ++k) {
      const StatsThermalAxis& t = (*c.thermal)[k];
      o << "   " << kKeys[k] << " " << fmt(t.slope_arcsec_per_degC) << " [" << fmt(t.ci95[0])
        << ", " << fmt(t.ci95[1]) << "]";
    }
    o << "\n";
  }
}

/// The paper's axis angles, the earth-rate check and the declination std.
void format_earth_text(const StatsSnapshot& s, std::ostringstream& o) {
  const auto& aa = s.axis_angle_arcsec;
  o << "  paper axis angles   alpha " << fmt(aa.x.rms) << "  beta " << fmt(aa.y.rms) << "  epsilon "
    << fmt(aa.z.rms) << " (rms)\n\n";
  const StatsEarthRate& er = s.earth_rate;
  o << "  earth rate  measured " << fmt(er.measured_rad_s, "%.9e") << " rad/s, reference "
    << fmt(er.reference_rad_s, "%.9e") << ", relative error " << fmt(er.relative_error, "%.2e")
    << "  [" << er.check.value_or("") << "]\n";
  if (!er.reason.value_or("").empty()) o << "  !! " << *er.reason << "\n";
  o << "  dec std (arcsec)    x " << fmt(s.axes.x.dec_std_arcsec) << "  y "
    << fmt(s.axes.y.dec_std_arcsec) << "  z " << fmt(s.axes.z.dec_std_arcsec) << "\n";
}

/// The clock's steps and each segment's figures.
void format_clock_segments_text(const StatsSnapshot& s, std::ostringstream& o) {
  if (!s.clock_segments) return;
  const StatsClockSegments& cs = *s.clock_segments;
  o << "  clock      " << cs.steps << " step(s): figures above are of segment " << cs.headline
    << " (" << cs.headline_rule << ")\n";
  for (const StatsClockSegment& g : cs.segments) {
    const StatsErrorBlock& ge = g.error_arcsec;
    o << "    segment " << g.index << ": "
      << (g.step_before_s ? "after a step of " + fmt(g.step_before_s, "%+.3f") + " s at " +
                                g.began_utc.value_or("-")
                          : std::string("from the start"))
      << ", " << g.samples.accepted << " accepted, x std " << fmt(ge.x.std) << "  y std "
      << fmt(ge.y.std) << "  z std " << fmt(ge.z.std) << "\n";
  }
}

/// The windows' figures.
void format_windows_text(const StatsSnapshot& s, std::ostringstream& o) {
  for (const auto& [name, w] : s.windows) {
    o << "  " << name << " (" << w.samples << " samples): x std " << fmt(w.error_arcsec.x.std)
      << "  y std " << fmt(w.error_arcsec.y.std) << "  z std " << fmt(w.error_arcsec.z.std) << "\n";
  }
}

}  // namespace

std::string format_stats_text(const StatsSnapshot& s) {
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

std::string format_stats_text(const nlohmann::json& stats) {
  return format_stats_text(stats_from_json(stats));
}

}  // namespace nightsky
