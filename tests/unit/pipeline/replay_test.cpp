// Tier 3: replay of committed captures with committed expected output (a change in figures is a
// diff a reviewer sees: regenerate with tools/update-expected.sh), and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "nightsky/pipeline/samples_csv.hpp"
#include "support/json_compare.hpp"
#include "support/replay_json.hpp"
#include "support/temp_files.hpp"

using namespace nightsky;
using nlohmann::json;

namespace {

using test::replay_json;

const std::string kData = NIGHTSKY_TEST_DATA_DIR;

json read_json(const std::string& path) {
  std::ifstream f(path);
  return json::parse(f);
}

std::string write_temp(const std::string& name, const std::string& content) {
  static const test::TempDir dir("nightsky-replay-test");
  const auto path = std::filesystem::path(dir.path) / name;
  std::ofstream(path, std::ios::binary) << content;
  return path.string();
}

}  // namespace

TEST(Replay, CommittedCaptureGivesTheCommittedFigures) {
  const json got = replay_json({kData + "/night-faults.cap"});
  const json want = read_json(kData + "/night-faults.expected.json");
  EXPECT_EQ(nightsky::test::json_diff(got, want, 1e-9, 1e-9), "");
}

TEST(Replay, RejectionsMatchTheInjectedFaultsExactly) {
  const json s = replay_json({kData + "/night-faults.cap"});
  const json inj = read_json(kData + "/night-faults.truth.json")["injected"];
  const json& rej = s["samples"]["rejected"];
  EXPECT_EQ(s["samples"]["accepted"], inj["good"]);
  for (const char* k : {"crc", "timeout", "nack", "invalid", "outlier"})
    EXPECT_EQ(rej[k], inj[k]) << k;
  EXPECT_EQ(rej["clock"], 0);
  EXPECT_GT(inj["crc"].get<int>(), 5);
  EXPECT_GT(inj["junk_bursts"].get<int>(), 10);
  // Junk bursts and corrupted frames are link events, not samples.
  EXPECT_GE(s["link"]["bad_frames"].get<int>(), inj["junk_bursts"].get<int>());
  std::uint64_t total = s["samples"]["accepted"].get<std::uint64_t>();
  for (const auto& [k, v] : rej.items()) total += v.get<std::uint64_t>();
  EXPECT_EQ(total, inj["requests"].get<std::uint64_t>());  // every request accounted for once
}

TEST(Replay, MeasuresTheInjectedNoise) {
  const json s = replay_json({kData + "/night-faults.cap"});
  const json white = read_json(kData + "/night-faults.truth.json")["noise_arcsec"]["white"];
  for (int k = 0; k < 3; ++k) {
    const char* axis[3] = {"x", "y", "z"};
    EXPECT_NEAR(s["error_arcsec"][axis[k]]["std"].get<double>() / white[k].get<double>(), 1.0,
                0.06);
  }
  EXPECT_EQ(s["earth_rate"]["check"], "pass");
  EXPECT_EQ(s["tracker"]["ident"], "ST-16RT2 nightsky-sim 1.0");
}

TEST(Replay, StatsDocumentHasEveryRequiredKey) {
  const json s = replay_json({kData + "/night-faults.cap"});
  EXPECT_EQ(s["schema"], "nightsky-stats/1");
  EXPECT_EQ(s["source"], "replay");
  for (const char* k :
       {"samples", "link", "first_utc", "last_utc", "span_s", "corrections", "error_arcsec",
        "axis_angle_arcsec", "earth_rate", "axes", "fixed_frame", "windows"})
    EXPECT_TRUE(s.contains(k)) << k;
  for (const char* axis : {"x", "y", "z"}) {
    for (const char* k : {"mean", "rms", "std", "three_sigma", "max_abs"}) {
      EXPECT_TRUE(s["error_arcsec"][axis][k].is_number()) << axis << k;
      EXPECT_TRUE(s["axis_angle_arcsec"][axis][k].is_number()) << axis << k;
    }
    EXPECT_TRUE(s["axes"][axis]["dec_std_arcsec"].is_number());
    EXPECT_TRUE(s["axes"][axis]["ra_rate_rad_s"].is_number());
  }
  EXPECT_TRUE(s["error_arcsec"]["cross_boresight"]["rms"].is_number());
  EXPECT_EQ(s["fixed_frame"]["q_body_itrs"].size(), 4u);
  EXPECT_EQ(s["windows"]["last_600s"]["seconds"], 600.0);
  EXPECT_EQ(s["corrections"]["aberration"], "annual");
  EXPECT_EQ(s["first_utc"], "2026-12-18T19:00:00.000Z");
}

