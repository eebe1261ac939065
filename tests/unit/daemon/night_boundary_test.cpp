// NightBoundary over a real record stream (the committed faulty night, with a day cut into it),
// driven as nightskyd drives it (Rig): each record fed to the boundary, the records it releases
// fed to the session's Pipeline, whose front the boundary watches; a new night gets a new
// Pipeline. Every record comes out once, in order; the cut falls just before the request whose
// usable sample ends the gap, so that sample is the new night's first and the old night holds
// none after the gap; records wait only while a new night would start; and the look-ahead that
// reads the held records leaves each session's pipeline exactly as its records replay.
#include "nightsky/daemon/night_boundary.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "support/capture_records.hpp"

namespace nightsky {
namespace {

using test::read_capture_records;

const std::string kNight = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";

bool same(const CaptureRecord& a, const CaptureRecord& b) {
  return a.t_ns == b.t_ns && a.dir == b.dir && a.bytes == b.bytes && a.text == b.text;
}

/// The usable samples' time tags a stream gives: those its Pipeline's front passes on.
struct UsableTags final : FrontObserver {
  std::vector<std::int64_t> tags;
  std::vector<double> steps_s;
  void on_screened(UtcNs t, const std::optional<Rejection>& rejected) override {
    if (!rejected) tags.push_back(t.ns);
  }
  void on_clock_step(double step_s) override { steps_s.push_back(step_s); }
};

std::vector<std::int64_t> usable_tags(const std::vector<CaptureRecord>& recs) {
  UsableTags u;
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  p.set_front_observer(&u);
  for (const auto& r : recs) p.on_record(r);
  return u.tags;
}

/// What nightskyd does around its boundary (Daemon::emit / begin_new_night / write_record).
struct Rig {
  explicit Rig(double night_gap_s) : nb(PipelineConfig{}, session(night_gap_s)) { begin(); }
  static SessionConfig session(double night_gap_s) {
    SessionConfig sc;
    sc.new_night_after_gap_s = night_gap_s;
    return sc;
  }
  void begin() {
    pipes.push_back(std::make_unique<Pipeline>(PipelineConfig{}, Pipeline::Source::replay));
    nb.attach(*pipes.back());
    nights.emplace_back();
  }
  void feed(const CaptureRecord& r) {
    auto out = nb.feed(r);
    ++fed;
    if (out.new_night) {
      ++cuts;
      gap_s = out.gap_s;
      begin();
    }
    for (auto& o : out.records) write(std::move(o));
    most_held = std::max(most_held, fed - written);
  }
  void write(CaptureRecord r) {
    pipes.back()->on_record(r);
    nights.back().push_back(std::move(r));
    ++written;
  }
  void finish() {
    for (auto& o : nb.release()) write(std::move(o));
  }
  NightBoundary nb;
  std::vector<std::unique_ptr<Pipeline>> pipes;
  std::vector<std::vector<CaptureRecord>> nights;
  int cuts = 0;
  double gap_s = 0.0;
  std::size_t fed = 0, written = 0, most_held = 0;
};

class NightBoundaryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    recs_ = read_capture_records(kNight);
    ASSERT_GT(recs_.size(), 1000u);
    // A "day" of kDay_s after the middle of the night: every later record moves by it.
    cut_ = recs_.size() / 2;
    while (recs_[cut_].dir != CaptureRecord::Dir::tx) ++cut_;
    day_start_ns_ = recs_[cut_].t_ns;
    for (std::size_t i = cut_; i < recs_.size(); ++i) recs_[i].t_ns += kDay_s * kNsPerSecond;
  }
  static constexpr std::int64_t kDay_s = 5000;
  std::vector<CaptureRecord> recs_;
  std::size_t cut_ = 0;
  std::int64_t day_start_ns_ = 0;
};

