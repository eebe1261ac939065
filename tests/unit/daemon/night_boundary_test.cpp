// NightBoundary over a real record stream (the committed faulty night, with a day cut into it):
// every record comes out once, in order; the cut falls just before the request whose usable
// sample ends the gap, so that sample is the new night's first and the old night holds none
// after the gap; records wait only while a new night would start.
#include "nightsky/daemon/night_boundary.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/sample_screen.hpp"
#include "support/capture_records.hpp"

namespace nightsky {
namespace {

using test::read_capture_records;

const std::string kNight = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";

bool same(const CaptureRecord& a, const CaptureRecord& b) {
  return a.t_ns == b.t_ns && a.dir == b.dir && a.bytes == b.bytes && a.text == b.text;
}

/// The usable samples' time tags a stream gives (the screen is the Pipeline's front half).
std::vector<std::int64_t> usable_tags(const std::vector<CaptureRecord>& recs) {
  SampleScreen screen(PipelineConfig{});
  std::vector<std::int64_t> out;
  for (const auto& r : recs) {
    screen.on_record(r);
    for (const auto& c : screen.closed())
      if (c.usable) out.push_back(c.t.ns);
  }
  return out;
}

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
  SessionConfig sc;
  sc.new_night_after_gap_s = 3600.0;
  NightBoundary nb(PipelineConfig{}, sc);
  std::vector<std::vector<CaptureRecord>> nights(1);
  int cuts = 0;
  double gap_s = 0.0;
  std::size_t most_held = 0;
  std::size_t fed = 0;
  for (const auto& r : recs_) {
    auto out = nb.feed(r);
    ++fed;
    if (out.new_night) {
      ++cuts;
      gap_s = out.gap_s;
      nights.emplace_back();
    }
    for (auto& o : out.records) nights.back().push_back(std::move(o));
    std::size_t written = 0;
    for (const auto& n : nights) written += n.size();
    most_held = std::max(most_held, fed - written);
  }
  for (auto& o : nb.release()) nights.back().push_back(std::move(o));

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
    SessionConfig sc;
    sc.new_night_after_gap_s = g;
    NightBoundary nb(PipelineConfig{}, sc);
    std::size_t out_n = 0;
    for (const auto& r : recs_) {
      auto out = nb.feed(r);
      EXPECT_FALSE(out.new_night) << g;
      out_n += out.records.size();
      EXPECT_FALSE(nb.holding()) << g;  // nothing ever waits when no night can start
    }
    EXPECT_EQ(out_n, recs_.size());
  }
}

TEST_F(NightBoundaryTest, RequestPendingFollowsTheHeldRecordsToo) {
  SessionConfig sc;
  sc.new_night_after_gap_s = 3600.0;
  NightBoundary nb(PipelineConfig{}, sc);
  Pipeline reference(PipelineConfig{}, Pipeline::Source::replay);
  for (const auto& r : recs_) {
    (void)nb.feed(r);
    reference.on_record(r);
    ASSERT_EQ(nb.request_pending(), reference.request_pending());
  }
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
  SessionConfig sc;
  sc.new_night_after_gap_s = gap_s;
  NightBoundary nb(PipelineConfig{}, sc);
  int cuts = 0;
  std::size_t out_n = 0;
  for (const auto& r : recs) {
    auto out = nb.feed(r);
    cuts += out.new_night ? 1 : 0;
    out_n += out.records.size();
  }
  out_n += nb.release().size();
  EXPECT_EQ(out_n, recs.size());
  return cuts;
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
