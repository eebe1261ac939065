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

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/cut_capture.hpp"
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
  r.out = nightsky::test::read_file(out);
  r.log = nightsky::test::read_file(err);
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
      << nightsky::test::read_file(report_out);
  EXPECT_NE(nightsky::test::read_file(report_out).find("wrote"), std::string::npos);
  const std::string source = nightsky::test::read_file(html);
  ASSERT_FALSE(source.empty());

  // The screenshot.
  const BrowserRun shot = chromium(
      work_.path, "--window-size=1400,4000 --screenshot=" + quote(png.string()), html, "shot");
  EXPECT_EQ(shot.status, 0) << shot.log;
  const std::string image = nightsky::test::read_file(png);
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

/// The number the page shows in the element with this id: the first number after the id's
/// opening tag (past "&lt; " of an upper bound and a <span class="v">); NaN when missing.
double page_number(const std::string& dom, const std::string& id) {
  const std::size_t at = dom.find("id=\"" + id + "\"");
  if (at == std::string::npos) return std::nan("");
  std::size_t i = dom.find('>', at);
  while (i != std::string::npos && i + 1 < dom.size()) {
    const char c = dom[i + 1];
    if ((c >= '0' && c <= '9') || c == '-') return std::strtod(dom.c_str() + i + 1, nullptr);
    if (c == '<') {
      i = dom.find('>', i + 1);  // into the next tag's content
      continue;
    }
    ++i;
  }
  return std::nan("");
}

/// The text of the element with this id (up to the next tag).
std::string page_text(const std::string& dom, const std::string& id) {
  const std::size_t at = dom.find("id=\"" + id + "\"");
  if (at == std::string::npos) return {};
  const std::size_t b = dom.find('>', at) + 1, e = dom.find('<', b);
  return dom.substr(b, e - b);
}

/// The figure a hat block publishes: its std, else its upper bound.
double hat_value(const nlohmann::json& h) {
  return h["std"].is_number() ? h["std"].get<double>() : h["upper_bound"].get<double>();
}

