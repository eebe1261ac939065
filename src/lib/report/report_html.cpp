// The report page: summary tables against the specification, then the figures
// (report_figures.cpp), with inline CSS. Self-contained: no scripts, no external resources.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "nightsky/core/units.hpp"
#include "nightsky/report/report.hpp"

#include "nightsky/estimator/verdict.hpp"
#include "nightsky/stats/stats_snapshot.hpp"
#include "report_classes.hpp"
#include "report_css.hpp"
#include "report_figures.hpp"

namespace nightsky {

namespace {

using svg::escape;
using svg::fixed;

constexpr const char* kCss = R"css(
:root{--x:#0072b2;--y:#d55e00;--z:#009e73;--t:#cc79a7;--ink:#1b1f24;--muted:#5b6470;--line:#d0d5db}
*{box-sizing:border-box}
body{margin:0;padding:24px 32px 40px;font:14px/1.45 "DejaVu Sans",Helvetica,Arial,sans-serif;color:var(--ink);background:#f4f5f7}
main{max-width:1240px;margin:0 auto}
h1{font-size:24px;margin:0 0 4px}
h2{font-size:18px;margin:28px 0 8px;border-bottom:1px solid var(--line);padding-bottom:4px}
.sub{color:var(--muted);margin:0 0 16px}
.verdict{padding:12px 16px;border-radius:6px;font-size:18px;font-weight:bold;margin:12px 0 16px}
.verdict.pass{background:#e3f4e8;color:#14532d;border:1px solid #8fd1a3}
.verdict.fail{background:#fde8e8;color:#7f1d1d;border:1px solid #f0a3a3}
.verdict.invalid{background:#fff4d6;color:#713f12;border:1px solid #e8c66d}
.verdict small{display:block;font-weight:normal;font-size:13px;margin-top:2px}
.tables{display:flex;flex-wrap:wrap;gap:16px}
.tables>div{flex:1 1 360px}
table{border-collapse:collapse;background:#fff;width:100%;font-size:13px}
th,td{border:1px solid var(--line);padding:4px 8px;text-align:right;white-space:nowrap}
th{background:#eceff3}
td.l,th.l{text-align:left;white-space:normal}
caption{text-align:left;font-weight:bold;padding:4px 0}
td.pass{color:#14532d;font-weight:bold;background:#e3f4e8}
td.fail{color:#7f1d1d;font-weight:bold;background:#fde8e8}
td.na{color:var(--muted)}
figure{margin:18px 0;background:#fff;border:1px solid var(--line);border-radius:6px;padding:10px}
figure h2{margin-top:2px}
figcaption{color:var(--muted);font-size:13px;margin:6px 4px 0}
.row{display:flex;gap:8px;justify-content:space-between}
.row svg.plot{width:33%}
.note{background:#fff;border:1px dashed var(--line);padding:10px 14px;color:var(--muted)}
footer{margin-top:28px;color:var(--muted);font-size:12px}
svg.plot{display:block;width:100%;height:auto;font:12px "DejaVu Sans",Helvetica,Arial,sans-serif}
svg.plot text{fill:var(--ink)}
svg.plot .title{font-size:13px;font-weight:bold}
svg.plot .tick,svg.plot .vlabel{font-size:11px;fill:var(--muted)}
svg.plot .msg{font-size:16px;fill:var(--muted)}
svg.plot .legend{font-size:11px}
svg.plot .area{fill:#fff}
svg.plot .frame{fill:none;stroke:#6b7280;stroke-width:1}
svg.plot .grid{fill:none;stroke:#e2e5e9;stroke-width:1}
svg.plot .grid.minor{stroke:#f1f3f5}
.c-x{fill:var(--x);stroke:var(--x)}
.c-y{fill:var(--y);stroke:var(--y)}
.c-z{fill:var(--z);stroke:var(--z)}
.c-t{fill:var(--t);stroke:var(--t)}
svg.plot .env{stroke-width:.8;stroke-linejoin:round;fill-opacity:.75}
svg.plot .line{fill:none;stroke-width:1.6}
svg.plot .ref{fill:none;stroke-width:1.2;stroke-dasharray:5 4;opacity:.7}
svg.plot path.ref:not([class*="c-"]){stroke:#444}
svg.plot .mk{stroke:none}
svg.plot .bar{stroke:none;fill-opacity:.8}
svg.plot .fit{fill:none;stroke:#111;stroke-width:1.6}
svg.plot .band3s{fill:#fde68a;fill-opacity:.35;stroke:none}
svg.plot .sigma3{fill:none;stroke:#374151;stroke-width:1.2}
svg.plot .meanline{fill:none;stroke:#4b5563;stroke-width:1}
svg.plot .spec{fill:none;stroke:#b91c1c;stroke-width:1.2;stroke-dasharray:6 4}
svg.plot .spec-cross{stroke:#1e3a8a}
svg.plot .spec-z{stroke:#065f46}
svg.plot .gap{fill:#cfd4da;stroke:none}
svg.plot .reconnect{fill:none;stroke:#b45309;stroke-width:1.4;stroke-dasharray:4 3}
svg.plot .mark{fill:none;stroke:#6d28d9;stroke-width:1.2;stroke-dasharray:2 3}
svg.plot .class-bound{fill:none;stroke:#0f766e;stroke-width:1.2;stroke-dasharray:3 3}
svg.plot .thermal-fit{fill:none;stroke:#b91c1c;stroke-width:1.4;stroke-dasharray:6 3}
.stack{display:flex;width:160px;height:12px;background:#eef0f2}
.stack span{display:block;height:12px}
.swatch{display:inline-block;width:10px;height:10px;margin-right:4px}
.cls-0{background:#0072b2}.cls-1{background:#e69f00}.cls-2{background:#009e73}
.cls-3{background:#cc79a7}
.stack span.insig{opacity:.45;background-image:repeating-linear-gradient(45deg,#fff 0 2px,transparent 2px 5px)}
td.insig{color:#6b7280}
svg.plot .err{fill:none;stroke-width:1.1}
svg.plot .r-crc{fill:#e69f00}
svg.plot .r-timeout{fill:#56b4e9}
svg.plot .r-nack{fill:#f0e442}
svg.plot .r-invalid{fill:#cc79a7}
svg.plot .r-outlier{fill:#d55e00}
svg.plot .r-clock{fill:#6b7280}
)css";

}  // namespace

std::string_view report_page_css() {
  return kCss;
}

void write_page_start(std::ostream& o, std::string_view title,
                      std::initializer_list<std::string_view> css) {
  o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
       "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>"
    << escape(title) << "</title>\n<style>";
  for (std::string_view sheet : css) o << sheet;
  o << "</style></head>\n<body><main>\n<h1>" << escape(title) << "</h1>\n<p class=\"sub\">";
}

namespace {

// The stats document's values as the tables print them. The document (StatsSnapshot) holds an
// optional value where the key may be null or absent ("n/a"), a plain one where it always has one.
std::string opt_fixed(const std::optional<double>& v, int decimals) {
  return v ? fixed(*v, decimals) : std::string("n/a");
}

std::string opt_sci(std::optional<double> v, const char* f) {
  if (!v) return "n/a";
  char buf[48];
  std::snprintf(buf, sizeof buf, f, *v);
  return buf;
}

std::string count(std::uint64_t n) {
  return std::to_string(n);
}

std::string count(const std::optional<std::uint64_t>& n) {
  return n ? std::to_string(*n) : std::string("n/a");
}

std::string duration_text(double s) {
  if (!std::isfinite(s)) return "n/a";
  const auto total = static_cast<long long>(std::llround(s));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%lld h %02lld min %02lld s (%.1f s)", total / 3600,
                (total / 60) % 60, total % 60, s);
  return buf;
}

/// "[lo, hi]" of a 95 % interval, "n/a" without one.
std::string interval_text(const std::optional<std::array<double, 2>>& ci, int decimals) {
  if (!ci) return "n/a";
  return std::string("[")
      .append(fixed((*ci)[0], decimals))
      .append(", ")
      .append(fixed((*ci)[1], decimals))
      .append("]");
}

VerdictResult verdict_result(const std::string& r) {
  for (const VerdictResult v :
       {VerdictResult::pass, VerdictResult::fail, VerdictResult::inconclusive})
    if (r == to_string(v)) return v;
  return VerdictResult::none;
}

/// The night's verdict (docs/method.md section 9) as the estimator made it: the stats document's
/// `verdict` (the replay ran under the report's configuration, [spec] included). A document
/// without a verdict is no verdict, and says why.
Verdict report_verdict(const ReportData& d) {
  Verdict v;
  v.spec_cross_boresight = d.config.spec.cross_boresight_1sigma_arcsec;
  v.spec_boresight = d.config.spec.boresight_1sigma_arcsec;
  const std::optional<StatsVerdict>& sv = d.stats.verdict;
  if (!sv) {
    v.reasons = {"the stats document has no verdict"};
    return v;
  }
  v.confidence = sv->confidence;
  v.spec_cross_boresight = sv->spec_1sigma_arcsec.x;
  v.spec_boresight = sv->spec_1sigma_arcsec.z;
  for (std::size_t k = 0; k < 3; ++k)
    v.axis[k] = AxisVerdict{verdict_result((*sv)[k].result), (*sv)[k].hours_to_conclusive,
                            (*sv)[k].reason.value_or("")};
  v.result = verdict_result(sv->result);
  v.reasons = sv->reasons;
  return v;
}

std::string axes_with(const Verdict& v, VerdictResult r) {
  std::string s;
  for (std::size_t k = 0; k < 3; ++k)
    if (v.axis[k].result == r) s += std::string(s.empty() ? "" : ", ") + report::kAxisNames[k];
  return s;
}

std::uint64_t clock_events(const StatsSnapshot& s) {
  return s.clock ? s.clock->events : 0;
}

/// What the clock did and whether its checks were on: a verdict is only as good as its time tags.
std::string clock_text(const ReportData& d) {
  const StatsSnapshot& st = d.stats;
  std::string s = d.config.clock.require_sync
                      ? "clock checks on (clock.require_sync, clock.max_error_s " +
                            opt_sci(d.config.clock.max_error_s, "%g") + " s)"
                      : "clock checks OFF (clock.require_sync = false; only clock.max_error_s " +
                            opt_sci(d.config.clock.max_error_s, "%g") + " s applies)";
  if (clock_events(st) == 0) {
    s += "; the capture records no clock state (time tags taken as they are)";
  } else {
    const StatsClock& c = *st.clock;
    s += "; " + count(c.events) + " clock records, " + count(c.unsynchronised_events) +
         " unsynchronised, worst estimated error " + opt_sci(c.worst_esterror_s, "%.3g") + " s; " +
         count(st.samples.rejected[Rejection::clock]) + " samples rejected as clock";
  }
  if (const auto& cs = st.clock_segments) {
    s += "; " + count(cs->steps) + " clock step(s): the figures are those of clock segment " +
         count(cs->headline) + ", the one with the most samples";
  }
  return s;
}

void verdict_banner(std::ostringstream& o, const ReportData& d) {
  const Verdict v = report_verdict(d);
  const std::string check = d.stats.earth_rate.check.value_or("insufficient");
  const std::string small = "<small>Earth-rate check: " + escape(check) +
                            ". 95 % intervals of each std (docs/method.md section 9). " +
                            escape(clock_text(d)) + ".</small>";
  if (check == "fail") {
    // Verdict none (issue 20): its reason names the reading the night was decoded with.
    std::string why;
    for (const auto& r : v.reasons) why += (why.empty() ? "" : "; ") + r;
    o << "<div class=\"verdict invalid\" id=\"verdict\">NO VERDICT (none) &mdash; MEASUREMENT "
         "NOT VALID: the Earth-rate check failed<small>"
      << escape(why.empty() ? d.stats.earth_rate.reason.value_or("") : why)
      << " &mdash; check the quaternion convention, the mounting and the clock before reading "
         "the figures.</small>"
      << small << "</div>\n";
    return;
  }
  switch (v.result) {
    case VerdictResult::none: {
      std::string why;
      for (const auto& r : v.reasons) why += (why.empty() ? "" : "; ") + r;
      o << "<div class=\"verdict invalid\" id=\"verdict\">NO VERDICT: "
        << escape(why.empty() ? "too few accepted samples" : why) << small << "</div>\n";
      break;
    }
    case VerdictResult::pass:
      o << "<div class=\"verdict pass\" id=\"verdict\">PASS: the 1&sigma; errors of all three "
           "axes are within the specification, 95 % intervals included"
        << small << "</div>\n";
      break;
    case VerdictResult::fail:
      o << "<div class=\"verdict fail\" id=\"verdict\">FAIL: axis "
        << escape(axes_with(v, VerdictResult::fail))
        << " above the 1&sigma; specification (the whole 95 % interval)" << small << "</div>\n";
      break;
    case VerdictResult::inconclusive: {
      double hours = 0.0;
      bool never = false;
      for (const auto& a : v.axis) {
        if (a.result != VerdictResult::inconclusive) continue;
        if (a.hours_to_conclusive)
          hours = std::max(hours, *a.hours_to_conclusive);
        else
          never = true;
      }
      o << "<div class=\"verdict invalid\" id=\"verdict\">INCONCLUSIVE: axis "
        << escape(axes_with(v, VerdictResult::inconclusive))
        << ": the 95 % interval contains the specification; "
        << (never ? std::string("the std sits at the specification, more data will not decide")
                  : "about " + fixed(hours, 1) + " h more of such data would decide")
        << small << "</div>\n";
      break;
    }
  }
}

void result_cell(std::ostringstream& o, VerdictResult r) {
  switch (r) {
    case VerdictResult::pass:
      o << "<td class=\"pass\">PASS</td>";
      break;
    case VerdictResult::fail:
      o << "<td class=\"fail\">FAIL</td>";
      break;
    case VerdictResult::inconclusive:
      o << "<td class=\"na\">INCONCLUSIVE</td>";
      break;
    default:
      o << "<td class=\"na\">n/a</td>";
  }
}

void spec_table(std::ostringstream& o, const ReportData& d) {
  const Verdict v = report_verdict(d);
  const StatsErrorBlock& e = d.stats.error_arcsec;
  static constexpr std::array<const char*, 3> kLabel = {
      "X (cross-boresight)", "Y (cross-boresight)", "Z (about the boresight, roll)"};
  o << "<table id=\"table-spec\"><caption>Errors about the fixed frame against the "
       "specification (arcsec)</caption>\n<tr><th class=\"l\">axis</th><th>mean</th>"
       "<th>1&sigma; (std)</th><th>std 95 % interval</th><th>n<sub>eff</sub></th><th>3&sigma;</th>"
       "<th>RMS</th><th>max |e|</th><th>spec 1&sigma;</th><th>std / spec</th><th>result</th>"
       "</tr>\n";
  for (std::size_t k = 0; k < 3; ++k) {
    const StatsAxisError& a = e[k];
    const double spec = k == 2 ? v.spec_boresight : v.spec_cross_boresight;
    o << "<tr><td class=\"l\">" << kLabel[k] << "</td><td>" << opt_fixed(a.mean, 3) << "</td><td>"
      << opt_fixed(a.std, 3) << "</td><td>" << interval_text(a.std_ci95, 3) << "</td><td>"
      << opt_fixed(a.n_eff, 0) << "</td><td>" << opt_fixed(a.three_sigma, 3) << "</td><td>"
      << opt_fixed(a.rms, 3) << "</td><td>" << opt_fixed(a.max_abs, 3) << "</td><td>"
      << fixed(spec, 2) << "</td><td>" << (a.std ? fixed(*a.std / spec, 3) : "n/a") << "</td>";
    result_cell(o, v.axis[k].result);
    o << "</tr>\n";
  }
  const StatsCrossBoresight& cb = e.cross_boresight;
  o << "<tr><td class=\"l\">cross-boresight combined</td><td></td><td>" << opt_fixed(cb.std, 3)
    << "</td><td></td><td>" << opt_fixed(cb.n_eff, 0) << "</td><td>" << opt_fixed(cb.three_sigma, 3)
    << "</td><td>" << opt_fixed(cb.rms, 3) << "</td><td></td><td></td><td></td><td></td></tr>\n";
  o << "</table>\n";
}

/// The rejection reasons in the order the document's object lists them (by name).
std::array<std::size_t, kRejectionCount> rejections_by_name() {
  std::array<std::size_t, kRejectionCount> order{};
  for (std::size_t i = 0; i < kRejectionCount; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [](std::size_t a, std::size_t b) { return kRejectionNames[a] < kRejectionNames[b]; });
  return order;
}

void samples_table(std::ostringstream& o, const ReportData& d) {
  const StatsSamples& s = d.stats.samples;
  const StatsLink& l = d.stats.link;
  o << "<table id=\"table-samples\"><caption>Samples</caption>\n";
  o << "<tr><td class=\"l\">accepted (estimator)</td><td>" << count(s.accepted) << "</td></tr>\n";
  for (const std::size_t i : rejections_by_name())
    o << "<tr><td class=\"l\">rejected: " << escape(kRejectionNames[i]) << "</td><td>"
      << count(s.rejected.n[i]) << "</td></tr>\n";
  o << "<tr><td class=\"l\">rejected in all</td><td>" << s.rejected.total() << "</td></tr>\n";
  o << "<tr><td class=\"l\">plotted (error about the final frame within the gate)</td><td>"
    << d.t_s.size() << "</td></tr>\n";
  o << "<tr><td class=\"l\">link: bad frames / CRC errors</td><td>" << count(l.bad_frames) << " / "
    << count(l.crc_errors) << "</td></tr>\n";
  o << "<tr><td class=\"l\">link resets (link closed, end of each file)</td><td>" << count(l.resets)
    << "</td></tr>\n";
  o << "</table>\n";
}

void run_table(std::ostringstream& o, const ReportData& d) {
  const StatsSnapshot& st = d.stats;
  const StatsCorrections& c = st.corrections;
  double gap_s = 0.0;
  for (const ReportGap& g : d.gaps) gap_s += g.end_s - g.begin_s;
  o << "<table id=\"table-run\"><caption>Night</caption>\n";
  o << "<tr><td class=\"l\">first / last accepted sample (UTC)</td><td>"
    << escape(st.first_utc.value_or("n/a")) << "<br>" << escape(st.last_utc.value_or("n/a"))
    << "</td></tr>\n";
  o << "<tr><td class=\"l\">span</td><td>" << (st.span_s ? duration_text(*st.span_s) : "n/a")
    << "</td></tr>\n";
  o << "<tr><td class=\"l\">nominal sample period</td><td>"
    << (d.period_s > 0.0 ? fixed(d.period_s, 3) + " s (" + fixed(1.0 / d.period_s, 2) + " Hz)"
                         : std::string("n/a"))
    << "</td></tr>\n";
  o << "<tr><td class=\"l\">gaps &gt; " << fixed(ReportData::kGapPeriods, 0)
    << " periods / reconnects</td><td>" << d.gaps.size() << " (" << fixed(gap_s, 1) << " s) / "
    << d.reconnect_t_s.size() << "</td></tr>\n";
  o << "<tr><td class=\"l\">corrections</td><td>aberration " << escape(c.aberration)
    << ", inertial frame " << escape(c.inertial_frame.value_or("n/a")) << "<br>DUT1 "
    << opt_fixed(c.dut1_s, 3) << " s, polar motion "
    << (c.polar_motion_arcsec ? fixed((*c.polar_motion_arcsec)[0], 3) + "\u2033, " +
                                    fixed((*c.polar_motion_arcsec)[1], 3) + "\u2033"
                              : std::string("n/a"))
    << "</td></tr>\n";
  const std::optional<StatsTracker>& tr = st.tracker;
  const std::string ident = tr ? tr->ident : std::string();
  o << "<tr><td class=\"l\">tracker</td><td>"
    << escape(ident.empty() ? std::string("(no PING reply)") : ident) << "<br>"
    << escape(tr ? tr->quaternion_order : std::string("n/a")) << ", "
    << escape(tr ? tr->quaternion_direction : std::string("n/a")) << "</td></tr>\n";
  o << "<tr><td class=\"l\">outlier gate</td><td>"
    << fixed(d.config.estimator.outlier_gate_arcsec, 1) << "\u2033</td></tr>\n";
  o << "</table>\n";
}

/// The clock table's rows of the clock segments (docs/method.md, "Clock steps"): each segment
/// measured in its own time base.
void clock_segment_rows(std::ostringstream& o, const StatsClockSegments& cs) {
  o << "<tr><td class=\"l\">clock steps</td><td>" << count(cs.steps)
    << " (figures and plots: segment " << count(cs.headline)
    << ", the one with the most accepted samples)</td></tr>\n";
  for (const StatsClockSegment& g : cs.segments) {
    o << "<tr class=\"clock-segment\"><td class=\"l\">segment " << count(g.index)
      << (g.step_before_s ? " (after " + fixed(*g.step_before_s, 3) + " s at " +
                                escape(g.began_utc.value_or("n/a")) + ")"
                          : std::string(" (from the start)"))
      << "</td><td>" << count(g.samples.accepted) << " accepted; std x "
      << opt_fixed(g.error_arcsec.x.std, 3) << "\u2033, y " << opt_fixed(g.error_arcsec.y.std, 3)
      << "\u2033, z " << opt_fixed(g.error_arcsec.z.std, 3) << "\u2033; " << escape(g.verdict)
      << "</td></tr>\n";
  }
}

void clock_table(std::ostringstream& o, const ReportData& d) {
  o << "<table id=\"table-clock\"><caption>Clock quality</caption>\n";
  if (clock_events(d.stats) == 0) {
    o << "<tr><td class=\"l\" colspan=\"2\">No clock-discipline events in the capture: the time "
         "tags were taken as they are (no GPS/NTP state recorded).</td></tr>\n";
  } else {
    const StatsClock& c = *d.stats.clock;
    const std::optional<double>& worst = c.worst_esterror_s;
    o << "<tr><td class=\"l\">clock events / unsynchronised</td><td>" << count(c.events) << " / "
      << count(c.unsynchronised_events) << "</td></tr>\n";
    o << "<tr><td class=\"l\">synchronised at the end</td><td>"
      << (c.synchronised ? (*c.synchronised ? "yes" : "no") : "n/a") << "</td></tr>\n";
    o << "<tr><td class=\"l\">worst estimated error (limit)</td><td>"
      << (worst ? fixed(*worst * 1e3, 3) + " ms" : std::string("n/a")) << " ("
      << fixed(d.config.clock.max_error_s * 1e3, 3) << " ms)</td></tr>\n";
    if (worst) {
      // method.md section 8: a time-tag error s is ~15.04"/s * s of attitude.
      o << "<tr><td class=\"l\">worst error as attitude (15.04\u2033/s)</td><td>"
        << fixed(rad_to_arcsec(kEraRateRadPerS) * *worst, 4) << "\u2033</td></tr>\n";
    }
  }
  o << "<tr><td class=\"l\">samples rejected: clock</td><td>"
    << count(d.stats.samples.rejected[Rejection::clock]) << "</td></tr>\n";
  if (d.stats.clock_segments) clock_segment_rows(o, *d.stats.clock_segments);
  o << "</table>\n";
}

void earth_rate_table(std::ostringstream& o, const ReportData& d) {
  const StatsEarthRate& er = d.stats.earth_rate;
  const std::string check = er.check.value_or("insufficient");
  o << "<table id=\"table-earth-rate\"><caption>Earth-rate check (docs/method.md section 6)"
       "</caption>\n";
  o << "<tr><td class=\"l\">measured (boresight RA slope)</td><td>"
    << opt_sci(er.measured_rad_s, "%.9e") << " rad/s</td></tr>\n";
  o << "<tr><td class=\"l\">reference (ERA rate)</td><td>" << opt_sci(er.reference_rad_s, "%.9e")
    << " rad/s</td></tr>\n";
  o << "<tr><td class=\"l\">relative error (tolerance)</td><td>"
    << opt_sci(er.relative_error, "%.2e") << " ("
    << opt_sci(d.config.estimator.earth_rate_tolerance, "%.0e") << ")</td></tr>\n";
  o << "<tr><td class=\"l\">verdict</td><td class=\""
    << (check == "pass"   ? "pass"
        : check == "fail" ? "fail"
                          : "na")
    << "\">" << escape(check) << "</td></tr>\n";
  if (!er.reason.value_or("").empty())
    o << "<tr><td class=\"l\" colspan=\"2\">" << escape(*er.reason) << "</td></tr>\n";
  o << "<tr><td class=\"l\">Dec std x / y / z</td><td>";
  for (std::size_t k = 0; k < 3; ++k)
    o << (k ? " / " : "") << opt_fixed(d.stats.axes[k].dec_std_arcsec, 2);
  o << "\u2033</td></tr>\n</table>\n";
}
void marks_table(std::ostringstream& o, const ReportData& d) {
  if (d.marks.empty()) return;
  o << "<table id=\"table-marks\"><caption>Operator marks</caption>\n"
       "<tr><th class=\"l\">UTC</th><th class=\"l\">text</th></tr>\n";
  for (const ReportMark& m : d.marks) {
    const UtcNs t{d.t0.ns + static_cast<std::int64_t>(std::llround(m.t_s * 1e9))};
    o << "<tr><td class=\"l\">" << escape(format_utc_iso(t)) << "</td><td class=\"l\">"
      << escape(m.text) << "</td></tr>\n";
  }
  o << "</table>\n";
}

void figure(std::ostringstream& o, const char* id, const char* heading, const std::string& svgs,
            const char* caption) {
  o << "<figure id=\"" << id << "\"><h2>" << heading << "</h2>\n"
    << svgs << "\n<figcaption>" << caption << "</figcaption></figure>\n";
}

}  // namespace

std::string render_report_html(const ReportData& d, const ReportOptions& opt) {
  using namespace report;
  const FigureContext c(d, opt.plot_width_px);
  std::ostringstream o;
  write_page_start(o, opt.title, {kCss});
  for (std::size_t i = 0; i < d.captures.size(); ++i)
    o << (i ? ", " : "capture: ") << escape(d.captures[i]);
  o << " &middot; " << escape(d.stats.first_utc.value_or("n/a")) << " &ndash; "
    << escape(d.stats.last_utc.value_or("n/a")) << "</p>\n";

  o << "<section id=\"summary\">\n";
  verdict_banner(o, d);
  o << "<div class=\"tables\"><div>\n";
  spec_table(o, d);
  o << "</div></div>\n<div class=\"tables\"><div>\n";
  samples_table(o, d);
  clock_table(o, d);
  o << "</div><div>\n";
  run_table(o, d);
  earth_rate_table(o, d);
  marks_table(o, d);
  o << "</div></div>\n<div class=\"tables\"><div>\n"
    << report::error_classes_table(d) << "</div></div>\n</section>\n";

  figure(o, "fig-error", "Error per axis against time",
         error_vs_time(c, 0) + error_vs_time(c, 1) + error_vs_time(c, 2),
         "Error of each accepted sample about the night's fixed frame (e = &minus;log(M R<sup>T"
         "</sup>), body axes). Each pixel column shows the minimum and maximum of the samples "
         "that fall in it. Dark lines (pale band): mean &plusmn; 3&sigma; measured; red dashed: "
         "mean &plusmn; "
         "3 &times; the specified 1&sigma;. Shaded: gaps; dashed orange: reconnects; purple: "
         "operator marks.");
  figure(o, "fig-declination", "Declination of each body axis",
         declination_vs_time(c, 0) + declination_vs_time(c, 1) + declination_vs_time(c, 2),
         "The paper's check: for a sensor fixed to the Earth each body axis keeps a constant "
         "declination (CIRS). Its scatter mixes the errors about the two axes perpendicular to "
         "it; a trend means the sensor moved or the aberration / Earth model is wrong.");
  figure(o, "fig-earth-rate", "Earth-rate check", earth_rate_residual(c),
         "Right ascension of the boresight minus a line at the Earth's rotation rate (ERA "
         "rate, intercept fitted). A flat band means the measured rate equals the Earth's; the "
         "black line is the least-squares rate minus the reference. A slope means a wrong "
         "quaternion convention, a sensor that is not fixed, or a drifting clock.");
  figure(o, "fig-histogram", "Error distributions",
         "<div class=\"row\">" + histogram(c, 0) + histogram(c, 1) + histogram(c, 2) + "</div>",
         "Histogram of the errors per axis with the normal curve of the same mean and "
         "standard deviation. Heavy tails or a second peak point to misidentifications below "
         "the outlier gate or to a slow error dominating the noise.");
  figure(o, "fig-rolling", "Rolling sigma through the night", rolling_sigma(c),
         "Standard deviation of each axis over sliding windows; dashed: the specified 1&sigma;. "
         "Compare the early night (warm detector, low stars) with the rest; a rising &sigma; "
         "shows dew, cloud or temperature effects.");
  figure(o, "fig-allan", "Allan deviation", allan_deviation(c),
         "Overlapping Allan deviation per axis at octave averaging times &tau; = "
         "2<sup>k</sup>&tau;<sub>0</sub>, the one the stats document publishes, with 95 % "
         "error bars from its equivalent degrees of freedom (a point with fewer than 3 is not "
         "drawn; samples taken as evenly spaced, broken at gaps). White (temporal) noise follows "
         "the dashed "
         "&tau;<sup>&minus;1/2</sup> lines; a flattening or rise at long &tau; is a slow error "
         "(thermal, residual aberration, clock) that averaging does not remove. Green dashed: "
         "&tau;<sub>px</sub> (a star crosses one pixel) and &tau;<sub>fov</sub> (it crosses the "
         "field): the time scales that split the error budget into classes (docs/report.md).");
  if (d.has_telemetry) {
    figure(o, "fig-temperature", "Error against detector temperature",
           "<div class=\"row\">" + error_vs_temperature(c, 0) + error_vs_temperature(c, 1) +
               error_vs_temperature(c, 2) + "</div>" + temperature_vs_time(c),
           "Error against the detector temperature of the hardware telemetry: one mark per "
           "occupied 2&times;2 px cell (decimated), black: mean per temperature bin, title: "
           "least-squares slope. Red dashed: the published thermal slope (the error budget's "
           "table gives it with its 95 % interval). A slope is a thermal error of the sensor.");
  } else {
    o << "<figure id=\"fig-temperature\"><h2>Error against detector temperature</h2>\n"
         "<p class=\"note\" id=\"note-temperature\">This capture has no hardware telemetry "
         "(protocol selection bit 0x020 not set), so there is no detector temperature to plot "
         "the errors against.</p></figure>\n";
  }
  figure(o, "fig-rejections", "Rejections, gaps and reconnects", rejections_vs_time(c),
         "Rejected samples per time bin by reason (docs/method.md section 7; outliers: error about "
         "the final frame above the gate). Shaded: gaps of more than 5 sample periods without "
         "an accepted sample; dashed orange: first sample after a link reset (device "
         "reconnected, next capture file).");

  o << "<footer>nightsky-report " << NIGHTSKY_VERSION
    << " &middot; figures as in the stats document (" << escape(d.stats.schema)
    << "), method: docs/method.md &middot; " << d.t_s.size()
    << " samples plotted, decimated to one min/max pair per pixel column</footer>\n";
  o << "</main></body></html>\n";
  return o.str();
}

}  // namespace nightsky
