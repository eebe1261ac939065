// ArchiveScheduler: finished sessions' captures wait for the background writer to be idle (or
// five seconds at the most) before the archiver gets them, the session being recorded is never
// queued, and every outcome is counted.
#include "nightsky/daemon/archive_scheduler.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/temp_files.hpp"

namespace nightsky {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = ArchiveScheduler::Clock;

const std::string kNight = std::string(NIGHTSKY_TEST_DATA_DIR) + "/scalar-last.cap";

class ArchiveSchedulerTest : public ::testing::Test {
 protected:
  /// A finished session directory holding a copy of a committed capture.
  std::string session(const std::string& id) {
    const std::string dir = state_.path + "/" + id;
    fs::create_directory(dir);
    fs::copy_file(kNight, dir + "/capture");
    return dir;
  }
  static std::unique_ptr<ArchiveScheduler> scheduler() {
    auto archiver = SessionArchiver::start();
    EXPECT_TRUE(archiver);
    return std::make_unique<ArchiveScheduler>(std::move(archiver.value()), 5s);
  }

  test::TempDir state_{"nightsky-archive-scheduler"};
  Clock::time_point t0_ = Clock::now();
};

TEST_F(ArchiveSchedulerTest, WaitsForTheWriterToBeIdleOrFiveSecondsAtTheMost) {
  auto s = scheduler();
  const std::string a = session("2026-12-18T18-00-00Z");
  const std::string b = session("2026-12-19T18-00-00Z");
  s->queue(a, t0_);
  s->queue(b, t0_ + 2s);
  EXPECT_EQ(s->pending(), 2u);

  // The writer is busy: nothing goes before its five seconds.
  auto c = s->collect(false, t0_ + 4999ms);
  s->drain();
  EXPECT_EQ(c.archived + c.failed, 0u);
  EXPECT_TRUE(fs::exists(a + "/capture"));
  EXPECT_EQ(s->pending(), 2u);

  // Five seconds after it was queued, the first goes though the writer is still busy.
  s->collect(false, t0_ + 5s);
  s->drain();
  c = s->collect(false, t0_ + 5s);
  EXPECT_EQ(c.archived, 1u);
  EXPECT_EQ(c.failed, 0u);
  EXPECT_TRUE(fs::exists(a + "/capture.zst"));
  EXPECT_FALSE(fs::exists(a + "/capture"));
  EXPECT_TRUE(fs::exists(b + "/capture"));
  EXPECT_EQ(s->pending(), 1u);

  // The writer idle: the second goes at once.
  s->collect(true, t0_ + 5s);
  s->drain();
  c = s->collect(true, t0_ + 5s);
  EXPECT_EQ(c.archived, 1u);
  EXPECT_TRUE(fs::exists(b + "/capture.zst"));
  EXPECT_EQ(s->pending(), 0u);
}

TEST_F(ArchiveSchedulerTest, AFailedArchiveIsCountedAndTheNextStillRuns) {
  auto s = scheduler();
  const std::string gone = state_.path + "/2026-12-17T18-00-00Z";  // no capture in it
  fs::create_directory(gone);
  const std::string b = session("2026-12-18T18-00-00Z");
  s->queue(gone, t0_);
  s->queue(b, t0_);
  s->collect(true, t0_);
  s->drain();
  const auto c = s->collect(true, t0_);
  EXPECT_EQ(c.failed, 1u);
  EXPECT_EQ(c.archived, 1u);
  EXPECT_TRUE(fs::exists(b + "/capture.zst"));
}

TEST_F(ArchiveSchedulerTest, StartUpQueuesTheFinishedSessionsButTheOneBeingRecorded) {
  const std::string done = session("2026-12-16T18-00-00Z");
  const std::string finished = session("2026-12-17T18-00-00Z");
  const std::string recording = session("2026-12-18T18-00-00Z");
  // An archived one, and one whose interrupted archive left only its temporary file.
  fs::rename(done + "/capture", done + "/capture.zst");
  const std::string stray = state_.path + "/2026-12-15T18-00-00Z";
  fs::create_directory(stray);
  std::ofstream(stray + "/capture.zst") << "z";
  std::ofstream(stray + "/capture.zst.tmp") << "partial";

  auto s = scheduler();
  s->queue_finished(state_.path, "2026-12-18T18-00-00Z", t0_);
  EXPECT_EQ(s->pending(), 1u);
  EXPECT_FALSE(fs::exists(stray + "/capture.zst.tmp"));
  EXPECT_TRUE(fs::exists(stray + "/capture.zst"));
  s->collect(true, t0_);
  s->drain();
  const auto c = s->collect(true, t0_);
  EXPECT_EQ(c.archived, 1u);
  EXPECT_TRUE(fs::exists(finished + "/capture.zst"));
  EXPECT_TRUE(fs::exists(recording + "/capture"));
  EXPECT_FALSE(fs::exists(recording + "/capture.zst"));
}

}  // namespace
}  // namespace nightsky
