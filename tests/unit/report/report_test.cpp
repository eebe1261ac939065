// The morning report: the min/max decimation, the report's series against the
// published figures (a committed capture), and the page: every plot present, self-contained,
// size independent of the number of samples.
#include "nightsky/report/report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "nightsky/report/svg_plot.hpp"
#include "support/temp_files.hpp"

using namespace nightsky;

namespace {

const std::string kData = NIGHTSKY_TEST_DATA_DIR;

const std::vector<std::string> kPlotIds = {
    "plot-error-x",       "plot-error-y",    "plot-error-z",   "plot-dec-x",  "plot-dec-y",
    "plot-dec-z",         "plot-earth-rate", "plot-hist-x",    "plot-hist-y", "plot-hist-z",
    "plot-rolling-sigma", "plot-allan",      "plot-rejections"};
const std::vector<std::string> kTemperaturePlotIds = {"plot-temp-x", "plot-temp-y", "plot-temp-z",
                                                      "plot-temp-time"};

std::size_t occurrences(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

/// No network, no external resource of any kind (the page must open offline, from a file).
void expect_self_contained(const std::string& html) {
  for (const char* bad : {"http://", "https://", "<script", "<link", "@import", " src=", "href="})
    EXPECT_EQ(html.find(bad), std::string::npos) << "found " << bad;
  // url(...) only for the plots' own clip paths.
  for (std::size_t p = html.find("url("); p != std::string::npos; p = html.find("url(", p + 1))
    EXPECT_EQ(html.compare(p, 5, "url(#"), 0) << html.substr(p, 40);
}

const ReportData& faults_night() {
  static const ReportData d = [] {
    auto r = collect_report_data({kData + "/night-faults.cap"}, PipelineConfig{});
    EXPECT_TRUE(r) << (r ? "" : r.error());
    return std::move(r).value();
  }();
  return d;
}

/// A synthetic night of n white-noise samples at `period_s` (no replay), for the page alone.
ReportData synthetic_night(std::size_t n, double period_s, bool telemetry) {
  ReportData d;
  d.t0 = UtcNs{1797620400000000000};
  d.day_offset_h = 19.0;
  d.period_s = period_s;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  const double sigma[3] = {5.0, 5.0, 55.0};
  AllanAccumulator allan(period_s);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * period_s;
    d.t_s.push_back(t);
    Vec3 e;
    for (std::size_t k = 0; k < 3; ++k) {
      e[static_cast<Eigen::Index>(k)] = sigma[k] * g(rng);
      d.error_arcsec[k].push_back(e[static_cast<Eigen::Index>(k)]);
      d.dec_dev_arcsec[k].push_back(sigma[k] * g(rng));
    }
    allan.add(e * 4.84813681109536e-6);
    d.ra_z_rad.push_back(7.292115146706979e-5 * t + 1e-5 * g(rng));
    d.detector_temp_c.push_back(
        telemetry ? std::round(10.0 * (2.0 + 10.0 * std::exp(-t / 10800.0))) / 10.0 : std::nan(""));
  }
  d.has_telemetry = telemetry;
  d.allan = allan.result();
  // A document with no accepted sample, link resets 1, the stds and the Earth-rate check.
  d.stats.link.crc_errors = 0;
  d.stats.link.resets = 1;
  d.stats.corrections.aberration = "annual";
  d.stats.error_arcsec.x.std = 5.0;
  d.stats.error_arcsec.y.std = 5.0;
  d.stats.error_arcsec.z.std = 55.0;
  d.stats.earth_rate.check = "pass";
  d.stats.clock = StatsClock{};
  d.stats.tracker = StatsTracker{};
  return d;
}

}  // namespace