TEST_F(ReportBrowser, JointPageShowsTheJointDocumentsFigures) {
  // Three simulated trackers of one mount (1 h at 1 Hz); the site in a configuration, so that the
  // common part is also given about east, north and up.
  const fs::path night = work_ / "mount.cap";
  ASSERT_EQ(sh("timeout 300 " + kBin +
               "/nightsky-sim capture --trackers 3 --tracker-noise-arcsec 5 5 55 3 3 30 8 8 80"
               " --rate-hz 1 --duration-s 3600 --seed 11 -o " +
               quote(night.string()) + " >/dev/null 2>&1"),
            0);
  const fs::path cfg = work_ / "site.toml";
  std::ofstream(cfg) << "[site]\nlatitude_deg = 35.7\nlongitude_deg = 51.4\n";
  std::string inputs;
  for (int k = 1; k <= 3; ++k)
    inputs += " " + quote((work_ / ("mount." + std::to_string(k) + ".cap")).string());
  const fs::path doc_path = work_ / "joint.json";
  ASSERT_EQ(sh("timeout 300 " + kBin + "/nightsky-replay --joint --json --config " +
               quote(cfg.string()) + inputs + " >" + quote(doc_path.string()) + " 2>/dev/null"),
            0);
  const auto doc = nlohmann::json::parse(nightsky::test::read_file(doc_path));
  const auto truth =
      nlohmann::json::parse(nightsky::test::read_file(night.string() + ".truth.json"));

  const fs::path artifacts = fs::path(kBin) / "test-artifacts";
  fs::create_directories(artifacts);
  const fs::path html = artifacts / "joint.html";
  const fs::path out = work_ / "joint-report.out";
  ASSERT_EQ(sh("timeout 300 " + kBin + "/nightsky-report --joint --config " + quote(cfg.string()) +
               inputs + " -o " + quote(html.string()) + " >" + quote(out.string()) + " 2>&1"),
            0)
      << nightsky::test::read_file(out);
  EXPECT_NE(nightsky::test::read_file(out).find("3 trackers, 3599 paired epochs"),
            std::string::npos)
      << nightsky::test::read_file(out);

  const BrowserRun dom = chromium(work_.path, "--dump-dom", html, "joint-dom");
  EXPECT_EQ(dom.status, 0) << dom.log;
  std::ofstream(artifacts / "joint-dom.html") << dom.out;
  EXPECT_EQ(console_lines(dom.log), std::vector<std::string>{}) << joined(console_lines(dom.log));
  ASSERT_NE(dom.out.find("</html>"), std::string::npos) << "no DOM dumped";
  for (const char* id : {"plot-joint-std-cross", "plot-joint-std-boresight", "plot-common-east",
                         "plot-common-north", "plot-common-up", "plot-common-allan",
                         "plot-angle-0-1", "plot-angle-0-2", "plot-angle-1-2"})
    EXPECT_NE(dom.out.find(std::string("<svg id=\"") + id + "\" class=\"plot"), std::string::npos)
        << id << " missing from the DOM";

  // Every figure on the page is the joint document's, to the 3 decimals shown.
  constexpr double kShown = 0.0005 + 1e-9;
  EXPECT_EQ(page_number(dom.out, "epochs"), doc["epochs"].get<double>());
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& t = doc["trackers"][k];
    const std::string ks = std::to_string(k);
    for (const char* a : {"x", "y", "z"}) {
      const std::string id = ks + "-" + a;
      EXPECT_NEAR(page_number(dom.out, "single-" + id), t["single"][a]["std"].get<double>(), kShown)
          << id;
      EXPECT_NEAR(page_number(dom.out, "own-" + id), hat_value(t["own"][a]), kShown) << id;
    }
    EXPECT_EQ(page_text(dom.out, "verdict-single-" + ks), t["verdict"]["single"]["result"]) << k;
    EXPECT_EQ(page_text(dom.out, "verdict-own-" + ks), t["verdict"]["own"]["result"]) << k;
    // And the own figures hold the simulator's truth: within their 95 % intervals (this seed),
    // and x, y within 8 % (1 h: a std of a std ~ 1.2 %, the hat's leakage of the roll noise a few
    // %; z, the roll, is separated less well: its interval is about +-10 %).
    std::size_t ai = 0;
    for (const char* a : {"x", "y", "z"}) {
      const double own = page_number(dom.out, "own-" + ks + "-" + a);
      const double real = truth["trackers"][k]["own_std_arcsec"][ai++].get<double>();
      const auto& ci = t["own"][a]["std_ci95"];
      ASSERT_TRUE(ci.is_array()) << k << a;
      EXPECT_LE(ci[0].get<double>(), real) << k << a;
      EXPECT_GE(ci[1].get<double>(), real) << k << a;
      if (std::string(a) != "z") {
        EXPECT_NEAR(own / real, 1.0, 0.08) << k << a;
      }
    }
  }
  // The quiet tracker passes on its own noise; the 8/8/80" one fails on both.
  EXPECT_EQ(page_text(dom.out, "verdict-own-1"), "pass");
  EXPECT_EQ(page_text(dom.out, "verdict-own-2"), "fail");
  for (const char* a : {"x", "y", "z", "east", "north", "up"})
    EXPECT_NEAR(page_number(dom.out, std::string("common-") + a), hat_value(doc["common"][a]),
                kShown)
        << a;
  for (const auto& p : doc["pairs"]) {
    const std::string id =
        "pair-" + std::to_string(p["a"].get<int>()) + "-" + std::to_string(p["b"].get<int>());
    EXPECT_NEAR(page_number(dom.out, id + "-x"), p["relative_std_arcsec"]["x"].get<double>(),
                kShown);
    EXPECT_NEAR(page_number(dom.out, id + "-angle-std"),
                p["inter_boresight_angle_arcsec"]["std"].get<double>(), kShown);
    EXPECT_NEAR(page_number(dom.out, id + "-angle-max"),
                p["inter_boresight_angle_arcsec"]["max_abs_dev"].get<double>(), kShown);
    EXPECT_NEAR(page_number(dom.out, id + "-drift"),
                p["relative_frame_drift_arcsec_per_h"].get<double>(), kShown);
  }
  EXPECT_NE(dom.out.find("N-cornered hat"), std::string::npos);
}