TEST_F(NightBoundaryTest, CutsOnceBeforeTheFirstUsableSampleAfterTheGap) {
  Rig rig(3600.0);
  for (const auto& r : recs_) rig.feed(r);
  rig.finish();
  const int cuts = rig.cuts;
  const double gap_s = rig.gap_s;
  const std::size_t most_held = rig.most_held;
  const auto& nights = rig.nights;

  ASSERT_EQ(cuts, 1);
  ASSERT_EQ(nights.size(), 2u);
  // Nothing lost, nothing twice, order kept.
  std::vector<CaptureRecord> joined = nights[0];
  joined.insert(joined.end(), nights[1].begin(), nights[1].end());
  ASSERT_EQ(joined.size(), recs_.size());
  for (std::size_t i = 0; i < recs_.size(); ++i) ASSERT_TRUE(same(joined[i], recs_[i])) << i;

  const auto first = usable_tags(nights[0]);
  const auto second = usable_tags(nights[1]);
  ASSERT_FALSE(first.empty());
  ASSERT_FALSE(second.empty());
  const std::int64_t day_end_ns = day_start_ns_ + kDay_s * kNsPerSecond;
  // The old night ends before the day; the new one begins after it with a usable sample, which
  // comes from the first request of the new night's capture.
  EXPECT_LT(first.back(), day_start_ns_);
  EXPECT_GE(second.front(), day_end_ns);
  EXPECT_EQ(nights[1].front().dir, CaptureRecord::Dir::tx);
  EXPECT_EQ(nights[1].front().t_ns, second.front());  // latency 0: the tag is the tx time
  EXPECT_EQ(usable_tags(recs_).size(), first.size() + second.size());
  EXPECT_NEAR(gap_s, static_cast<double>(second.front() - first.back()) / 1e9, 1e-6);
  EXPECT_GE(gap_s, 3600.0);
  // Held: the records of one request at most (a tx and its few rx reads), never a night.
  EXPECT_GT(most_held, 0u);
  EXPECT_LT(most_held, 20u);
}

TEST_F(NightBoundaryTest, AGapBelowTheThresholdOrZeroNeverCuts) {
  for (double g : {0.0, 5001.0 + 3600.0}) {
    Rig rig(g);
    for (const auto& r : recs_) {
      rig.feed(r);
      EXPECT_FALSE(rig.nb.holding()) << g;  // nothing ever waits when no night can start
    }
    EXPECT_EQ(rig.cuts, 0) << g;
    EXPECT_EQ(rig.written, recs_.size()) << g;
  }
}

TEST_F(NightBoundaryTest, RequestPendingFollowsTheHeldRecordsToo) {
  Rig rig(3600.0);
  Pipeline reference(PipelineConfig{}, Pipeline::Source::replay);
  std::size_t held_and_pending = 0;
  for (const auto& r : recs_) {
    rig.feed(r);
    reference.on_record(r);
    ASSERT_EQ(rig.nb.request_pending(), reference.request_pending());
    if (rig.nb.holding() && rig.nb.request_pending()) ++held_and_pending;
  }
  EXPECT_GT(held_and_pending, 0u);  // the look-ahead, not the session's pipeline, answered
}