TEST(ReportDecimation, KeepsMinAndMaxOfEveryColumn) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 3.0);
  const std::size_t n = 100000;
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = 0.37 * static_cast<double>(i);
    y[i] = g(rng);
  }
  y[4321] = 40.0;  // single extremes must survive
  y[77777] = -55.0;
  const svg::Range xr{-100.0, 0.37 * n + 100.0};
  const int columns = 997;
  const svg::Envelope e = svg::decimate_minmax(x, y, xr, columns, 1e9);
  ASSERT_EQ(e.segments.size(), 1u);
  EXPECT_EQ(e.samples, n);
  // Brute force: min and max of the samples in each column.
  std::vector<double> lo(columns, INFINITY), hi(columns, -INFINITY);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = std::min(columns - 1, static_cast<int>((x[i] - xr.lo) / xr.span() * columns));
    lo[static_cast<std::size_t>(c)] = std::min(lo[static_cast<std::size_t>(c)], y[i]);
    hi[static_cast<std::size_t>(c)] = std::max(hi[static_cast<std::size_t>(c)], y[i]);
  }
  std::size_t filled = 0;
  for (int c = 0; c < columns; ++c) filled += std::isfinite(lo[static_cast<std::size_t>(c)]);
  ASSERT_EQ(e.segments[0].size(), filled);
  double top = -INFINITY, bottom = INFINITY;
  for (const svg::EnvelopeColumn& col : e.segments[0]) {
    const auto c = static_cast<std::size_t>(col.column);
    EXPECT_EQ(col.lo, lo[c]) << "column " << c;
    EXPECT_EQ(col.hi, hi[c]) << "column " << c;
    top = std::max(top, col.hi);
    bottom = std::min(bottom, col.lo);
  }
  EXPECT_EQ(top, 40.0);
  EXPECT_EQ(bottom, -55.0);
}

TEST(ReportDecimation, BreaksAtGapsAndSkipsWhatIsNotDrawable) {
  const std::vector<double> x = {0, 1, 2, 3, 10, 11, 12, 50, 51, 200};
  const std::vector<double> y = {1, 2, NAN, 4, 5, 6, 7, 8, 9, 10};
  // Gaps > 5: 3 -> 10 and 12 -> 50; x = 200 lies outside the range.
  const svg::Envelope e = svg::decimate_minmax(x, y, {0.0, 100.0}, 100, 5.0);
  ASSERT_EQ(e.segments.size(), 3u);
  EXPECT_EQ(e.samples, 8u);             // NaN and out-of-range skipped
  EXPECT_EQ(e.segments[0].size(), 3u);  // 0, 1, 3 (2 is NaN)
  EXPECT_EQ(e.segments[1].front().column, 10);
  EXPECT_EQ(e.segments[2].back().lo, 9.0);
  // Fewer samples than columns: one column each, lo == hi.
  for (const auto& seg : e.segments)
    for (const auto& c : seg) EXPECT_EQ(c.lo, c.hi);
}

TEST(ReportTicks, HourTicksWrapAtMidnightAndLogTicksLabelDecades) {
  const auto t = svg::hour_ticks({19.0, 31.0}, 8);  // 19:00 .. 07:00 next day
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.front().label, "20:00");  // 2 h steps
  EXPECT_EQ(t.back().label, "06:00");
  const auto lt = svg::log_ticks({0.05, 2000.0});
  std::vector<std::string> labels;
  for (const auto& k : lt)
    if (!k.label.empty()) labels.push_back(k.label);
  EXPECT_EQ(labels, (std::vector<std::string>{"0.1", "1", "10", "100", "1000"}));
  const auto short_axis = svg::hour_ticks({19.0, 19.0 + 50.0 / 3600.0}, 8);  // 50 s
  ASSERT_FALSE(short_axis.empty());
  EXPECT_EQ(short_axis.front().label, "19:00:00");
  EXPECT_EQ(short_axis.back().label, "19:00:50");
  const auto counts = svg::linear_ticks({0.0, 3.3}, 5, 1.0);
  for (const auto& k : counts) EXPECT_EQ(k.value, std::round(k.value));  // integer steps
}

