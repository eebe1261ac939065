// StatsBuilder: the stats document built on its worker thread by a back fed the front's events
// (nightskyd: the loop's front, the worker's back) equals the one a Pipeline builds from the same
// records, request by request, in order; the back's counts come in the same order.
#include "nightsky/daemon/stats_builder.hpp"

#include <poll.h>

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nightsky/core/json_text.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/stats_json.hpp"
#include "support/capture_records.hpp"

namespace nightsky {
namespace {

using test::read_capture_records;

const std::string kCapture = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";

DaemonStatsFacts facts_at(std::uint64_t i) {
  DaemonStatsFacts f;
  f.polls_sent = i;
  f.slots_missed = i / 100;
  f.session = "/var/lib/nightsky/2026-12-18T19-00-00Z";
  f.device_open = (i % 2) == 0;
  return f;
}

std::unique_ptr<StatsBuilder> start_builder() {
  auto b = StatsBuilder::start();
  EXPECT_TRUE(b) << (b ? "" : b.error().message);
  return b ? std::move(b.value()) : nullptr;
}

std::unique_ptr<PipelineBack> new_back(const PipelineConfig& cfg = {}) {
  return std::make_unique<PipelineBack>(cfg, PipelineBack::Source::live);
}

TEST(StatsBuilder, EveryDocumentEqualsTheSynchronousBuildOfTheSameStateInRequestOrder) {
  const auto records = read_capture_records(kCapture);
  ASSERT_GT(records.size(), 1000u);
  const PipelineConfig cfg;
  Pipeline sync(cfg, Pipeline::Source::live);
  auto builder = start_builder();
  ASSERT_TRUE(builder);
  builder->reset(new_back(cfg));
  PipelineFront front(cfg, builder->events());  // the loop's: the only decode

  std::vector<nlohmann::json> expected;
  std::vector<std::shared_ptr<const StatsDocument>> got;
  std::vector<std::size_t> order;
  const auto ask = [&](std::uint64_t i, bool file_text) {
    const std::size_t n = expected.size();
    expected.push_back(daemon_stats_document(sync.back(), facts_at(i)));
    builder->request(facts_at(i), front.link(), file_text,
                     [&, n](const std::shared_ptr<const StatsDocument>& doc) {
                       order.push_back(n);
                       got.push_back(doc);
                     });
  };
  const std::size_t step = records.size() / 17;
  for (std::size_t i = 0; i < records.size(); ++i) {
    sync.on_record(records[i]);
    front.on_record(records[i]);
    if (i % step == 0) {
      ask(i, i % (2 * step) == 0);
      ask(i, true);  // the same state again: the same document
    }
    if (i % (3 * step) == 0) builder->collect();  // some collected while records still come
  }
  sync.end_stream();
  front.end_stream();
  sync.finish();
  builder->finish();
  ask(records.size(), true);
  builder->drain();
  builder->collect();

  ASSERT_EQ(got.size(), expected.size());
  EXPECT_EQ(builder->outstanding(), 0u);
  EXPECT_GT(expected.back()["samples"]["accepted"].get<std::uint64_t>(), 1000u);
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(order[k], k);
    ASSERT_TRUE(got[k]);
    EXPECT_EQ(got[k]->json, expected[k]) << "request " << k;
    auto line = expected[k];
    line["class"] = "stats";
    EXPECT_EQ(*got[k]->stats_line, json_text(line)) << "request " << k;
  }
  // The stats.json text where it was asked for (the second request of each pair, the last).
  EXPECT_EQ(got.back()->file_text, json_text(expected.back(), 2) + "\n");
  EXPECT_EQ(got[1]->file_text, json_text(expected[1], 2) + "\n");
  // Each pair is one build: the second reuses the first's document.
  const auto c = builder->counters();
  EXPECT_EQ(c.requests, expected.size());
  EXPECT_EQ(c.builds, (expected.size() - 1) / 2 + 1);
  EXPECT_EQ(got[2]->stats_line, got[3]->stats_line);
}

TEST(StatsBuilder, OtherFactsOrANewSessionMakeANewDocument) {
  const auto records = read_capture_records(kCapture);
  const PipelineConfig cfg;
  auto builder = start_builder();
  ASSERT_TRUE(builder);
  builder->reset(new_back(cfg));
  PipelineFront front(cfg, builder->events());
  for (const auto& r : records) front.on_record(r);
  std::vector<nlohmann::json> got;
  const auto keep = [&](const std::shared_ptr<const StatsDocument>& d) { got.push_back(d->json); };
  builder->request(facts_at(1), front.link(), false, keep);
  builder->request(facts_at(2), front.link(), false, keep);
  builder->reset(new_back(cfg));  // an empty session
  builder->request(facts_at(2), nsp::LinkCounters{}, false, keep);
  builder->drain();
  builder->collect();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(builder->counters().builds, 3u);
  EXPECT_EQ(got[0]["daemon"]["polls_sent"], 1);
  EXPECT_EQ(got[1]["daemon"]["polls_sent"], 2);
  EXPECT_EQ(got[0]["samples"], got[1]["samples"]);
  EXPECT_GT(got[1]["samples"]["accepted"].get<std::uint64_t>(), 1000u);
  EXPECT_EQ(got[2]["samples"]["accepted"], 0);
}

TEST(StatsBuilder, ARequestBeforeAnySessionGetsNoDocument) {
  auto builder = start_builder();
  ASSERT_TRUE(builder);
  int calls = 0;
  builder->request(facts_at(0), {}, true, [&](const std::shared_ptr<const StatsDocument>& d) {
    ++calls;
    EXPECT_EQ(d, nullptr);
  });
  builder->drain();
  builder->collect();
  EXPECT_EQ(calls, 1);
}

TEST(StatsBuilder, StoppingWithABuildInFlightAbandonsItsReply) {
  const auto records = read_capture_records(kCapture);
  const PipelineConfig cfg;
  int calls = 0;
  {
    auto builder = start_builder();
    ASSERT_TRUE(builder);
    builder->reset(new_back(cfg));
    PipelineFront front(cfg, builder->events());
    for (const auto& r : records) front.on_record(r);
    for (int i = 0; i < 4; ++i) {
      builder->request(facts_at(static_cast<std::uint64_t>(i)), front.link(), true,
                       [&](const std::shared_ptr<const StatsDocument>&) { ++calls; });
    }
    // Destroyed while its worker is feeding or building: it stops after the command in hand.
  }
  EXPECT_EQ(calls, 0);  // never collected: no Done runs after the builder is gone
}

TEST(StatsBuilder, TheNotifyDescriptorIsReadableWhenADocumentIsReady) {
  auto builder = start_builder();
  ASSERT_TRUE(builder);
  builder->reset(new_back());
  bool done = false;
  builder->request(facts_at(0), {}, false,
                   [&](const std::shared_ptr<const StatsDocument>& d) { done = d != nullptr; });
  pollfd p{builder->notify_fd(), POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 60'000), 1);  // a failure bound, not a timing: it is ready at once
  builder->collect();
  EXPECT_TRUE(done);
  p.revents = 0;
  EXPECT_EQ(::poll(&p, 1, 0), 0);  // collected: no longer readable
}

TEST(StatsBuilder, TheBacksCountsAreOfTheEventsHandedBeforeTheQueryInRequestOrder) {
  const auto records = read_capture_records(kCapture);
  const PipelineConfig cfg;
  Pipeline sync(cfg, Pipeline::Source::live);
  auto builder = start_builder();
  ASSERT_TRUE(builder);
  builder->reset(new_back(cfg));
  PipelineFront front(cfg, builder->events());
  struct Expected {
    std::uint64_t accepted, current;
    std::optional<UtcNs> last_t;
    std::string verdict;
  };
  std::vector<Expected> expected;
  std::vector<BackCounts> got;
  std::vector<int> kinds;  // 0: a count, 1: a document (interleaved: one order for both)
  const std::size_t step = records.size() / 5;
  for (std::size_t i = 0; i < records.size(); ++i) {
    sync.on_record(records[i]);
    front.on_record(records[i]);
    if (i % step != step - 1) continue;
    const auto s = sync.summary(Estimator::Scope::without_windows);
    expected.push_back({sync.estimator().accepted(), sync.current_estimator().accepted(),
                        sync.current_estimator().summary(Estimator::Scope::without_windows).last_t,
                        std::string(to_string(night_verdict(s, sync.back()).result))});
    builder->query(true, [&](const BackCounts& c) {
      kinds.push_back(0);
      got.push_back(c);
    });
    builder->request(facts_at(i), front.link(), false,
                     [&](const std::shared_ptr<const StatsDocument>&) { kinds.push_back(1); });
  }
  const BackCounts now = builder->query_now(false);  // drains: every answer above is collected
  ASSERT_EQ(got.size(), expected.size());
  ASSERT_EQ(kinds.size(), 2 * expected.size());
  for (std::size_t k = 0; k < kinds.size(); ++k) EXPECT_EQ(kinds[k], static_cast<int>(k % 2));
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_TRUE(got[k].has_back);
    EXPECT_EQ(got[k].accepted, expected[k].accepted) << k;
    EXPECT_EQ(got[k].current_segment_accepted, expected[k].current) << k;
    EXPECT_EQ(got[k].current_last_t, expected[k].last_t) << k;
    EXPECT_EQ(got[k].verdict, expected[k].verdict) << k;
    ASSERT_TRUE(got[k].summary);
    EXPECT_EQ(got[k].summary->accepted, expected[k].accepted) << k;
  }
  EXPECT_LT(got.front().accepted, got.back().accepted);
  EXPECT_EQ(now.accepted, sync.estimator().accepted());
  EXPECT_FALSE(now.summary);  // not asked for
  EXPECT_EQ(builder->outstanding(), 0u);
}

}  // namespace
}  // namespace nightsky
