// Tier 2-3: a campaign of simulated nights: grouping by session, a corrupt night listed with its
// reason, every other night's stats document equal to its one-night replay, and the fixed
// frame's drift between nights equal to the mount rotation injected between the sim runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "nightsky/campaign/campaign_inputs.hpp"
#include "nightsky/campaign/campaign_json.hpp"
#include "nightsky/campaign/campaign_replay.hpp"
#include "nightsky/capture/capture_archive.hpp"
#include "nightsky/config/replay_config.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/linalg.hpp"
#include "nightsky/core/rotation.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "nightsky/protocol/protocol_config.hpp"
#include "nightsky/report/campaign_html.hpp"
#include "nightsky/report/svg_plot.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "support/sim_night.hpp"
#include "support/temp_files.hpp"

using namespace nightsky;
namespace fs = std::filesystem;

namespace {

constexpr double kElevationADeg = 80.0;
constexpr double kElevationBDeg = 80.01;  ///< 36" between the nights: the mount moved

sim::GeneratorConfig night_config(const char* start_iso, double elevation_deg, unsigned seed) {
  sim::GeneratorConfig g;
  g.start = nightsky::test::utc(start_iso);
  g.duration_s = 900.0;
  g.rate_hz = 2.0;
  g.telemetry = true;
  g.sky.mounting.elevation_deg = elevation_deg;
  g.sky.seed = seed;
  g.faults.crc = 0.01;
  return g;
}

/// The one-night replay, as nightsky-replay does it (recorded configuration, else defaults).
nlohmann::json single_replay(const std::vector<std::string>& captures) {
  const auto found = find_recorded_config(captures);
  EXPECT_TRUE(found);
  const ReplayConfig rc = resolve_replay_config(found.value(), "");
  Pipeline p(rc.config, Pipeline::Source::replay);
  p.set_config_provenance(rc.provenance);
  EXPECT_TRUE(replay_captures(captures, p));
  p.finish();
  return p.stats_json();
}

/// The detector temperature's range over the accepted samples, as the samples' decisions show
/// it (a sample hook): what the campaign's per-night range must equal.
std::array<double, 2> hook_temperature_range(const std::vector<std::string>& captures) {
  const ReplayConfig rc = resolve_replay_config(find_recorded_config(captures).value(), "");
  Pipeline p(rc.config, Pipeline::Source::replay);
  std::array<double, 2> r{INFINITY, -INFINITY};
  std::size_t n = 0;
  p.set_sample_hook([&](const SampleEvent& ev) {
    if (ev.rejected || !ev.solution || !ev.solution->hw) return;
    const double t = ev.solution->hw->detector_temp_raw * nsp::kDetectorTempDegCPerCount;
    r = {std::min(r[0], t), std::max(r[1], t)};
    ++n;
  });
  EXPECT_TRUE(replay_captures(captures, p));
  p.finish();
  EXPECT_GT(n, 1000u);
  return r;
}

double angle_arcsec(const nlohmann::json& qa, const nlohmann::json& qb) {
  auto C = [](const nlohmann::json& q) {
    return dcm_from_quat(
        Quat{q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>()});
  };
  return rad_to_arcsec(so3_log(C(qb) * C(qa).transpose()).norm());
}

/// A campaign directory: night A split over two files of one session, night B archived in a
/// session directory, night C a truncated archive.
struct Campaign {
  test::TempDir dir{"nightsky-campaign"};
  std::string a1, a2, b_dir, c_zst;
  nlohmann::json truth_a, truth_b;

  Campaign() {
    auto ga = night_config("2026-12-18T19:00:00Z", kElevationADeg, 11);
    ga.session_id = "2026-12-18T19-00-00Z";
    a1 = (dir / "a-part1.cap").string();
    truth_a = sim::generate_capture(ga, a1).truth;
    ga.start = nightsky::test::utc("2026-12-18T19:20:00Z");
    ga.sky.seed = 12;
    a2 = (dir / "a-part2.cap").string();
    sim::generate_capture(ga, a2);

    b_dir = (dir / "2026-12-19T19-00-00Z").string();
    fs::create_directory(b_dir);
    truth_b = sim::generate_capture(night_config("2026-12-19T19:00:00Z", kElevationBDeg, 21),
                                    b_dir + "/capture")
                  .truth;
    EXPECT_TRUE(archive_capture(b_dir + "/capture"));

    const std::string c = (dir / "c.cap").string();
    sim::generate_capture(night_config("2026-12-20T19:00:00Z", kElevationBDeg, 31), c);
    auto arch = archive_capture(c);
    EXPECT_TRUE(arch);
    c_zst = c + ".zst";
    fs::resize_file(c_zst, fs::file_size(c_zst) * 2 / 3);  // a copy cut short
  }
};

}  // namespace