TEST_F(ReportBrowser, JointCampaignPageShowsTheJointCampaignDocumentsFigures) {
  // Three trackers' state directories over two nights (30 min at 1 Hz each); the first tracker's
  // second night split into two sessions; a night only the third tracker recorded.
  const auto sim = [&](const std::string& args) {
    return sh("timeout 300 " + kBin + "/nightsky-sim capture --rate-hz 1 " + args +
              " >/dev/null 2>&1");
  };
  ASSERT_EQ(sim("--duration-s 1800 --trackers 3 --tracker-noise-arcsec 5 5 55 3 3 30 8 8 80 "
                "--seed 21 --start 2026-12-18T19:00:00Z -o " +
                quote((work_ / "n1.cap").string())),
            0);
  ASSERT_EQ(sim("--duration-s 1800 --trackers 3 --tracker-noise-arcsec 5 5 55 3 3 30 8 8 80 "
                "--seed 22 --start 2026-12-19T19:00:00Z -o " +
                quote((work_ / "n2.cap").string())),
            0);
  ASSERT_EQ(sim("--duration-s 300 --seed 23 --start 2026-12-21T19:00:00Z -o " +
                quote((work_ / "lone.cap").string())),
            0);
  const auto place = [&](const std::string& state, const std::string& session,
                         const std::string& text) {
    fs::create_directories(work_ / state / session);
    std::ofstream(work_ / state / session / "capture") << text;
  };
  const char* const states[3] = {"a", "b", "c"};
  for (int k = 0; k < 3; ++k) {
    const std::string K = std::to_string(k + 1);
    place(states[k], "s1", nightsky::test::read_file(work_ / ("n1." + K + ".cap")));
    if (k == 0) {
      const auto halves = nightsky::test::cut_capture((work_ / "n2.1.cap").string());
      place("a", "s2", halves.header + halves.first);
      place("a", "s3", halves.header + halves.second);
    } else {
      place(states[k], "s2", nightsky::test::read_file(work_ / ("n2." + K + ".cap")));
    }
  }
  place("c", "s9", nightsky::test::read_file(work_ / "lone.cap"));
  const std::string dirs = " " + quote((work_ / "a").string()) + " " +
                           quote((work_ / "b").string()) + " " + quote((work_ / "c").string());
  const fs::path doc_path = work_ / "joint-campaign.json";
  ASSERT_EQ(sh("timeout 300 " + kBin + "/nightsky-replay --campaign --joint --json" + dirs + " >" +
               quote(doc_path.string()) + " 2>/dev/null"),
            0);
  const auto doc = nlohmann::json::parse(nightsky::test::read_file(doc_path));
  ASSERT_EQ(doc["nights"].size(), 2u);
  ASSERT_EQ(doc["unpaired"].size(), 1u);

  const fs::path artifacts = fs::path(kBin) / "test-artifacts";
  fs::create_directories(artifacts);
  const fs::path html = artifacts / "joint-campaign.html";
  const fs::path out = work_ / "joint-campaign.out";
  ASSERT_EQ(sh("timeout 300 " + kBin + "/nightsky-report --campaign --joint --night-pages" + dirs +
               " -o " + quote(html.string()) + " >" + quote(out.string()) + " 2>&1"),
            0)
      << nightsky::test::read_file(out);
  EXPECT_NE(nightsky::test::read_file(out).find("2 joint nights, 1 without a joint night"),
            std::string::npos)
      << nightsky::test::read_file(out);

  const BrowserRun dom = chromium(work_.path, "--dump-dom", html, "joint-campaign-dom");
  EXPECT_EQ(dom.status, 0) << dom.log;
  std::ofstream(artifacts / "joint-campaign-dom.html") << dom.out;
  EXPECT_EQ(console_lines(dom.log), std::vector<std::string>{}) << joined(console_lines(dom.log));
  ASSERT_NE(dom.out.find("</html>"), std::string::npos) << "no DOM dumped";
  for (const std::string id :
       {"plot-jc-common", "plot-jc-tracker-0-cross", "plot-jc-tracker-0-boresight",
        "plot-jc-tracker-1-cross", "plot-jc-tracker-2-boresight"})
    EXPECT_NE(dom.out.find("<svg id=\"" + id + "\" class=\"plot"), std::string::npos)
        << id << " missing from the DOM";

  // Every figure on the page is the document's, to the 3 decimals shown.
  constexpr double kShown = 0.0005 + 1e-9;
  for (std::size_t n = 0; n < 2; ++n) {
    const auto& joint = doc["nights"][n]["joint"];
    const std::string N = std::to_string(n + 1);
    EXPECT_EQ(page_number(dom.out, "jc-epochs-" + N), joint["epochs"].get<double>()) << N;
    EXPECT_GT(joint["epochs"].get<int>(), 1700);
    for (const char* a : {"x", "y", "z"})
      EXPECT_NEAR(page_number(dom.out, "jc-common-" + N + "-" + a), hat_value(joint["common"][a]),
                  kShown)
          << N << a;
    for (std::size_t k = 0; k < 3; ++k) {
      const auto& t = joint["trackers"][k];
      const std::string id = std::to_string(k) + "-" + N;
      for (const char* a : {"x", "y", "z"}) {
        EXPECT_NEAR(page_number(dom.out, "jc-single-" + id + "-" + a),
                    t["single"][a]["std"].get<double>(), kShown)
            << id << a;
        EXPECT_NEAR(page_number(dom.out, "jc-own-" + id + "-" + a), hat_value(t["own"][a]), kShown)
            << id << a;
      }
      EXPECT_EQ(page_text(dom.out, "jc-verdict-single-" + id), t["verdict"]["single"]["result"]);
      EXPECT_EQ(page_text(dom.out, "jc-verdict-own-" + id), t["verdict"]["own"]["result"]);
    }
    // Each night links to its joint page, written beside: the same night's figures.
    const std::string link = "id=\"jc-night-" + N + "-page\" href=\"";
    const std::size_t at = dom.out.find(link);
    ASSERT_NE(at, std::string::npos) << N;
    const std::size_t b = at + link.size();
    const std::string page = dom.out.substr(b, dom.out.find('"', b) - b);
    const std::string night_html = nightsky::test::read_file(artifacts / page);
    EXPECT_EQ(page_number(night_html, "epochs"), joint["epochs"].get<double>()) << page;
    EXPECT_NEAR(page_number(night_html, "own-1-x"), hat_value(joint["trackers"][1]["own"]["x"]),
                kShown);
  }
  // The split night names its sessions; the lone night its reason.
  EXPECT_NE(dom.out.find("s2 + s3"), std::string::npos);
  EXPECT_NE(dom.out.find(doc["unpaired"][0]["reason"].get<std::string>()), std::string::npos)
      << doc["unpaired"][0].dump();
  EXPECT_EQ(page_number(dom.out, "jc-nights-of-2"), 2.0);
}