TEST(ReportData, ErrorsAboutTheFinalFrameMatchThePublishedFigures) {
  const ReportData& d = faults_night();
  const auto& s = d.stats;
  // The committed capture's injected faults (night-faults.truth.json): 1717 good samples, 18
  // misidentifications; crc, timeout, nack and invalid are link/validity rejections.
  EXPECT_EQ(d.t_s.size(), s.samples.accepted);
  EXPECT_EQ(d.outlier_t_s.size(), s.samples.rejected[Rejection::outlier]);
  std::size_t link = 0;
  for (const Rejection k :
       {Rejection::crc, Rejection::timeout, Rejection::nack, Rejection::invalid, Rejection::clock})
    link += s.samples.rejected[k];
  EXPECT_EQ(d.rejections.size(), link);
  // The one-pass anchor construction is the exact two-pass definition (method.md section 4:
  // 0.001" or 0.01 %): the plotted series has the published mean and std.
  for (std::size_t k = 0; k < 3; ++k) {
    const char* axis = k == 0 ? "x" : k == 1 ? "y" : "z";
    ASSERT_TRUE(s.error_arcsec[k].std && s.error_arcsec[k].mean && s.axes[k].dec_std_arcsec);
    const auto& e = d.error_arcsec[k];
    double mean = 0.0;
    for (double v : e) mean += v;
    mean /= static_cast<double>(e.size());
    double ss = 0.0;
    for (double v : e) ss += (v - mean) * (v - mean);
    const double sd = std::sqrt(ss / static_cast<double>(e.size() - 1));
    const double want_std = *s.error_arcsec[k].std;
    EXPECT_NEAR(sd, want_std, std::max(1e-3, 1e-4 * want_std)) << axis;
    EXPECT_NEAR(mean, *s.error_arcsec[k].mean, 1e-3) << axis;
    // Declination deviations are about their mean and have the published std.
    const auto& dd = d.dec_dev_arcsec[k];
    double dm = 0.0, dss = 0.0;
    for (double v : dd) dm += v;
    dm /= static_cast<double>(dd.size());
    for (double v : dd) dss += (v - dm) * (v - dm);
    EXPECT_NEAR(dm, 0.0, 1e-6);
    const double want_dec = *s.axes[k].dec_std_arcsec;
    EXPECT_NEAR(std::sqrt(dss / static_cast<double>(dd.size() - 1)), want_dec,
                std::max(1e-3, 1e-4 * want_dec))
        << axis;
  }
  EXPECT_NEAR(d.period_s, 0.5, 1e-4);  // the median request interval (the tags have jitter)
  EXPECT_TRUE(d.has_telemetry);        // the capture selects hardware telemetry (0x3F)
  EXPECT_TRUE(d.gaps.empty());
  EXPECT_TRUE(d.reconnect_t_s.empty());
  // Allan deviation at tau0 of white 5" noise is ~5": the estimator's curve, the one the stats
  // document publishes (its tau0 is the median of the first intervals, within the tags' jitter
  // of the report's median period).
  ASSERT_FALSE(d.allan.tau_s.empty());
  ASSERT_TRUE(d.stats.allan_deviation_arcsec);
  const StatsAllan& published = *d.stats.allan_deviation_arcsec;
  ASSERT_EQ(published.tau_s.size(), d.allan.tau_s.size());
  for (std::size_t i = 0; i < d.allan.tau_s.size(); ++i) {
    EXPECT_DOUBLE_EQ(d.allan.tau_s[i], published.tau_s[i]);
    EXPECT_DOUBLE_EQ(d.allan.adev_arcsec[2][i], published.z[i]);
  }
  EXPECT_NEAR(d.allan.tau_s.front(), d.period_s, 1e-3);
  EXPECT_NEAR(d.allan.adev_arcsec[0].front(), 5.0, 0.5);
  EXPECT_NEAR(d.allan.adev_arcsec[2].front(), 55.0, 5.5);
}

// The report draws the estimator's decisions: as many plotted samples as accepted ones, as many
// outlier markers as the stats document's outlier count.
TEST(ReportData, PlotsExactlyTheEstimatorsDecisions) {
  const ReportData& d = faults_night();
  EXPECT_EQ(d.t_s.size(), d.stats.samples.accepted);
  EXPECT_EQ(d.outlier_t_s.size(), d.stats.samples.rejected[Rejection::outlier]);
  EXPECT_GT(d.outlier_t_s.size(), 0u);
}