TEST(CampaignInputs, GroupsBySessionInTimeOrderAndListsMissingInputs) {
  Campaign cp;
  const std::string missing = (cp.dir / "nope.cap").string();
  // Night A's second file first on the command line: its session event puts it second.
  const auto nights = group_campaign_inputs({cp.c_zst, cp.a2, missing, cp.b_dir, cp.a1});
  ASSERT_EQ(nights.size(), 4u);
  EXPECT_EQ(nights[0].session, "2026-12-18T19-00-00Z");
  EXPECT_EQ(nights[0].captures, (std::vector<std::string>{cp.a1, cp.a2}));
  EXPECT_EQ(nights[1].session, "2026-12-19T19-00-00Z");  // the session directory's name
  EXPECT_EQ(nights[1].captures, (std::vector<std::string>{cp.b_dir + "/capture.zst"}));
  EXPECT_EQ(nights[2].captures, (std::vector<std::string>{cp.c_zst}));
  EXPECT_TRUE(nights[2].error.empty());  // its start reads well: the cut is found in replay
  EXPECT_EQ(nights[3].exit_code, kExitNoInput);
  EXPECT_NE(nights[3].error.find(missing), std::string::npos) << nights[3].error;
}

TEST(CampaignInputs, StateDirectoryGivesItsSessionsOnceAndAnEmptySessionIsMissing) {
  test::TempDir dir;
  for (const char* s : {"2026-12-18T19-00-00Z", "2026-12-19T19-00-00Z", "2026-12-20T19-00-00Z"})
    fs::create_directory(dir / s);
  auto g = night_config("2026-12-19T19:00:00Z", 90.0, 1);
  g.duration_s = 20.0;
  sim::generate_capture(g, (dir / "2026-12-19T19-00-00Z/capture").string());
  g.start = nightsky::test::utc("2026-12-18T19:00:00Z");
  sim::generate_capture(g, (dir / "2026-12-18T19-00-00Z/capture").string());
  fs::create_directory_symlink(dir / "2026-12-19T19-00-00Z", dir / "current");
  const auto nights = group_campaign_inputs({dir.path});
  ASSERT_EQ(nights.size(), 3u);
  EXPECT_EQ(nights[0].session, "2026-12-18T19-00-00Z");
  EXPECT_EQ(nights[1].session, "2026-12-19T19-00-00Z");
  EXPECT_EQ(nights[2].session, "2026-12-20T19-00-00Z");
  EXPECT_EQ(nights[2].exit_code, kExitNoInput);
  EXPECT_NE(nights[2].error.find("without capture or capture.zst"), std::string::npos);
}

TEST(CampaignReplay, FiguresEqualOneNightReplaysAndTheCorruptNightHasItsReason) {
  Campaign cp;
  const auto inputs = group_campaign_inputs({cp.a1, cp.a2, cp.b_dir, cp.c_zst});
  ASSERT_EQ(inputs.size(), 3u);
  CampaignOptions opt;
  opt.workers = 3;
  const auto nights = replay_campaign(inputs, opt);
  ASSERT_EQ(nights.size(), 3u);

  ASSERT_TRUE(nights[0].ok) << nights[0].error;
  ASSERT_TRUE(nights[1].ok) << nights[1].error;
  EXPECT_EQ(to_json(nights[0].stats).dump(), single_replay({cp.a1, cp.a2}).dump());
  EXPECT_EQ(to_json(nights[1].stats).dump(), single_replay({cp.b_dir + "/capture.zst"}).dump());
  // Two 900 s files at 2 Hz, a few CRC rejections.
  EXPECT_GT(nights[0].stats.samples.accepted, 3400u);
  ASSERT_TRUE(nights[0].temperature_degC);
  EXPECT_LT((*nights[0].temperature_degC)[0], (*nights[0].temperature_degC)[1]);
  const auto want = hook_temperature_range({cp.a1, cp.a2});
  EXPECT_EQ((*nights[0].temperature_degC)[0], want[0]);
  EXPECT_EQ((*nights[0].temperature_degC)[1], want[1]);

  EXPECT_FALSE(nights[2].ok);
  EXPECT_EQ(nights[2].exit_code, kExitDataErr);
  EXPECT_NE(nights[2].error.find(cp.c_zst), std::string::npos) << nights[2].error;
  EXPECT_NE(nights[2].error.find("offset"), std::string::npos) << nights[2].error;
  EXPECT_EQ(campaign_exit_status(nights), kExitDataErr);

  // One worker: the same document.
  opt.workers = 1;
  EXPECT_EQ(make_campaign_json(replay_campaign(inputs, opt)).dump(),
            make_campaign_json(nights).dump());
}