TEST(ReportProgram, JointBadCommandLines) {
  const nightsky::test::TempDir work("nightsky-report-joint-bad");
  const fs::path cap = work / "one.cap", out = work / "never.html";
  ASSERT_EQ(sh(kBin + "/nightsky-sim capture --duration-s 60 -o " + quote(cap.string()) +
               " >/dev/null 2>&1"),
            0);
  const std::string report = kBin + "/nightsky-report --joint ";
  EXPECT_EQ(sh(report + quote(cap.string()) + " -o " + quote(out.string()) + " 2>/dev/null"), 64);
  // --campaign --joint takes two or more state directories; --night-pages goes with it only.
  EXPECT_EQ(sh(report + "--campaign " + quote(cap.string()) + " -o " + quote(out.string()) +
               " 2>/dev/null"),
            64);
  EXPECT_EQ(sh(report + "--night-pages " + quote(cap.string()) + " " + quote(cap.string()) +
               " -o " + quote(out.string()) + " 2>/dev/null"),
            64);
  EXPECT_EQ(sh(report + quote(cap.string()) + " " + quote((work / "missing.cap").string()) +
               " -o " + quote(out.string()) + " 2>/dev/null"),
            66);  // EX_NOINPUT, as for one capture
  EXPECT_FALSE(fs::exists(out));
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