TEST(ReportData, GapsReconnectsAndMarksAreFound) {
  // The committed night with 120 s cut out of its middle, a link-closed event where the cut
  // starts (the daemon lost the device) and an operator mark.
  std::ifstream in(kData + "/night-faults.cap");
  std::ostringstream out;
  const std::int64_t t_first = 1797620400000000000, cut0 = t_first + 300'000'000'000,
                     cut1 = t_first + 420'000'000'000, mark = t_first + 600'000'000'000;
  bool closed = false, marked = false;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') {
      out << line << '\n';
      continue;
    }
    const std::int64_t t = std::stoll(line.substr(0, line.find(' ')));
    if (t >= cut0 && !closed) {
      out << cut0 << " ev {\"event\":\"link\",\"state\":\"closed\"}\n";
      closed = true;
    }
    if (t >= mark && !marked) {
      out << mark << " ev {\"event\":\"mark\",\"text\":\"dew <heater> on\"}\n";
      marked = true;
    }
    if (t >= cut0 && t < cut1) continue;
    out << line << '\n';
  }
  const test::TempDir dir("nightsky-report-test");
  const auto path = std::filesystem::path(dir.path) / "gap.cap";
  std::ofstream(path, std::ios::binary) << out.str();
  auto r = collect_report_data({path.string()}, PipelineConfig{});
  ASSERT_TRUE(r) << r.error();
  const ReportData& d = r.value();
  ASSERT_EQ(d.gaps.size(), 1u);
  EXPECT_NEAR(d.gaps[0].begin_s, 300.0, 2.0);
  EXPECT_NEAR(d.gaps[0].end_s, 420.0, 2.0);
  ASSERT_EQ(d.reconnect_t_s.size(), 1u);
  EXPECT_NEAR(d.reconnect_t_s[0], 420.0, 1.0);
  ASSERT_EQ(d.marks.size(), 1u);
  EXPECT_EQ(d.marks[0].text, "dew <heater> on");
  EXPECT_NEAR(d.marks[0].t_s, static_cast<double>(mark - d.t0.ns) * 1e-9, 1e-9);

  const std::string html = render_report_html(d);
  // Every time plot: errors (3), declinations (3), Earth rate, rolling sigma, rejections, and
  // the temperature; each with the gap drawn and its legend swatch.
  EXPECT_EQ(occurrences(html, "class=\"gap\""), 2u * 10u);
  EXPECT_GE(occurrences(html, "class=\"reconnect\""), 1u);
  EXPECT_NE(html.find("dew &lt;heater&gt; on"), std::string::npos);
  EXPECT_EQ(html.find("dew <heater>"), std::string::npos);  // escaped everywhere
  expect_self_contained(html);
  std::filesystem::remove(path);
}

TEST(ReportHtml, HasEveryPlotOnceAndNothingExternal) {
  const std::string html = render_report_html(faults_night());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  for (const auto& id : kPlotIds) EXPECT_EQ(occurrences(html, "id=\"" + id + "\""), 1u) << id;
  for (const auto& id : kTemperaturePlotIds)
    EXPECT_EQ(occurrences(html, "id=\"" + id + "\""), 1u) << id;
  EXPECT_EQ(html.find("note-temperature"), std::string::npos);
  EXPECT_EQ(occurrences(html, "<svg "), kPlotIds.size() + kTemperaturePlotIds.size());
  EXPECT_EQ(occurrences(html, "<svg "), occurrences(html, "class=\"plot"));
  EXPECT_EQ(occurrences(html, "<svg "), occurrences(html, "</svg>"));
  expect_self_contained(html);
  // The summary: spec table with a verdict per axis, the rejections by reason, clock, Earth rate.
  for (const char* id : {"table-spec", "table-samples", "table-run", "table-clock",
                         "table-earth-rate", "id=\"verdict\""})
    EXPECT_NE(html.find(id), std::string::npos) << id;
  for (const char* reason : {"crc", "timeout", "nack", "invalid", "outlier", "clock"})
    EXPECT_NE(html.find(std::string("rejected: ") + reason), std::string::npos) << reason;
}

TEST(ReportHtml, WithoutTelemetryTheTemperaturePlotsBecomeANote) {
  const std::string html = render_report_html(synthetic_night(5000, 1.0, false));
  for (const auto& id : kPlotIds) EXPECT_EQ(occurrences(html, "id=\"" + id + "\""), 1u) << id;
  for (const auto& id : kTemperaturePlotIds)
    EXPECT_EQ(html.find("id=\"" + id + "\""), std::string::npos) << id;
  EXPECT_NE(html.find("id=\"note-temperature\""), std::string::npos);
  expect_self_contained(html);
}

