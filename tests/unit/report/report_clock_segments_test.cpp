// Issue 21: the morning report after a clock step. The committed faulty night with the wall clock
// stepped +1 h a third into it (a clock_step record, every later tag moved): the report's clock
// table lists the step and each segment's figures, and its plots hold the headline segment's
// samples only, about that segment's own frame (so the published figures are what is drawn).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/report/report.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

std::string stepped_capture(const std::string& dir) {
  std::ifstream in(std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::size_t records = 0;
  for (const auto& l : lines) records += (!l.empty() && l[0] != '#') ? 1 : 0;
  std::ostringstream out;
  std::size_t seen = 0;
  bool stepped = false;
  const std::int64_t hour = 3600LL * kNsPerSecond;
  for (const auto& l : lines) {
    if (l.empty() || l[0] == '#') {
      out << l << "\n";
      continue;
    }
    ++seen;
    const auto sp = l.find(' ');
    std::int64_t t = std::stoll(l.substr(0, sp));
    const bool tx = l.compare(sp + 1, 2, "tx") == 0;
    if (!stepped && tx && seen > records / 3) {
      stepped = true;
      out << t + hour << " ev " << format_event(ClockStepEvent{3600.0, t}) << "\n";
    }
    if (stepped) t += hour;
    out << t << l.substr(sp) << "\n";
  }
  const std::string path = dir + "/stepped.cap";
  std::ofstream(path) << out.str();
  return path;
}

TEST(ReportClockSegments, TheClockTableListsTheSegmentsAndThePlotsAreTheHeadlines) {
  test::TempDir tmp("nightsky-report-step");
  auto d = collect_report_data({stepped_capture(tmp.path)}, PipelineConfig{});
  ASSERT_TRUE(d) << d.error();
  const auto& stats = d.value().stats;
  ASSERT_TRUE(stats.clock_segments);
  const StatsClockSegments& cs = *stats.clock_segments;
  EXPECT_EQ(cs.steps, 1u);
  EXPECT_EQ(cs.headline, 1u);  // two thirds of the night
  // Only the headline segment's samples are drawn: as many as it accepted.
  EXPECT_EQ(d.value().t_s.size(), stats.samples.accepted);
  // Drawn about the segment's own frame: the plotted x errors have the published std.
  const auto& ex = d.value().error_arcsec[0];
  double m = 0.0, m2 = 0.0;
  for (double v : ex) m += v;
  m /= static_cast<double>(ex.size());
  for (double v : ex) m2 += (v - m) * (v - m);
  const double std_x = std::sqrt(m2 / static_cast<double>(ex.size() - 1));
  ASSERT_TRUE(stats.error_arcsec.x.std);
  EXPECT_NEAR(std_x, *stats.error_arcsec.x.std, 1e-3);

  const std::string html = render_report_html(d.value());
  EXPECT_NE(html.find("clock steps</td><td>1 (figures and plots: segment 1"), std::string::npos);
  EXPECT_NE(html.find("segment 1 (after 3600.000 s at "), std::string::npos);
  EXPECT_NE(html.find("segment 0 (from the start)"), std::string::npos);
  EXPECT_NE(html.find("1 clock step(s): the figures are those of clock segment 1"),
            std::string::npos);
}

}  // namespace
}  // namespace nightsky
