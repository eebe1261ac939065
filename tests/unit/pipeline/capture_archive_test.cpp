// archive_capture: a finished capture becomes a verified `capture.zst`, and a kill at any step,
// a full disk or a capture that changes meanwhile never costs the night.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "nightsky/capture/capture_archive.hpp"
#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "support/json_compare.hpp"
#include "support/replay_json.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::replay_json;

const std::string kData = NIGHTSKY_TEST_DATA_DIR;
const std::string kNight = kData + "/night-faults.cap";

class CaptureArchive : public ::testing::Test {
 protected:
  void SetUp() override {
    plain_ = (fs::path(dir_.path) / "capture").string();
    fs::copy_file(kNight, plain_);
  }
  std::string zst() const { return plain_ + ".zst"; }
  std::string tmp() const { return plain_ + ".zst.tmp"; }

  test::TempDir dir_{"nightsky-archive-test"};
  std::string plain_;
};

TEST_F(CaptureArchive, RoundTripReplaysLikeThePlainCapture) {
  const json want = replay_json({plain_});
  auto r = archive_capture(plain_);
  ASSERT_TRUE(r) << r.error().to_string();
  EXPECT_EQ(r->archive_path, zst());
  EXPECT_FALSE(r->already_archived);
  EXPECT_EQ(r->plain_bytes, fs::file_size(kNight));
  EXPECT_EQ(r->compressed_bytes, fs::file_size(zst()));
  EXPECT_LT(r->compressed_bytes * 3, r->plain_bytes);  // hex text of noisy quaternions: ~3.8x
  EXPECT_FALSE(fs::exists(plain_));
  EXPECT_FALSE(fs::exists(tmp()));
  EXPECT_TRUE(verify_archive(zst(), kNight));
  EXPECT_EQ(replay_json({zst()}), want);
  EXPECT_EQ(nightsky::test::json_diff(
                replay_json({zst()}),
                json::parse(test::read_file(kData + "/night-faults.expected.json")), 1e-9, 1e-9),
            "");
  // Again: nothing to do.
  auto again = archive_capture(plain_);
  ASSERT_TRUE(again) << again.error().to_string();
  EXPECT_TRUE(again->already_archived);
  EXPECT_TRUE(verify_archive(zst(), kNight));
}

TEST_F(CaptureArchive, StaleTmpIsRemovedAndAnEarlierArchiveReplaced) {
  { std::ofstream(tmp()) << "half an archive"; }
  { std::ofstream(zst()) << "an archive of something else"; }
  auto r = archive_capture(plain_);
  ASSERT_TRUE(r) << r.error().to_string();
  EXPECT_FALSE(fs::exists(tmp()));
  EXPECT_FALSE(fs::exists(plain_));
  EXPECT_TRUE(verify_archive(zst(), kNight));
}

TEST_F(CaptureArchive, MissingCaptureIsAnErrorNamingIt) {
  fs::remove(plain_);
  auto r = archive_capture(plain_);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().errno_value, ENOENT);
  EXPECT_NE(r.error().to_string().find(plain_ + ": cannot open"), std::string::npos);
}

TEST_F(CaptureArchive, VerifyFindsADifference) {
  ASSERT_TRUE(archive_capture(plain_));
  std::string other = test::read_file(kNight);
  other[other.size() / 2] ^= 1;
  const std::string p = dir_.path + "/other";
  { std::ofstream(p, std::ios::binary) << other; }
  auto v = verify_archive(zst(), p);
  ASSERT_FALSE(v);
  EXPECT_NE(
      v.error().message.find("differs from " + p + " at byte " + std::to_string(other.size() / 2)),
      std::string::npos)
      << v.error().to_string();
  { std::ofstream(p, std::ios::binary) << test::read_file(kNight) << "1 tx c0c0\n"; }
  EXPECT_FALSE(verify_archive(zst(), p));
  { std::ofstream(p, std::ios::binary) << test::read_file(kNight).substr(0, 1000); }
  EXPECT_FALSE(verify_archive(zst(), p));
}

/// The state a crash may leave: the plain capture intact, or a verified archive, or both; the
/// next call then finishes the job.
void expect_valid_state_and_recovery(const std::string& plain, const std::string& what) {
  const bool has_plain = fs::exists(plain);
  const bool has_zst = fs::exists(plain + ".zst");
  ASSERT_TRUE(has_plain || has_zst) << what;
  if (has_plain) {
    EXPECT_EQ(test::read_file(plain), test::read_file(kNight)) << what;
  }
  if (has_zst) {
    auto v = verify_archive(plain + ".zst", kNight);
    EXPECT_TRUE(v) << what << ": " << (v ? "" : v.error().to_string());
  }
  auto r = archive_capture(plain);
  ASSERT_TRUE(r) << what << ": " << r.error().to_string();
  EXPECT_FALSE(fs::exists(plain)) << what;
  EXPECT_FALSE(fs::exists(plain + ".zst.tmp")) << what;
  EXPECT_TRUE(verify_archive(plain + ".zst", kNight)) << what;
}