TEST(ReportHtml, VerdictIsTheOneTheNightWasJudgedWithUnderItsSpecification) {
  // The page shows the estimator's verdict (the stats document's), made under the [spec] the
  // night was replayed with.
  const auto night = [](double cross, double bore) {
    PipelineConfig cfg;
    cfg.spec.cross_boresight_1sigma_arcsec = cross;
    cfg.spec.boresight_1sigma_arcsec = bore;
    auto r = collect_report_data({kData + "/night-faults.cap"}, cfg);
    EXPECT_TRUE(r) << (r ? "" : r.error());
    return std::move(r).value();
  };
  EXPECT_NE(render_report_html(night(50.0, 500.0)).find("verdict pass"), std::string::npos);
  ReportData z_fails = night(50.0, 10.0);  // z (55") now fails, x and y pass
  ASSERT_TRUE(z_fails.stats.verdict);
  ASSERT_EQ(z_fails.stats.verdict->z.result, "fail");
  std::string html = render_report_html(z_fails);
  EXPECT_NE(html.find("verdict fail"), std::string::npos);
  EXPECT_NE(html.find("FAIL: axis z above"), std::string::npos);
  EXPECT_EQ(occurrences(html, "<td class=\"pass\">PASS</td>"), 2u);
  EXPECT_EQ(occurrences(html, "<td class=\"fail\">FAIL</td>"), 1u);
  // At the injected noise (5"/5"/55", 1,717 samples) the intervals contain the specification:
  // a tracker at its specification is inconclusive, never failed, and the page says how long.
  ReportData d = faults_night();
  html = render_report_html(d);
  EXPECT_NE(html.find("INCONCLUSIVE: axis x, y, z"), std::string::npos);
  EXPECT_NE(html.find(" h more of such data would decide"), std::string::npos);
  EXPECT_EQ(occurrences(html, "<td class=\"na\">INCONCLUSIVE</td>"), 3u);
  EXPECT_EQ(html.find("FAIL"), std::string::npos);
  EXPECT_NE(html.find("clock checks on"), std::string::npos);
  d.stats.earth_rate.check = "fail";
  d.stats.earth_rate.reason = "boresight RA rate differs from the Earth rate";
  html = render_report_html(d);
  EXPECT_NE(html.find("verdict invalid"), std::string::npos);
  EXPECT_NE(html.find("MEASUREMENT NOT VALID"), std::string::npos);
}

TEST(ReportHtml, SizeDoesNotGrowWithTheNumberOfSamples) {
  // Decimated per pixel column: a 432,000-sample night draws as much as a 43,200-sample one
  // (the issue's bound is 5 MB).
  const std::string small = render_report_html(synthetic_night(43200, 1.0, true));
  const std::string large = render_report_html(synthetic_night(432000, 0.1, true));
  EXPECT_LT(large.size(), 5u << 20);
  EXPECT_LT(static_cast<double>(large.size()), 1.25 * static_cast<double>(small.size()));
  for (const auto& id : kPlotIds) EXPECT_EQ(occurrences(large, "id=\"" + id + "\""), 1u) << id;
}

TEST(ReportHtml, TitleIsEscaped) {
  ReportOptions o;
  o.title = "night <b>&</b> \"test\"";
  const std::string html = render_report_html(synthetic_night(100, 1.0, false), o);
  EXPECT_NE(html.find("night &lt;b&gt;&amp;&lt;/b&gt; &quot;test&quot;"), std::string::npos);
  EXPECT_EQ(html.find("<b>&</b>"), std::string::npos);
}

