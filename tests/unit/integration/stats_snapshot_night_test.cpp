// The typed stats document on a simulated night (stats/stats_snapshot.hpp): the daemon's
// document of a night with a clock step, a mark and the daemon block, read and written again,
// is the same text, and the values read are the pipeline's.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/daemon/stats_builder.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "nightsky/stats/stats_snapshot.hpp"
#include "support/capture_records.hpp"
#include "support/temp_files.hpp"
#include "support/utc.hpp"

namespace nightsky {
namespace {

using nlohmann::json;

using test::event_record;

/// A 15-minute simulated night at 2 Hz with CRC faults and temperatures; from a third of it on,
/// the clock stepped by +600 s (a clock_step event, then a mark).
std::vector<CaptureRecord> stepped_night(const test::TempDir& dir) {
  sim::GeneratorConfig g;
  g.start = test::utc("2026-12-18T19:00:00Z");
  g.duration_s = 900.0;
  g.telemetry = true;
  g.sky.seed = 5;
  g.faults.crc = 0.01;
  const std::string path = (dir / "night.cap").string();
  sim::generate_capture(g, path);
  std::vector<CaptureRecord> recs = test::read_capture_records(path);
  std::size_t cut = recs.size() / 3;
  while (recs[cut].dir != CaptureRecord::Dir::tx) ++cut;
  const std::int64_t step_ns = 600'000'000'000;
  for (std::size_t i = cut; i < recs.size(); ++i) recs[i].t_ns += step_ns;
  const std::int64_t t = recs[cut].t_ns;
  recs.insert(recs.begin() + static_cast<std::ptrdiff_t>(cut),
              {event_record(t, ClockStepEvent{600.0, t - step_ns}),
               event_record(t, MarkEvent{"after the step"})});
  return recs;
}

TEST(StatsSnapshotNight, TheDaemonsDocumentOfASteppedNightReadAndWrittenIsTheSameText) {
  test::TempDir dir("nightsky-snapshot");
  const auto recs = stepped_night(dir);
  ASSERT_GT(recs.size(), 3000u);
  Pipeline p(PipelineConfig{}, Pipeline::Source::live);
  for (const auto& r : recs) p.on_record(r);
  p.end_stream();
  p.finish();
  DaemonStatsFacts facts;
  facts.reconnects = 2;
  facts.polls_sent = 1800;
  facts.session = "/var/lib/nightsky/sessions/2026-12-18T19-00-00Z";
  facts.capture_write_errors = 1;
  facts.device_open = true;
  const json doc = daemon_stats_document(p.back(), facts);
  ASSERT_TRUE(doc.contains("clock_segments"));
  ASSERT_TRUE(doc.contains("daemon"));
  const std::string text = json_text(doc, 2);

  const StatsSnapshot s = stats_from_json(json::parse(text));
  EXPECT_EQ(json_text(to_json(s), 2), text);

  EXPECT_EQ(s.source, "live");
  ASSERT_TRUE(s.clock_segments);
  EXPECT_EQ(s.clock_segments->steps, 1u);
  ASSERT_EQ(s.clock_segments->segments.size(), 2u);
  EXPECT_EQ(s.clock_segments->headline, 1u);  // the longer, second segment
  EXPECT_EQ(s.clock_segments->segments[1].step_before_s, 600.0);
  EXPECT_EQ(s.clock_segments->segments[1].samples.accepted, s.samples.accepted);
  EXPECT_GT(s.clock_segments->segments[0].samples.accepted, 200u);
  ASSERT_TRUE(s.daemon);
  EXPECT_EQ(s.daemon->reconnects, 2u);
  EXPECT_EQ(s.daemon->session, facts.session);
  EXPECT_EQ(s.daemon->capture_write_errors, 1u);
  EXPECT_EQ(s.daemon->device_open, true);
  ASSERT_TRUE(s.marks);
  ASSERT_EQ(s.marks->size(), 1u);
  EXPECT_EQ((*s.marks)[0].text, "after the step");
  EXPECT_EQ(s.samples.accepted, p.estimator().summary().accepted);
  ASSERT_TRUE(s.error_classes_arcsec && s.error_classes_arcsec->thermal);
  ASSERT_TRUE(s.error_arcsec.x.std);
  EXPECT_GT(*s.error_arcsec.x.std, 0.5);
}

TEST(StatsSnapshotNight, AFewRecordsDocumentOfNullsReadAndWrittenIsTheSameText) {
  test::TempDir dir("nightsky-snapshot");
  auto recs = stepped_night(dir);
  recs.resize(12);  // the PING and two COMBINATION requests: fewer than 2 accepted samples
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  for (const auto& r : recs) p.on_record(r);
  p.end_stream();
  p.finish();
  const json doc = p.stats_json();
  ASSERT_TRUE(doc["error_arcsec"]["x"]["std"].is_null());
  const std::string text = json_text(doc, 2);
  const StatsSnapshot s = stats_from_json(json::parse(text));
  EXPECT_LT(s.samples.accepted, 2u);
  EXPECT_FALSE(s.error_arcsec.x.std);
  EXPECT_FALSE(s.error_arcsec.cross_boresight.rms);
  EXPECT_FALSE(s.axis_angle_arcsec.z.max_abs);
  EXPECT_EQ(json_text(to_json(s), 2), text);
}

}  // namespace
}  // namespace nightsky