TEST_F(CaptureArchive, KillAtAnyStepLeavesTheNightReadable) {
  struct Point {
    ArchiveStep step;
    int occurrence;  ///< the n-th time the step is reached
  };
  const std::vector<Point> points = {
      {ArchiveStep::started, 1},       {ArchiveStep::tmp_created, 1},
      {ArchiveStep::chunk_written, 1}, {ArchiveStep::chunk_written, 3},
      {ArchiveStep::compressed, 1},    {ArchiveStep::tmp_synced, 1},
      {ArchiveStep::verified, 1},      {ArchiveStep::renamed, 1},
      {ArchiveStep::dir_synced, 1},    {ArchiveStep::plain_removed, 1},
  };
  for (const Point& pt : points) {
    const std::string what = std::string(to_string(pt.step)) + " #" + std::to_string(pt.occurrence);
    fs::remove(plain_ + ".zst");
    fs::remove(plain_);
    fs::copy_file(kNight, plain_);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ArchiveOptions o;
      o.read_bytes = 64 << 10;  // several chunks for this small night
      int seen = 0;
      o.step_hook = [&](ArchiveStep s) {
        if (s == pt.step && ++seen == pt.occurrence) ::raise(SIGKILL);
      };
      (void)archive_capture(plain_, o);
      ::_exit(3);  // the point was never reached
    }
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << what << " " << status;
    expect_valid_state_and_recovery(plain_, what);
  }
}

TEST_F(CaptureArchive, DiskFullWhileCompressingKeepsTheCapture) {
  const auto before = fs::last_write_time(plain_);
  ArchiveOptions o;
  o.read_bytes = 64 << 10;
  std::size_t room = 20000;  // then the disk is full
  o.write_fn = [&](int fd, const void* buf, std::size_t n) -> ssize_t {
    if (room == 0) {
      errno = ENOSPC;
      return -1;
    }
    const std::size_t k = std::min(room, n);  // a short write first, as a filling disk does
    room -= k;
    return ::write(fd, buf, k);
  };
  auto r = archive_capture(plain_, o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().errno_value, ENOSPC);
  const std::string msg = r.error().to_string();
  EXPECT_NE(msg.find(plain_ + ": cannot write " + tmp()), std::string::npos) << msg;
  EXPECT_NE(msg.find("the capture is kept"), std::string::npos) << msg;
  EXPECT_NE(msg.find("No space left on device"), std::string::npos) << msg;
  EXPECT_EQ(test::read_file(plain_), test::read_file(kNight));
  EXPECT_EQ(fs::last_write_time(plain_), before);
  EXPECT_FALSE(fs::exists(tmp()));
  EXPECT_FALSE(fs::exists(zst()));
}

TEST_F(CaptureArchive, CaptureChangingMeanwhileFailsAndKeepsIt) {
  ArchiveOptions o;
  o.step_hook = [&](ArchiveStep s) {
    if (s == ArchiveStep::compressed) std::ofstream(plain_, std::ios::app) << "1 tx c0c0\n";
  };
  auto r = archive_capture(plain_, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().to_string().find("the capture is kept"), std::string::npos)
      << r.error().to_string();
  EXPECT_EQ(test::read_file(plain_), test::read_file(kNight) + "1 tx c0c0\n");
  EXPECT_FALSE(fs::exists(tmp()));
  EXPECT_FALSE(fs::exists(zst()));
}

/// A real full file system: a small tmpfs holding the capture, filled up. Needs root
/// (CAP_SYS_ADMIN for mount(2)); skipped otherwise.
TEST_F(CaptureArchive, RealFullDiskKeepsTheCapture) {
  const std::string mnt = dir_.path + "/fs";
  fs::create_directories(mnt);
  if (::mount("nightsky-archive-full", mnt.c_str(), "tmpfs", MS_NOSUID | MS_NODEV,
              "size=2m,mode=0755") != 0) {
    const int err = errno;
    if (err == EPERM) {
      GTEST_SKIP() << "mounting a tmpfs needs root (CAP_SYS_ADMIN): mount(2) failed with EPERM";
    }
    FAIL() << "mount tmpfs: " << std::strerror(err);
  }
  struct Unmount {
    std::string path;
    ~Unmount() { ::umount2(path.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::string plain = mnt + "/capture";
  fs::copy_file(kNight, plain);
  // Fill what is left, so that not even the archive's first block fits.
  {
    const int fd = ::open((mnt + "/filler").c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
    ASSERT_GE(fd, 0);
    const std::vector<char> block(64 * 1024, 'f');
    std::size_t chunk = block.size();
    for (;;) {
      const ssize_t n = ::write(fd, block.data(), chunk);
      if (n > 0) continue;
      if (n < 0 && errno == ENOSPC && chunk > 1) {
        chunk = 1;
        continue;
      }
      break;
    }
    ::close(fd);
  }
  auto r = archive_capture(plain);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().errno_value, ENOSPC) << r.error().to_string();
  EXPECT_NE(r.error().to_string().find(plain), std::string::npos);
  EXPECT_EQ(test::read_file(plain), test::read_file(kNight));
  EXPECT_FALSE(fs::exists(plain + ".zst.tmp"));
  EXPECT_FALSE(fs::exists(plain + ".zst"));
  // Room again (the filler gone): the same call succeeds.
  fs::remove(mnt + "/filler");
  auto ok = archive_capture(plain);
  ASSERT_TRUE(ok) << ok.error().to_string();
  EXPECT_TRUE(verify_archive(plain + ".zst", kNight));
  EXPECT_FALSE(fs::exists(plain));
}

}  // namespace
}  // namespace nightsky