TEST(Replay, WrongQuaternionOrderIsDetectedAndTheRightOneFixesIt) {
  const std::string cap = kData + "/scalar-last.cap";
  const json wrong = replay_json({cap});
  EXPECT_EQ(wrong["earth_rate"]["check"], "fail");
  EXPECT_NE(wrong["earth_rate"]["reason"].get<std::string>().find("quaternion order"),
            std::string::npos);
  PipelineConfig cfg;
  cfg.tracker.convention.order = QuatOrder::scalar_last;
  const json right = replay_json({cap}, cfg);
  EXPECT_EQ(right["earth_rate"]["check"], "pass");
  EXPECT_LT(std::abs(right["earth_rate"]["relative_error"].get<double>()), 1e-4);
  EXPECT_EQ(right["samples"]["rejected"]["outlier"], 0);
}

TEST(Replay, SeveralCapturesAreOneNight) {
  const json one = replay_json({kData + "/night-faults.cap"});
  const json two = replay_json({kData + "/night-faults.cap", kData + "/night-faults.cap"});
  EXPECT_EQ(two["samples"]["accepted"].get<int>(), 2 * one["samples"]["accepted"].get<int>());
  EXPECT_EQ(two["link"]["resets"], 2);
}

// Issue 21: after a clean stop the daemon has counted one reset (its `link closed`); the end of
// the file right after it is the same reset, not a second one. Traffic after a close (a resume)
// makes the next end a reset of its own.
TEST(Replay, TheEndOfTheFileRightAfterLinkClosedIsTheSameReset) {
  std::string text = test::read_file(kData + "/night-faults.cap");
  const std::string closed =
      format_event(LinkEvent{LinkEvent::State::closed, {}, {}, "session end"});
  text += "1797621299662402890 ev " + closed + "\n";
  EXPECT_EQ(replay_json({write_temp("stopped.cap", text)})["link"]["resets"], 1);
  // A resume: closed, traffic again, and the file ends without a close (a crash).
  text += "1797621299762402890 rx c0\n";
  EXPECT_EQ(replay_json({write_temp("resumed.cap", text)})["link"]["resets"], 2);
}

TEST(ReplayBadInput, EmptyFileIsAClearError) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  auto r = replay_captures({write_temp("empty.cap", "")}, p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().to_string().find("empty"), std::string::npos) << r.error().to_string();
}

TEST(ReplayBadInput, WrongHeaderNamesLineOne) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  auto r = replay_captures({write_temp("hdr.cap", "# something else\n1 tx c0c0\n")}, p);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().line, 1u);
}

TEST(ReplayBadInput, GarbageAndOddHexNameTheirLine) {
  for (const char* bad : {"garbage here\n", "1797620400001250304 tx c00\n",
                          "1797620400001250304 tx zz\n", "notanumber tx c0c0\n"}) {
    Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
    auto r = replay_captures(
        {write_temp("bad.cap", std::string("# nightsky-capture 1\n# device: x\n") + bad)}, p);
    ASSERT_FALSE(r) << bad;
    EXPECT_EQ(r.error().line, 3u) << bad;
  }
}

TEST(ReplayBadInput, UnknownRecordTypesAreSkippedAndCounted) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  auto r = replay_captures(
      {write_temp("unk.cap", "# nightsky-capture 1\n1 zz whatever\n2 tx c0c0\n")}, p);
  ASSERT_TRUE(r);
  EXPECT_EQ(r.value().skipped_records, 1u);
}