// The look-ahead reads the held records with a copy of the session's front: the session's
// pipeline sees each record once, when it is written, so each night's pipeline is exactly its
// records replayed alone (documents equal), and the two nights' link counters add up to the
// whole stream's.
TEST_F(NightBoundaryTest, EachSessionsPipelineIsItsRecordsReplayed) {
  Rig rig(3600.0);
  for (const auto& r : recs_) {
    const std::uint64_t requests = rig.pipes.back()->link().requests;
    const bool was_holding = rig.nb.holding();
    rig.feed(r);
    // While held, nothing reaches the session's pipeline.
    if (was_holding && rig.nb.holding() && r.dir != CaptureRecord::Dir::tx) {
      EXPECT_EQ(rig.pipes.back()->link().requests, requests);
    }
  }
  rig.finish();
  ASSERT_EQ(rig.pipes.size(), 2u);
  Pipeline whole(PipelineConfig{}, Pipeline::Source::replay);
  for (const auto& r : recs_) whole.on_record(r);
  std::uint64_t requests = 0, solutions = 0, timeouts = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    Pipeline alone(PipelineConfig{}, Pipeline::Source::replay);
    for (const auto& r : rig.nights[i]) alone.on_record(r);
    EXPECT_EQ(rig.pipes[i]->stats_json().dump(), alone.stats_json().dump()) << i;
    EXPECT_GT(rig.pipes[i]->estimator().accepted(), 100u) << i;
    requests += rig.pipes[i]->link().requests;
    solutions += rig.pipes[i]->link().solutions;
    timeouts += rig.pipes[i]->link().timeouts;
  }
  EXPECT_EQ(requests, whole.link().requests);
  EXPECT_EQ(solutions, whole.link().solutions);
  EXPECT_EQ(timeouts, whole.link().timeouts);
}

// Issue 21: a clock step is never a new night. The same records without a day, the wall clock
// stepped +1 h (or -10 min, then a later +1 h) in the middle: with the gap rule at 1800 s, the
// step alone cut a false new night; with the step's clock_step event in the stream (as nightskyd
// writes it) the gap is measured across it in one time base and no night is cut.
CaptureRecord step_event(std::int64_t t_ns, double step_s) {
  CaptureRecord r;
  r.t_ns = t_ns;
  r.dir = CaptureRecord::Dir::ev;
  r.type = "ev";
  r.text = format_event(ClockStepEvent{step_s, t_ns - static_cast<std::int64_t>(step_s * 1e9)});
  return r;
}

int cuts_of(const std::vector<CaptureRecord>& recs, double gap_s) {
  Rig rig(gap_s);
  for (const auto& r : recs) rig.feed(r);
  rig.finish();
  EXPECT_EQ(rig.written, recs.size());
  return rig.cuts;
}

TEST(NightBoundaryClockStep, AStepIsNeverANewNight) {
  const auto recs = read_capture_records(kNight);
  ASSERT_GT(recs.size(), 1000u);
  std::size_t cut = recs.size() / 2;
  while (recs[cut].dir != CaptureRecord::Dir::tx) ++cut;
  const std::int64_t hour = 3600 * kNsPerSecond;
  std::vector<CaptureRecord> stepped = recs, with_event;
  for (std::size_t i = cut; i < stepped.size(); ++i) stepped[i].t_ns += hour;
  with_event.assign(stepped.begin(), stepped.begin() + static_cast<std::ptrdiff_t>(cut));
  with_event.push_back(step_event(stepped[cut].t_ns, 3600.0));
  with_event.insert(with_event.end(), stepped.begin() + static_cast<std::ptrdiff_t>(cut),
                    stepped.end());
  EXPECT_EQ(cuts_of(stepped, 1800.0), 1);     // the finding: a false new night
  EXPECT_EQ(cuts_of(with_event, 1800.0), 0);  // the step recorded: none

  // Between a request and its reply (the reply's read saw the step), and a step back.
  std::size_t tx = recs.size() / 3;
  while (recs[tx].dir != CaptureRecord::Dir::tx) ++tx;
  std::vector<CaptureRecord> two(recs.begin(), recs.begin() + static_cast<std::ptrdiff_t>(tx + 1));
  two.push_back(step_event(recs[tx + 1].t_ns + hour, 3600.0));
  const std::int64_t back = -600 * kNsPerSecond;
  for (std::size_t i = tx + 1; i < recs.size(); ++i) {
    two.push_back(recs[i]);
    two.back().t_ns += hour + (i >= cut ? back : 0);
    if (i + 1 == cut) two.push_back(step_event(recs[cut].t_ns + hour + back, -600.0));
  }
  EXPECT_EQ(cuts_of(two, 1800.0), 0);
}

}  // namespace
}  // namespace nightsky