TEST(CampaignJson, SummaryCountsTrendAndFrameDriftEqualTheInjectedMountRotation) {
  Campaign cp;
  const auto nights = replay_campaign(group_campaign_inputs({cp.a1, cp.a2, cp.b_dir, cp.c_zst}));
  const auto doc = make_campaign_json(nights);
  EXPECT_EQ(doc["schema"], "nightsky-campaign/1");
  ASSERT_EQ(doc["nights"].size(), 3u);
  EXPECT_EQ(doc["nights"][0]["stats"], to_json(nights[0].stats));
  EXPECT_EQ(doc["nights"][2]["ok"], false);
  EXPECT_EQ(doc["nights"][2]["exit_status"], kExitDataErr);
  const auto& s = doc["summary"];
  EXPECT_EQ(s["nights"], 3);
  EXPECT_EQ(s["ok"], 2);
  EXPECT_EQ(s["failed"], 1);
  EXPECT_EQ(s["verdicts"]["pass"].get<int>() + s["verdicts"]["fail"].get<int>() +
                s["verdicts"]["inconclusive"].get<int>() + s["verdicts"]["none"].get<int>(),
            2);
  for (std::size_t a = 0; a < 3; ++a) {
    const char* k = a == 0 ? "x" : a == 1 ? "y" : "z";
    ASSERT_EQ(s["std_arcsec"][k]["per_night"].size(), 3u);
    EXPECT_TRUE(s["std_arcsec"][k]["per_night"][2].is_null());
    ASSERT_TRUE(nights[0].stats.error_arcsec[a].std && nights[1].stats.error_arcsec[a].std);
    EXPECT_EQ(s["std_arcsec"][k]["per_night"][1], *nights[1].stats.error_arcsec[a].std);
    // Two nights (about) a day apart: the trend is their difference per day.
    const double d = *nights[1].stats.error_arcsec[a].std - *nights[0].stats.error_arcsec[a].std;
    const double days = s["frame_drift"][0]["days"].get<double>();
    EXPECT_NEAR(s["std_arcsec"][k]["trend_arcsec_per_day"].get<double>(), d / days, 1e-9);
  }

  // The injected mount rotation: the elevation moved by 0.01 deg between the sim runs.
  const double injected = angle_arcsec(cp.truth_a["q_body_itrs"], cp.truth_b["q_body_itrs"]);
  EXPECT_NEAR(injected, 36.0, 1e-6);
  ASSERT_EQ(s["frame_drift"].size(), 1u);
  const auto& drift = s["frame_drift"][0];
  EXPECT_EQ(drift["from"], "2026-12-18T19-00-00Z");
  EXPECT_EQ(drift["to"], "2026-12-19T19-00-00Z");
  EXPECT_NEAR(drift["days"].get<double>(), 1.0, 1e-4);
  // A tilt of the boresight is a turn about a cross-boresight axis, known to ~5"/sqrt(n) per
  // night (0.1" here): within 1" of the injected angle.
  EXPECT_NEAR(drift["angle_arcsec"].get<double>(), injected, 1.0);
  const auto& r = drift["rotation_body_arcsec"];
  EXPECT_NEAR(std::hypot(r[0].get<double>(), r[1].get<double>()), injected, 1.0);
  EXPECT_LT(std::abs(r[2].get<double>()), 6.0);  // about the boresight: its noise only
  EXPECT_EQ(s["frame_drift_max_arcsec"], drift["angle_arcsec"]);

  const std::string text = format_campaign_text(doc);
  EXPECT_NE(text.find("3 nights, 2 analysed, 1 failed"), std::string::npos) << text;
  EXPECT_NE(text.find("FAILED: " + nights[2].error), std::string::npos) << text;
}

TEST(CampaignHtml, TableRowPerNightPlotsAndSectionsWithTheFailureReason) {
  Campaign cp;
  const auto doc = make_campaign_json(
      replay_campaign(group_campaign_inputs({cp.a1, cp.a2, cp.b_dir, cp.c_zst})));
  const std::string html = render_campaign_html(doc);
  auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (auto p = html.find(what); p != std::string::npos; p = html.find(what, p + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<svg id=\"plot-campaign-std\""), 1u);
  EXPECT_EQ(count("<svg id=\"plot-campaign-drift\""), 1u);
  EXPECT_EQ(count("<table id=\"campaign-nights\""), 1u);
  for (int i = 1; i <= 3; ++i) {
    EXPECT_EQ(count("href=\"#night-" + std::to_string(i) + "\""), 1u) << i;
    EXPECT_EQ(count("<section class=\"night\" id=\"night-" + std::to_string(i) + "\""), 1u) << i;
  }
  // Each night's x std with its interval, as the table shows it (2 decimals).
  const auto& x = doc["nights"][1]["stats"]["error_arcsec"]["x"];
  char cell[96];
  std::snprintf(cell, sizeof cell, "%.2f [%.2f, %.2f]", x["std"].get<double>(),
                x["std_ci95"][0].get<double>(), x["std_ci95"][1].get<double>());
  EXPECT_NE(html.find(cell), std::string::npos) << cell;
  EXPECT_NE(html.find("not analysed: " + svg::escape(doc["nights"][2]["error"].get<std::string>())),
            std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
}
