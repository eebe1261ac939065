// PipelineBack fed a PipelineFront's events (what nightskyd's stats builder does with the loop's
// front) gives the Pipeline's stats document and samples, to the bit, at every point of a
// generated night with faults, marks, a link reset and a clock step.
#include "nightsky/pipeline/pipeline_back.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/pipeline_front.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "support/capture_records.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

using test::event_record;

/// A generated night (outliers, invalid solutions, CRC errors, timeouts, NACKs, junk) with a
/// mark, a link reset and a clock step inserted.
std::vector<CaptureRecord> generated_night() {
  test::TempDir dir;
  sim::GeneratorConfig g;
  g.duration_s = 1800.0;
  g.rate_hz = 4.0;
  g.faults.outlier = 0.02;
  g.faults.invalid = 0.01;
  g.faults.crc = 0.01;
  g.faults.timeout = 0.01;
  g.faults.nack = 0.01;
  g.faults.junk = 0.01;
  const std::string path = (dir / "night.cap").string();
  sim::generate_capture(g, path);
  auto records = test::read_capture_records(path);
  const std::size_t n = records.size();
  const auto at = [&](std::size_t i) { return records[i].t_ns; };
  records.insert(records.begin() + static_cast<std::ptrdiff_t>(3 * n / 4),
                 event_record(at(3 * n / 4), ClockStepEvent{0.75, at(3 * n / 4)}));
  records.insert(records.begin() + static_cast<std::ptrdiff_t>(n / 2),
                 event_record(at(n / 2), LinkEvent{LinkEvent::State::closed, {}, {}, "test"}));
  records.insert(records.begin() + static_cast<std::ptrdiff_t>(n / 4),
                 event_record(at(n / 4), MarkEvent{"cloud"}));
  return records;
}

struct HookedSample {
  std::int64_t t_ns = 0;
  int rejected = -1;
  bool operator==(const HookedSample&) const = default;
};

TEST(PipelineBack, FedTheFrontsEventsItGivesThePipelinesDocumentAndSamples) {
  const auto records = generated_night();
  ASSERT_GT(records.size(), 20000u);
  PipelineConfig cfg;
  Pipeline whole(cfg, Pipeline::Source::replay);
  PipelineBack back(cfg, PipelineBack::Source::replay);
  PipelineFront front(cfg, back);
  std::vector<HookedSample> from_whole, from_back;
  const auto keep = [](std::vector<HookedSample>& v) {
    return [&v](const SampleEvent& ev) {
      v.push_back({ev.t.ns, ev.rejected ? static_cast<int>(*ev.rejected) : -1});
    };
  };
  whole.set_sample_hook(keep(from_whole));
  back.set_sample_hook(keep(from_back));

  const std::size_t step = records.size() / 7;
  std::size_t compared = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    whole.on_record(records[i]);
    front.on_record(records[i]);
    back.set_link(front.link());
    if (i % step == step / 2) {
      EXPECT_EQ(back.stats_json(), whole.stats_json()) << "after record " << i;
      ++compared;
    }
  }
  whole.end_stream();
  front.end_stream();
  back.set_link(front.link());
  whole.finish();
  back.finish();
  EXPECT_EQ(compared, 7u);

  const auto doc = back.stats_json();
  EXPECT_EQ(doc, whole.stats_json());
  // The night is what the test says it is: samples of every kind, the mark, the reset, the step.
  EXPECT_GT(doc["samples"]["accepted"].get<std::uint64_t>(), 5000u);
  EXPECT_GT(doc["samples"]["rejected"]["outlier"].get<std::uint64_t>(), 50u);
  EXPECT_GT(doc["samples"]["rejected"]["timeout"].get<std::uint64_t>(), 20u);
  EXPECT_GT(doc["link"]["crc_errors"].get<std::uint64_t>(), 20u);
  EXPECT_EQ(doc["clock_segments"]["steps"], 1);
  EXPECT_EQ(back.mark_log().total(), 1u);
  EXPECT_EQ(back.link_resets(), 2u);  // the inserted one and the end of the stream
  EXPECT_EQ(back.ident(), "ST-16RT2 nightsky-sim 1.0");
  ASSERT_EQ(from_back.size(), from_whole.size());
  EXPECT_EQ(from_back, from_whole);
  EXPECT_GT(from_back.size(), 7000u);
}

}  // namespace
}  // namespace nightsky
