// Tier 4: the morning report in a real browser. The real nightsky-sim writes
// two simulated captures (1 h each at 1 Hz with hardware telemetry, a 10-min gap between them,
// so the page shows a gap and a reconnect), the real nightsky-report turns them into one page,
// and Debian's headless Chromium renders it:
//   - a screenshot (kept in the build tree, test-artifacts/report.png): a PNG of the requested
//     size and > 20 KB (a blank or failed render is a few KB);
//   - the DOM after parsing (--dump-dom): every plot id is there, as an <svg class="plot">;
//   - the browser's log (--enable-logging=stderr --v=0): Chromium writes every console message
//     as a "...:CONSOLE..." line, at whatever level, including uncaught exceptions and the SVG
//     parser's complaints about malformed geometry ("Error: <path> attribute d: Expected
//     number"). The page has no scripts, so any console line is a failure. A canary page with
//     known errors checks first that this detection works with the installed Chromium.
// Skipped only when /usr/bin/chromium is missing (it is installed by tools/install-deps.sh).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/temp_files.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kBin = NIGHTSKY_BIN_DIR;
const char* const kChromium = "/usr/bin/chromium";

const std::vector<std::string> kPlotIds = {
    "plot-error-x",       "plot-error-y",    "plot-error-z",    "plot-dec-x",  "plot-dec-y",
    "plot-dec-z",         "plot-earth-rate", "plot-hist-x",     "plot-hist-y", "plot-hist-z",
    "plot-rolling-sigma", "plot-allan",      "plot-rejections", "plot-temp-x", "plot-temp-y",
    "plot-temp-z",        "plot-temp-time"};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream o;
  o << f.rdbuf();
  return o.str();
}

/// Runs a shell command; returns its exit status (-1 when it did not exit normally).
int sh(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

struct BrowserRun {
  int status = -1;
  std::string out;  ///< stdout (the DOM with --dump-dom)
  std::string log;  ///< stderr (the browser's log)
};

/// One headless Chromium run on a local file, with a fresh profile, no network services, and a
/// hard time limit.
BrowserRun chromium(const fs::path& work, const std::string& mode, const fs::path& page,
                    const std::string& tag) {
  const fs::path profile = work / ("profile-" + tag);
  fs::create_directories(profile);
  const fs::path out = work / (tag + ".out"), err = work / (tag + ".err");
  const std::string cmd = std::string("timeout 120 ") + kChromium +
                          " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                          " --disable-background-networking --disable-component-update"
                          " --disable-sync --enable-logging=stderr --v=0 --user-data-dir=" +
                          quote(profile.string()) + " " + mode + " " +
                          quote("file://" + fs::absolute(page).string()) + " >" +
                          quote(out.string()) + " 2>" + quote(err.string());
  BrowserRun r;
  r.status = sh(cmd);
  r.out = slurp(out);
  r.log = slurp(err);
  return r;
}

/// The browser log's console lines (see the file comment), one per entry.
std::vector<std::string> console_lines(const std::string& log) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);)
    if (line.find(":CONSOLE") != std::string::npos || line.find("Uncaught") != std::string::npos)
      lines.push_back(line);
  return lines;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& l : v) s += l + "\n";
  return s;
}

std::uint32_t be32(const std::string& s, std::size_t at) {
  return (std::uint32_t{static_cast<unsigned char>(s[at])} << 24) |
         (std::uint32_t{static_cast<unsigned char>(s[at + 1])} << 16) |
         (std::uint32_t{static_cast<unsigned char>(s[at + 2])} << 8) |
         std::uint32_t{static_cast<unsigned char>(s[at + 3])};
}

class ReportBrowser : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::access(kChromium, X_OK) != 0) GTEST_SKIP() << kChromium << " is not installed";
  }
  nightsky::test::TempDir work_{"nightsky-report-e2e"};
};

TEST_F(ReportBrowser, ConsoleDetectionWorksOnACanaryPage) {
  // A script error, console.error and a malformed SVG path: each must show in the log, or the
  // clean-log assertion below would prove nothing.
  const fs::path page = work_ / "canary.html";
  std::ofstream(page) << "<!DOCTYPE html><html><body><svg viewBox=\"0 0 9 9\">"
                         "<path d=\"M1,1Lnan,2\"/></svg><script>console.error('canary-error');"
                         "notDefinedAnywhere();</script></body></html>";
  const BrowserRun r = chromium(work_.path, "--dump-dom", page, "canary");
  ASSERT_EQ(r.status, 0) << r.log;
  const std::string lines = joined(console_lines(r.log));
  EXPECT_NE(lines.find("canary-error"), std::string::npos) << r.log;
  EXPECT_NE(lines.find("Uncaught"), std::string::npos) << r.log;
  EXPECT_NE(lines.find("attribute d"), std::string::npos) << r.log;
}