namespace {
std::string fixed_text(double v, int decimals) {
  return svg::fixed(v, decimals);
}
/// The bar segment's index of a class key (report_classes.cpp).
int class_index(const std::string& key) {
  const char* keys[] = {"temporal_noise", "pixel_spatial", "fov_spatial", "slow"};
  for (int i = 0; i < 4; ++i)
    if (key == keys[i]) return i;
  return -1;
}
/// The markup of the element with this id, up to its row / svg end.
std::string element(const std::string& html, const std::string& id, const std::string& end) {
  const std::size_t at = html.find("id=\"" + id + "\"");
  if (at == std::string::npos) return {};
  return html.substr(at, html.find(end, at) - at);
}
}  // namespace

TEST(ReportHtml, ErrorClassesTableAllanBoundariesAndThermalSlope) {
  const ReportData& d = faults_night();
  const std::string html = render_report_html(d);
  ASSERT_TRUE(d.stats.error_classes_arcsec);
  ASSERT_TRUE(d.stats.error_classes_ci95_arcsec);
  const StatsErrorClasses& c = *d.stats.error_classes_arcsec;
  EXPECT_EQ(occurrences(html, "id=\"table-error-classes\""), 1u);
  // The table: each class's std as published, and the stacked bar's variance shares.
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string axis = k == 0 ? "x" : k == 1 ? "y" : "z";
    const std::string row = element(html, "classes-" + axis, "</tr>");
    ASSERT_FALSE(row.empty()) << axis;
    const StatsClassesAxis& a = c[k];
    const StatsClassesCiAxis& ci = (*d.stats.error_classes_ci95_arcsec)[k];
    const double total = a.total;
    EXPECT_NE(row.find("<td>" + fixed_text(total, 3) + "</td>"), std::string::npos) << row;
    const std::pair<const char*,
                    std::pair<std::optional<double>, std::optional<StatsClassInterval>>>
        classes[] = {{"temporal_noise", {a.temporal_noise, ci.temporal_noise}},
                     {"pixel_spatial", {a.pixel_spatial, ci.pixel_spatial}},
                     {"fov_spatial", {a.fov_spatial, ci.fov_spatial}},
                     {"slow", {a.slow, ci.slow}}};
    for (const auto& [cls, value_interval] : classes) {
      const auto& [value, interval] = value_interval;
      if (!value) {
        EXPECT_NE(row.find("<td>n/a</td>"), std::string::npos) << cls;
        continue;
      }
      const double v = *value;
      // A significant class with its interval; one that is not significant as "< upper bound"
      // and its bar segment marked.
      ASSERT_TRUE(interval) << cls;
      const StatsClassInterval& iv = *interval;
      if (iv.significant) {
        EXPECT_NE(row.find("<td>" + fixed_text(v, 3) + "<br><small>[" + fixed_text(iv.ci95[0], 3) +
                           ", " + fixed_text(iv.ci95[1], 3) + "]</small></td>"),
                  std::string::npos)
            << cls << row;
      } else {
        ASSERT_TRUE(iv.upper_bound) << cls;
        EXPECT_NE(row.find(">&lt; " + fixed_text(*iv.upper_bound, 3) + "</td>"), std::string::npos)
            << cls << row;
        EXPECT_EQ(row.find("<td>" + fixed_text(v, 3) + "</td>"), std::string::npos) << cls << row;
      }
      const std::string segment =
          "cls-" + std::to_string(class_index(cls)) + (iv.significant ? "\"" : " insig\"");
      EXPECT_NE(row.find(segment +
                         " style=\"width:" + fixed_text(100.0 * v * v / (total * total), 1) + "%"),
                std::string::npos)
          << cls << row;
    }
  }
  // The capture is 15 min long: FOV and slow are null, the table says why.
  EXPECT_NE(html.find("fov_spatial not published: fov_spatial needs at least"), std::string::npos);
  // The thermal slope, with its interval, per axis (the capture has temperatures).
  ASSERT_TRUE(c.thermal);
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string axis = k == 0 ? "x" : k == 1 ? "y" : "z";
    const std::string row = element(html, "thermal-" + axis, "</tr>");
    const StatsThermalAxis& t = (*c.thermal)[k];
    EXPECT_NE(row.find(fixed_text(t.slope_arcsec_per_degC, 4) + " [" + fixed_text(t.ci95[0], 4) +
                       ", " + fixed_text(t.ci95[1], 4) + "]"),
              std::string::npos)
        << row;
  }
  // The Allan plot marks tau_px and tau_fov with their values, and draws each point that has an
  // interval with its error bar (the estimator's Allan deviation, as the stats document has it).
  const std::string allan = element(html, "plot-allan", "</svg>");
  ASSERT_TRUE(d.stats.allan_deviation_arcsec);
  const StatsAllan& adev = *d.stats.allan_deviation_arcsec;
  ASSERT_FALSE(adev.ci95.x.empty());
  EXPECT_EQ(adev.tau_s.size(), d.allan.tau_s.size());
  for (const char* axis : {"x", "y", "z"})
    EXPECT_EQ(occurrences(allan, std::string("class=\"err c-") + axis + "\""), 1u) << axis;
  EXPECT_EQ(occurrences(allan, "class=\"class-bound\""), 2u);
  EXPECT_NE(allan.find("\u03c4px " + fixed_text(c.tau_px_s, 2) + " s"), std::string::npos);
  EXPECT_NE(allan.find("\u03c4fov " + fixed_text(c.tau_fov_s, 0) + " s"), std::string::npos);
  // Each error-vs-temperature plot draws the published slope as a line (and its legend entry).
  for (const char* axis : {"x", "y", "z"})
    EXPECT_EQ(occurrences(element(html, std::string("plot-temp-") + axis, "</svg>"),
                          "class=\"thermal-fit\""),
              2u)
        << axis;
}

