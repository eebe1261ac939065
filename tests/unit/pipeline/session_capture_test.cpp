// A session directory is read as its one capture: `capture`, else `capture.zst`; with both (an
// archive interrupted after its rename) the night is read once, not twice; `.tmp` never.
#include "nightsky/capture/session_capture.hpp"

#include <gtest/gtest.h>

#include <cerrno>
#include <filesystem>
#include <fstream>

#include "nightsky/capture/capture_archive.hpp"
#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

namespace fs = std::filesystem;
const std::string kNight = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";

struct Counts {
  std::uint64_t records = 0, accepted = 0;
};

Counts replay(const std::string& path) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  auto r = replay_captures({path}, p);
  EXPECT_TRUE(r) << (r ? "" : r.error().to_string());
  p.finish();
  return {r ? r->records : 0, p.estimator().accepted()};
}

TEST(SessionCapture, PlainOnlyArchiveOnlyAndBothAreEachOneNight) {
  test::TempDir dir("nightsky-session-capture");
  const std::string plain = dir.path + "/capture";
  fs::copy_file(kNight, plain);
  const Counts want = replay(kNight);
  ASSERT_GT(want.accepted, 100u);

  EXPECT_EQ(session_capture_file(dir.path).value(), plain);
  Counts got = replay(dir.path);
  EXPECT_EQ(got.records, want.records);
  EXPECT_EQ(got.accepted, want.accepted);

  // Both files: the state a crash between the archive's rename and the unlink leaves.
  ASSERT_TRUE(archive_capture(plain));
  fs::copy_file(kNight, plain);
  ASSERT_TRUE(fs::exists(plain + ".zst"));
  EXPECT_EQ(session_capture_file(dir.path).value(), plain);
  got = replay(dir.path);
  EXPECT_EQ(got.records, want.records);  // once, not twice
  EXPECT_EQ(got.accepted, want.accepted);

  // Archive only, with a stale .tmp beside it: the archive, never the .tmp.
  fs::remove(plain);
  std::ofstream(plain + ".zst.tmp") << "half written";
  EXPECT_EQ(session_capture_file(dir.path + "/").value(), plain + ".zst");
  got = replay(dir.path);
  EXPECT_EQ(got.records, want.records);
  EXPECT_EQ(got.accepted, want.accepted);
  auto reader = CaptureReader::open(dir.path);
  ASSERT_TRUE(reader);
  EXPECT_TRUE(reader->compressed());
  EXPECT_EQ(reader->path(), plain + ".zst");
}

TEST(SessionCapture, ADirectoryWithoutACaptureIsAnErrorNamingIt) {
  test::TempDir dir("nightsky-session-capture");
  std::ofstream(dir.path + "/capture.zst.tmp") << "x";
  auto f = session_capture_file(dir.path);
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().errno_value, ENOENT);
  EXPECT_EQ(f.error().path, dir.path);
  EXPECT_NE(f.error().message.find("no capture or capture.zst"), std::string::npos);
  auto r = CaptureReader::open(dir.path);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().errno_value, ENOENT);
  // A file is itself; "-" stays stdin.
  EXPECT_EQ(resolve_capture_path(kNight).value(), kNight);
  EXPECT_EQ(resolve_capture_path("-").value(), "-");
}

}  // namespace
}  // namespace nightsky