TEST_F(ReportBrowser, SimulatedNightRendersCleanlyWithEveryPlot) {
  const fs::path a = work_ / "first.cap", b = work_ / "second.cap";
  const std::string sim = kBin +
                          "/nightsky-sim capture --rate-hz 1 --duration-s 3600 --telemetry"
                          " --outliers 0.002 --crc 0.002 --timeouts 0.002"
                          " --slow-arcsec 3 0 10";
  ASSERT_EQ(sh("timeout 300 " + sim + " -o " + quote(a.string()) + " >/dev/null 2>&1"), 0);
  ASSERT_EQ(sh("timeout 300 " + sim + " --seed 2 --start 2026-12-18T20:10:00Z -o " +
               quote(b.string()) + " >/dev/null 2>&1"),
            0);

  const fs::path artifacts = fs::path(kBin) / "test-artifacts";
  fs::create_directories(artifacts);
  const fs::path html = artifacts / "report.html", png = artifacts / "report.png";
  fs::remove(png);
  const fs::path report_out = work_ / "report.out";
  ASSERT_EQ(sh("timeout 300 " + kBin + "/nightsky-report " + quote(a.string()) + " " +
               quote(b.string()) + " -o " + quote(html.string()) +
               " --title 'Simulated night (e2e)' >" + quote(report_out.string()) + " 2>&1"),
            0)
      << slurp(report_out);
  EXPECT_NE(slurp(report_out).find("wrote"), std::string::npos);
  const std::string source = slurp(html);
  ASSERT_FALSE(source.empty());

  // The screenshot.
  const BrowserRun shot = chromium(
      work_.path, "--window-size=1400,4000 --screenshot=" + quote(png.string()), html, "shot");
  EXPECT_EQ(shot.status, 0) << shot.log;
  const std::string image = slurp(png);
  ASSERT_GT(image.size(), 20u * 1024u) << "screenshot missing or trivial: " << png;
  EXPECT_EQ(image.compare(0, 8, "\x89PNG\r\n\x1a\n"), 0) << "not a PNG";
  EXPECT_EQ(image.compare(12, 4, "IHDR"), 0);
  EXPECT_EQ(be32(image, 16), 1400u);  // width x height as requested
  EXPECT_EQ(be32(image, 20), 4000u);
  EXPECT_EQ(console_lines(shot.log), std::vector<std::string>{}) << joined(console_lines(shot.log));

  // The parsed DOM.
  const BrowserRun dom = chromium(work_.path, "--dump-dom", html, "dom");
  EXPECT_EQ(dom.status, 0) << dom.log;
  std::ofstream(artifacts / "report-dom.html") << dom.out;
  std::ofstream(artifacts / "chromium.log") << shot.log << dom.log;
  EXPECT_EQ(console_lines(dom.log), std::vector<std::string>{}) << joined(console_lines(dom.log));
  ASSERT_NE(dom.out.find("</html>"), std::string::npos) << "no DOM dumped";
  // Each plot as an <svg> with its id and class "plot" (Chromium serialises the attributes in
  // source order).
  for (const auto& id : kPlotIds)
    EXPECT_NE(dom.out.find("<svg id=\"" + id + "\" class=\"plot"), std::string::npos)
        << id << " missing from the DOM";
  // The two captures: a 10-min gap and a reconnect are drawn; the summary is there.
  EXPECT_NE(dom.out.find("class=\"gap\""), std::string::npos);
  EXPECT_NE(dom.out.find("class=\"reconnect\""), std::string::npos);
  EXPECT_NE(dom.out.find("id=\"verdict\""), std::string::npos);
  EXPECT_NE(dom.out.find("Simulated night (e2e)"), std::string::npos);
  EXPECT_EQ(source.find("http://"), std::string::npos);
  EXPECT_EQ(source.find("https://"), std::string::npos);
}

TEST(ReportProgram, MissingCaptureFailsWithoutWritingAPage) {
  const nightsky::test::TempDir work("nightsky-report-e2e");
  const fs::path out = work / "never.html";
  EXPECT_NE(sh(kBin + "/nightsky-report " + quote((work / "missing.cap").string()) + " -o " +
               quote(out.string()) + " >/dev/null 2>&1"),
            0);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