TEST(ReportHtml, WithoutTemperaturesTheClassesTableSaysSo) {
  ReportData d = synthetic_night(5000, 1.0, false);
  StatsErrorClasses c;
  c.tau_px_s = 2.27;
  c.tau_fov_s = 4421.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double f = k == 2 ? 10.0 : 1.0;
    c[k] = {3.0 * f, 2.0 * f, 2.0 * f, 1.0 * f, 4.690416 * f, 0.0};
  }
  d.stats.error_classes_arcsec = c;
  const std::string html = render_report_html(d);
  EXPECT_NE(html.find("id=\"thermal-none\""), std::string::npos);
  EXPECT_EQ(html.find("thermal-fit\" d="), std::string::npos);
  // 3^2 / 4.690416^2 = 40.9 % of the variance is temporal noise.
  EXPECT_NE(element(html, "classes-x", "</tr>").find("width:40.9%"), std::string::npos);
  EXPECT_NE(element(html, "plot-allan", "</svg>").find("\u03c4fov 4421 s"), std::string::npos);
}

TEST(ReportHtml, MarksCloseTogetherShareOneLabelledLine) {
  ReportData d = synthetic_night(5000, 1.0, false);
  // Three marks 3 ms apart, one 60 s later (~10 px on the 1.4 h axis: a line of its own, its
  // label on the next row), one far away.
  d.marks = {{1000.000, "m-one"},
             {1000.003, "m-two"},
             {1000.006, "m-three"},
             {1060.0, "dew heater on"},
             {4000.0, "far mark"}};
  const std::string html = render_report_html(d);
  const std::size_t plots = occurrences(html, ">far mark</text>");
  EXPECT_GE(plots, 6u);  // errors and declinations at least
  EXPECT_EQ(occurrences(html, ">3 marks</text>"), plots);
  EXPECT_EQ(occurrences(html, ">dew heater on</text>"), plots);
  for (const char* hidden : {">m-one</text>", ">m-two</text>", ">m-three</text>"})
    EXPECT_EQ(html.find(hidden), std::string::npos) << hidden;
  // One line per cluster: 3 lines in each plot, not 5 (and the legend's swatch).
  EXPECT_EQ(occurrences(html, "class=\"mark\""), (3u + 1u) * plots);
  // The label next to the cluster's goes on the second row (12 px lower), the far one on the
  // first.
  const auto label_y = [&](const std::string& label) {
    const std::size_t end = html.find(">" + label + "</text>");
    const std::size_t y = html.rfind(" y=\"", end);
    return html.substr(y + 4, html.find('"', y + 4) - (y + 4));
  };
  EXPECT_EQ(label_y("3 marks"), "55.0");
  EXPECT_EQ(label_y("dew heater on"), "67.0");
  EXPECT_EQ(label_y("far mark"), "55.0");
}
