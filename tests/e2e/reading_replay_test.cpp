// Every reading is configuration recorded in the capture (issue 20): a night recorded under the
// wrong quaternion order is re-decoded in the morning with `nightsky-replay --set` and gives the
// same figures as the night recorded right (to 1e-9 relative), and, left as recorded, its verdict
// is `none` naming the convention, in replay (JSON and text), in the report, and on the live
// daemon's socket.
#include <gtest/gtest.h>

#include <fstream>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/config/config.hpp"
#include "support/daemon_harness.hpp"
#include "support/json_compare.hpp"

namespace nightsky::test {
namespace {

/// A simulated night of 20 min at 1 Hz, with the configuration event nightskyd records (its
/// defaults: scalar-first) after the header, as if nightskyd had recorded it.
std::string recorded_night(const std::string& dir, const std::string& name,
                           const std::string& order) {
  const std::string raw = dir + "/" + name + ".raw.cap";
  const auto r = run_command(bin("nightsky-sim") + " capture -o " + raw +
                                 " --duration-s 1200 --rate-hz 1 --seed 31 --outliers 0.01 "
                                 "--quaternion-order " +
                                 order,
                             dir + "/sim.err");
  EXPECT_EQ(r.status, 0) << read_file(dir + "/sim.err");
  std::ifstream in(raw);
  const std::string path = dir + "/" + name + ".cap";
  std::ofstream out(path);
  std::string line;
  bool config_written = false;
  while (std::getline(in, line)) {
    if (!config_written && !line.empty() && line[0] != '#') {
      const std::string t = line.substr(0, line.find(' '));
      out << std::to_string(std::stoll(t) - 1) << " ev "
          << format_event(ConfigEvent{"test", to_toml(Config{})}) << "\n";
      config_written = true;
    }
    out << line << "\n";
  }
  return path;
}

nlohmann::json replay_json(const std::string& dir, const std::string& args) {
  const auto r =
      run_command(bin("nightsky-replay") + " --json --no-progress " + args, dir + "/replay.err");
  EXPECT_TRUE(r.status == 0 || r.status == 1) << read_file(dir + "/replay.err");
  return parse_or_null(r.out);
}

TEST(ReadingReplay, WrongOrderNightReplayedWithSetGivesTheRightNightsFigures) {
  TempDir tmp("nightsky-reading");
  const std::string right = recorded_night(tmp.path, "right", "scalar-first");
  const std::string wrong = recorded_night(tmp.path, "wrong", "scalar-last");
  const nlohmann::json a = replay_json(tmp.path, right);
  const nlohmann::json b =
      replay_json(tmp.path, "--set tracker.quaternion_order=scalar-last " + wrong);
  ASSERT_TRUE(a.is_object() && b.is_object());
  ASSERT_GT(a["samples"]["accepted"].get<int>(), 1000);
  // 1e-9 relative; figures that are zero by construction (the error means, ~1e-9", the
  // mean-of-axes angle, ~1e-5") are compared to 1e-9 in their own unit: the two simulated
  // nights' quaternions agree to the last bit or two, not bit for bit.
  for (const char* k :
       {"samples", "error_arcsec", "axes", "earth_rate", "fixed_frame", "verdict"}) {
    EXPECT_EQ(nightsky::test::json_diff(a[k], b[k], 1e-9, 1e-9), "") << k;
  }
  // The error classes and the Allan deviation likewise, with 1e-6" for a class whose variance is
  // zero within rounding (its sqrt(1e-16) ~ 1e-8": the square root amplifies the last bits).
  for (const char* k :
       {"error_classes_arcsec", "error_classes_ci95_arcsec", "allan_deviation_arcsec"})
    EXPECT_EQ(nightsky::test::json_diff(a[k], b[k], 1e-9, 1e-6), "") << k;
  for (const auto& [w, fig] : a["windows"].items()) {
    EXPECT_EQ(
        nightsky::test::json_diff(fig["error_arcsec"], b["windows"][w]["error_arcsec"], 1e-9, 1e-9),
        "")
        << w;
  }
  // The override is visible: the configuration block names the key that differs.
  EXPECT_EQ(b["config"]["source"], "flags") << b["config"];
  EXPECT_NE(b["config"].dump().find("tracker.quaternion_order"), std::string::npos) << b["config"];
  EXPECT_EQ(a["verdict"]["result"], "inconclusive") << a["verdict"];
}

TEST(ReadingReplay, WrongOrderNightAsRecordedHasVerdictNoneNamingTheConventionEverywhere) {
  TempDir tmp("nightsky-reading");
  const std::string wrong = recorded_night(tmp.path, "wrong", "scalar-last");
  const nlohmann::json j = replay_json(tmp.path, wrong);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["earth_rate"]["check"], "fail");
  EXPECT_EQ(j["verdict"]["result"], "none") << j["verdict"];
  for (const char* axis : {"x", "y", "z"}) EXPECT_EQ(j["verdict"][axis]["result"], "none");
  ASSERT_EQ(j["verdict"]["reasons"].size(), 1U);
  const std::string why = j["verdict"]["reasons"][0].get<std::string>();
  EXPECT_NE(why.find("tracker.quaternion_order = scalar-first"), std::string::npos) << why;
  EXPECT_NE(why.find("nightsky-probe"), std::string::npos) << why;

  // The text summary.
  const auto text =
      run_command(bin("nightsky-replay") + " --no-progress " + wrong, tmp.path + "/text.err");
  EXPECT_NE(text.out.find("verdict (95 %)      none"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("tracker.quaternion_order = scalar-first"), std::string::npos)
      << text.out;

  // The report.
  const std::string html = tmp.path + "/night.html";
  const auto rep =
      run_command(bin("nightsky-report") + " " + wrong + " -o " + html, tmp.path + "/report.err");
  ASSERT_EQ(rep.status, 0) << read_file(tmp.path + "/report.err");
  const std::string page = read_file(html);
  EXPECT_NE(page.find("NO VERDICT (none)"), std::string::npos);
  EXPECT_NE(page.find("tracker.quaternion_order = scalar-first"), std::string::npos);
}

TEST(ReadingReplay, LiveScalarLastTrackerReadWithTheDefaultHasVerdictNoneOnTheSocket) {
  TempDir tmp("nightsky-reading");
  DaemonRig rig(tmp.path);
  rig.write_config(0.05);
  ASSERT_TRUE(rig.start_sim(
      {"--rate-hz", "20", "--reply-delay-ms", "2", "--quaternion-order", "scalar-last"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  // Under 60 s of data the Earth-rate check fails as soon as the slope's sigma allows it.
  std::optional<nlohmann::json> s;
  ASSERT_TRUE(wait_until(
      [&] {
        s = rig.request("stats");
        return s && (*s)["verdict"]["result"] == "none" && (*s)["earth_rate"]["check"] == "fail";
      },
      120s))
      << (s ? s->dump() : "no stats") << rig.daemon_log();
  EXPECT_LT((*s)["span_s"].get<double>(), 60.0) << (*s)["span_s"];
  const std::string why = (*s)["verdict"]["reasons"][0].get<std::string>();
  EXPECT_NE(why.find("tracker.quaternion_order = scalar-first"), std::string::npos) << why;
}

}  // namespace
}  // namespace nightsky::test