TEST(ReplayBadInput, NoValidSampleGivesNullsNotACrash) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  // One COMBINATION request (the worked example) and no reply: a timeout.
  auto r = replay_captures(
      {write_temp("none.cap",
                  "# nightsky-capture 1\n1797620400001250304 tx c00e11922f1f00005069c0\n")},
      p);
  ASSERT_TRUE(r);
  const json s = p.stats_json();
  EXPECT_EQ(s["samples"]["accepted"], 0);
  EXPECT_EQ(s["samples"]["rejected"]["timeout"], 1);
  EXPECT_TRUE(s["error_arcsec"]["x"]["std"].is_null());
  EXPECT_TRUE(s["error_arcsec"]["cross_boresight"]["rms"].is_null());
  EXPECT_TRUE(s["first_utc"].is_null());
  EXPECT_TRUE(s["earth_rate"]["measured_rad_s"].is_null());
}

TEST(ReplayBadInput, TornLastLineIsAWarningAndIgnored) {
  std::ifstream in(kData + "/night-faults.cap");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  text.resize(text.size() - 7);  // a crash mid-write
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  auto r = replay_captures({write_temp("torn.cap", text)}, p);
  ASSERT_TRUE(r);
  ASSERT_EQ(r.value().warnings.size(), 1u);
  EXPECT_GT(p.stats_json()["samples"]["accepted"].get<int>(), 1700);
}

namespace nightsky {
namespace {

// The CSV shows the estimator's decisions (made once, on arrival): its status counts are the
// stats document's counts, outliers included, and every sample appears once, in request order.
TEST(SamplesCsv, StatusCountsEqualTheStatsDocument) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  ASSERT_TRUE(replay_captures({kData + "/night-faults.cap"}, p));
  p.finish();
  const json stats = p.stats_json();
  const test::TempDir dir("nightsky-csv-test");
  const std::string csv = dir.path + "/samples.csv";
  auto rows = write_samples_csv({kData + "/night-faults.cap"}, PipelineConfig{},
                                p.summary().figures.C_body_itrs_opt, csv);
  ASSERT_TRUE(rows) << rows.error();
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  std::map<std::string, std::uint64_t> count;
  std::int64_t prev_t = 0;
  std::uint64_t n = 0, judged_over_gate = 0;
  while (std::getline(in, line)) {
    ++n;
    std::vector<std::string> col;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) col.push_back(c);
    const std::int64_t t = std::stoll(col.at(0));
    EXPECT_GE(t, prev_t) << "row " << n;
    prev_t = t;
    ++count[col.at(2)];
    if (col.at(2) == "outlier" || col.at(2) == "accepted") {
      ASSERT_EQ(col.size(), 19u) << line;
      const double jx = std::stod(col[16]), jy = std::stod(col[17]), jz = std::stod(col[18]);
      if (std::sqrt(jx * jx + jy * jy + jz * jz) > 300.0) ++judged_over_gate;
    }
  }
  EXPECT_EQ(n, *rows);
  EXPECT_EQ(count["accepted"], stats["samples"]["accepted"].get<std::uint64_t>());
  std::uint64_t rejected_total = 0;
  for (const auto& [reason, c] : stats["samples"]["rejected"].items()) {
    EXPECT_EQ(count[reason], c.get<std::uint64_t>()) << reason;
    rejected_total += c.get<std::uint64_t>();
  }
  EXPECT_GT(count["outlier"], 0u);
  EXPECT_EQ(n, count["accepted"] + rejected_total);
  // The gate saw exactly the outliers above 300" (the start-up may judge by the consensus seed).
  EXPECT_EQ(judged_over_gate, count["outlier"]);
}

