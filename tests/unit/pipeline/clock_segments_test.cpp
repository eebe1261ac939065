// Clock steps (issue 21): the committed faulty night with the wall clock stepped in its middle
// (+1 h, and -10 min), every later record's time tag moved by the step. Without the step's
// `clock_step` event the samples after it are judged against a frame built in the other time
// base (the finding: every one an outlier); with it the pipeline computes each clock segment with
// its own estimator, so each segment's figures are exactly those of its records replayed alone,
// and the headline is the segment with the most accepted samples.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "support/capture_records.hpp"
#include "support/json_compare.hpp"

namespace nightsky {
namespace {

using test::read_capture_records;

using nlohmann::json;

const std::string kNight = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";

CaptureRecord step_record(std::int64_t t_ns, double step_s) {
  CaptureRecord r;
  r.t_ns = t_ns;
  r.dir = CaptureRecord::Dir::ev;
  r.type = "ev";
  r.text = format_event(ClockStepEvent{step_s, t_ns - static_cast<std::int64_t>(step_s * 1e9)});
  return r;
}

json run(const std::vector<CaptureRecord>& recs) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  for (const auto& r : recs) p.on_record(r);
  p.end_stream();
  p.finish();
  return p.stats_json();
}

class ClockSegments : public ::testing::TestWithParam<double> {
 protected:
  void SetUp() override {
    recs_ = read_capture_records(kNight);
    ASSERT_GT(recs_.size(), 1000u);
    // The step lands before a request, a third into the night: the second segment is longer.
    cut_ = recs_.size() / 3;
    while (recs_[cut_].dir != CaptureRecord::Dir::tx) ++cut_;
    const auto step_ns = static_cast<std::int64_t>(GetParam() * 1e9);
    stepped_ = recs_;
    for (std::size_t i = cut_; i < stepped_.size(); ++i) stepped_[i].t_ns += step_ns;
    before_.assign(stepped_.begin(), stepped_.begin() + static_cast<std::ptrdiff_t>(cut_));
    after_.assign(stepped_.begin() + static_cast<std::ptrdiff_t>(cut_), stepped_.end());
    with_event_ = before_;
    with_event_.push_back(step_record(stepped_[cut_].t_ns, GetParam()));
    with_event_.insert(with_event_.end(), after_.begin(), after_.end());
  }
  std::vector<CaptureRecord> recs_, stepped_, before_, after_, with_event_;
  std::size_t cut_ = 0;
};

TEST_P(ClockSegments, WithoutTheEventTheSamplesAfterTheStepAreOutliers) {
  // The finding, reproduced: the same records with no clock_step event.
  const json night = run(recs_);
  const json stepped = run(stepped_);
  const json after = run(after_);
  const auto outliers = [](const json& j) {
    return j["samples"]["rejected"]["outlier"].get<std::uint64_t>();
  };
  // Nearly every sample after the step becomes an outlier (15 deg of Earth rotation per hour).
  EXPECT_GT(outliers(stepped),
            outliers(night) + after["samples"]["accepted"].get<std::uint64_t>() / 2);
  EXPECT_FALSE(stepped.contains("clock_segments"));
}

TEST_P(ClockSegments, EachSegmentHasTheFiguresOfItsRecordsAlone) {
  const json got = run(with_event_);
  const json first = run(before_);
  const json second = run(after_);
  ASSERT_TRUE(got.contains("clock_segments"));
  const json& cs = got["clock_segments"];
  EXPECT_EQ(cs["steps"], 1);
  ASSERT_EQ(cs["segments"].size(), 2u);
  const json& s0 = cs["segments"][0];
  const json& s1 = cs["segments"][1];
  EXPECT_TRUE(s0["step_before_s"].is_null());
  EXPECT_DOUBLE_EQ(s1["step_before_s"].get<double>(), GetParam());
  EXPECT_EQ(s0["samples"]["accepted"], first["samples"]["accepted"]);
  EXPECT_EQ(s1["samples"]["accepted"], second["samples"]["accepted"]);
  EXPECT_EQ(s0["samples"]["rejected"]["outlier"], first["samples"]["rejected"]["outlier"]);
  EXPECT_EQ(s1["samples"]["rejected"]["outlier"], second["samples"]["rejected"]["outlier"]);
  EXPECT_EQ(test::json_diff(s0["error_arcsec"], first["error_arcsec"], 1e-12, 0.0), "");
  EXPECT_EQ(test::json_diff(s1["error_arcsec"], second["error_arcsec"], 1e-12, 0.0), "");
  // No outlier flood: the night's outliers are the injected ones of the two parts.
  std::uint64_t outliers = 0;
  for (const auto& s : cs["segments"])
    outliers += s["samples"]["rejected"]["outlier"].get<std::uint64_t>();
  EXPECT_LE(outliers, run(recs_)["samples"]["rejected"]["outlier"].get<std::uint64_t>() + 1);
  // The headline is the longer second segment: the top-level figures are its own.
  EXPECT_EQ(cs["headline"], 1);
  EXPECT_EQ(got["samples"]["accepted"], second["samples"]["accepted"]);
  EXPECT_EQ(test::json_diff(got["error_arcsec"], second["error_arcsec"], 1e-12, 0.0), "");
  EXPECT_EQ(got["verdict"], second["verdict"]);
  EXPECT_EQ(got["first_utc"], second["first_utc"]);
}

TEST_P(ClockSegments, ReplayOfTheRecordsGivesTheLiveDocument) {
  // Live and replay are the same records through the same pipeline; the source key aside, the
  // documents are equal (what the e2e test shows through the daemon and a faked clock).
  Pipeline live(PipelineConfig{}, Pipeline::Source::live);
  for (const auto& r : with_event_) live.on_record(r);
  json l = live.stats_json();
  Pipeline replay(PipelineConfig{}, Pipeline::Source::replay);
  for (const auto& r : with_event_) replay.on_record(r);
  json r = replay.stats_json();
  l.erase("source");
  r.erase("source");
  EXPECT_EQ(test::json_diff(l, r, 0.0, 0.0), "");
}

TEST_P(ClockSegments, TheTypedSegmentsAreTheDocumentsToTheLetter) {
  // The finished segment is kept as C++ values (not as JSON read back): the snapshot that
  // nightskyctl, the report and the campaign read serialises to the document's own text.
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  for (const auto& r : with_event_) p.on_record(r);
  p.end_stream();
  p.finish();
  const StatsSnapshot s = p.stats_snapshot();
  ASSERT_TRUE(s.clock_segments);
  ASSERT_EQ(s.clock_segments->segments.size(), 2u);
  EXPECT_EQ(s.clock_segments->steps, 1u);
  EXPECT_EQ(s.clock_segments->segments[1].step_before_s, GetParam());
  EXPECT_GT(s.clock_segments->segments[0].samples.accepted, 0u);
  EXPECT_EQ(to_json(s).dump(), p.stats_json().dump());
  EXPECT_EQ(to_json(stats_from_json(p.stats_json())).dump(), p.stats_json().dump());
}

INSTANTIATE_TEST_SUITE_P(Steps, ClockSegments, ::testing::Values(3600.0, -600.0));

TEST(ClockSegments, TheEarlierSegmentIsTheHeadlineWhileItIsLonger) {
  auto recs = read_capture_records(kNight);
  ASSERT_GT(recs.size(), 1000u);
  std::size_t cut = recs.size() * 2 / 3;
  while (recs[cut].dir != CaptureRecord::Dir::tx) ++cut;
  for (std::size_t i = cut; i < recs.size(); ++i) recs[i].t_ns += 3600 * kNsPerSecond;
  std::vector<CaptureRecord> before(recs.begin(), recs.begin() + static_cast<std::ptrdiff_t>(cut));
  auto with = before;
  with.push_back(step_record(recs[cut].t_ns, 3600.0));
  with.insert(with.end(), recs.begin() + static_cast<std::ptrdiff_t>(cut), recs.end());
  const json got = run(with);
  const json first = run(before);
  EXPECT_EQ(got["clock_segments"]["headline"], 0);
  EXPECT_EQ(got["samples"]["accepted"], first["samples"]["accepted"]);
  EXPECT_EQ(test::json_diff(got["error_arcsec"], first["error_arcsec"], 1e-12, 0.0), "");
}

TEST(ClockSegments, ARequestAnsweredAcrossTheStepIsRejectedAsClock) {
  auto recs = read_capture_records(kNight);
  ASSERT_GT(recs.size(), 1000u);
  // The step between a request whose sample is usable and its reply.
  std::set<std::int64_t> usable;
  {
    // The samples the front passes to the estimator (Pipeline's FrontObserver).
    struct Usable final : FrontObserver {
      std::set<std::int64_t>* out = nullptr;
      void on_screened(UtcNs t, const std::optional<Rejection>& rejected) override {
        if (!rejected) out->insert(t.ns);
      }
      void on_clock_step(double /*step_s*/) override {}
    } observer;
    observer.out = &usable;
    Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
    p.set_front_observer(&observer);
    for (const auto& r : recs) p.on_record(r);
  }
  std::size_t tx = recs.size() / 2;
  while (recs[tx].dir != CaptureRecord::Dir::tx || recs[tx + 1].dir != CaptureRecord::Dir::rx ||
         usable.count(recs[tx].t_ns) == 0)
    ++tx;
  const std::size_t rx = tx + 1;
  const json plain = run(recs);
  std::vector<CaptureRecord> with(recs.begin(), recs.begin() + static_cast<std::ptrdiff_t>(rx));
  with.push_back(step_record(recs[rx].t_ns + 3600 * kNsPerSecond, 3600.0));
  for (std::size_t i = rx; i < recs.size(); ++i) {
    with.push_back(recs[i]);
    with.back().t_ns += 3600 * kNsPerSecond;
  }
  const json got = run(with);
  std::uint64_t clock = 0, accepted = 0;
  for (const auto& s : got["clock_segments"]["segments"]) {
    clock += s["samples"]["rejected"]["clock"].get<std::uint64_t>();
    accepted += s["samples"]["accepted"].get<std::uint64_t>();
  }
  EXPECT_EQ(clock, 1u);
  // Every other sample is where it was (the start-up of the second segment may decide one of
  // the injected outliers differently, never more).
  EXPECT_NEAR(static_cast<double>(accepted),
              static_cast<double>(plain["samples"]["accepted"].get<std::uint64_t>()) - 1.0, 1.0);
}

TEST(ClockStepEvent, RoundTripsBitForBit) {
  const std::string text = format_event(ClockStepEvent{-600.000123456, 1797620400123456789});
  auto back = parse_event(text);
  ASSERT_TRUE(back);
  const auto* s = std::get_if<ClockStepEvent>(&back.value());
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->step_s, -600.000123456);
  EXPECT_EQ(s->expected_ns, 1797620400123456789);
  EXPECT_FALSE(parse_event(R"({"event":"clock_step"})"));
  EXPECT_FALSE(parse_event(R"({"event":"clock_step","step_s":"big"})"));
}

}  // namespace
}  // namespace nightsky