// Samples waiting for the start-up consensus reach the hook only once it is reached, and still in
// request order, each with the estimator's decision.
TEST(Pipeline, HookGetsEverySampleOnceInOrderWithItsDecision) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  std::vector<SampleEvent> seen;
  p.set_sample_hook([&](const SampleEvent& ev) { seen.push_back(ev); });
  ASSERT_TRUE(replay_captures({kData + "/night-faults.cap"}, p));
  p.finish();
  const auto s = p.summary();
  std::uint64_t accepted = 0, outliers = 0;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    if (i > 0) {
      EXPECT_GE(seen[i].t.ns, seen[i - 1].t.ns);
    }
    const bool judged = seen[i].obs.has_value();
    EXPECT_EQ(judged, seen[i].error_rad.has_value());
    if (!seen[i].rejected) {
      EXPECT_TRUE(judged);
      ++accepted;
    }
    if (seen[i].rejected == Rejection::outlier) {
      EXPECT_TRUE(judged);
      ++outliers;
    }
  }
  EXPECT_EQ(accepted, s.accepted);
  EXPECT_EQ(outliers, s.rejected[Rejection::outlier]);
  EXPECT_EQ(seen.size(), s.accepted + s.rejected.total());
  ASSERT_TRUE(p.last_decision());
}

}  // namespace
}  // namespace nightsky

namespace nightsky {
namespace {

TEST(StatsDocument, IntervalsVerdictAndThePapersFrame) {
  const json s = replay_json({kData + "/night-faults.cap"});
  for (const char* axis : {"x", "y", "z"}) {
    const json& a = s["error_arcsec"][axis];
    ASSERT_TRUE(a["n_eff"].is_number()) << axis;
    EXPECT_GT(a["n_eff"].get<double>(), 100.0);
    EXPECT_LE(a["n_eff"].get<double>(), s["samples"]["accepted"].get<double>());
    const double lo = a["std_ci95"][0].get<double>(), hi = a["std_ci95"][1].get<double>();
    EXPECT_LT(lo, a["std"].get<double>());
    EXPECT_GT(hi, a["std"].get<double>());
    EXPECT_TRUE(s["verdict"][axis]["result"].is_string());
  }
  // The injected noise is the datasheet's (5/5/55"): at 1,717 samples that is inconclusive,
  // never a failure.
  EXPECT_EQ(s["verdict"]["result"], "inconclusive");
  EXPECT_EQ(s["config"]["source"], "defaults");
  const json& m = s["fixed_frame"]["mean_of_axes"];
  ASSERT_TRUE(m["angle_from_wahba_arcsec"].is_number());
  EXPECT_LT(m["angle_from_wahba_arcsec"].get<double>(), 0.01);
}

// Every sample rejected because the clock is not synchronised: no verdict, and the reason says
// what to do about it.
TEST(StatsDocument, VerdictNoneNamesTheUnsynchronisedClock) {
  std::ifstream in(kData + "/night-faults.cap");
  std::stringstream text;
  std::string line;
  bool inserted = false;
  while (std::getline(in, line)) {
    if (!inserted && !line.empty() && line[0] != '#') {
      ClockState unsync;  // synchronised = false
      text << "1 ev " << format_event(ClockEvent{unsync}) << "\n";
      inserted = true;
    }
    text << line << "\n";
  }
  const json s = replay_json({write_temp("unsync.cap", text.str())});
  EXPECT_EQ(s["samples"]["accepted"], 0);
  EXPECT_GT(s["samples"]["rejected"]["clock"].get<int>(), 1000);
  EXPECT_EQ(s["verdict"]["result"], "none");
  ASSERT_EQ(s["verdict"]["reasons"].size(), 1u);
  const std::string why = s["verdict"]["reasons"][0];
  EXPECT_EQ(why.rfind("clock: ", 0), 0u) << why;
  EXPECT_NE(why.find("not synchronised"), std::string::npos) << why;
  EXPECT_NE(why.find("docs/clock.md"), std::string::npos) << why;
  EXPECT_NE(why.find("clock.require_sync"), std::string::npos) << why;
}

}  // namespace
}  // namespace nightsky
