// The state directory (session.hpp): session names, DIR/<name>/ + DIR/current, resuming,
// name collisions, the state-directory lock and atomic file replacement.
#include "nightsky/daemon/session.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "support/temp_files.hpp"

namespace nightsky {
namespace {

using test::read_file;
using test::TempDir;

namespace fs = std::filesystem;

/// 2026-12-13T12:34:56Z.
constexpr std::int64_t kT_s = 1'797'165'296;
constexpr UtcNs kT{kT_s * kNsPerSecond};

std::set<std::string> entries(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

TEST(SessionName, IsTheUtcStartWithoutColons) {
  EXPECT_EQ(session_name(kT), "2026-12-13T12-34-56Z");
  // Sub-second parts are cut, not rounded.
  EXPECT_EQ(session_name(UtcNs{kT.ns + 999'999'999}), "2026-12-13T12-34-56Z");
  EXPECT_EQ(session_name(UtcNs{0}), "1970-01-01T00-00-00Z");
  EXPECT_EQ(session_name(UtcNs{951'868'799 * kNsPerSecond}), "2000-02-29T23-59-59Z");
}

TEST(OpenSession, CreatesTheSessionDirectoryAndTheCurrentSymlink) {
  TempDir tmp("nightsky-session");
  auto s = open_session(tmp.path, false, kT);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_FALSE(s->resumed);
  EXPECT_EQ(s->path, tmp.path + "/2026-12-13T12-34-56Z");
  EXPECT_TRUE(fs::is_directory(s->path));
  EXPECT_EQ(s->capture_path(), s->path + "/capture");
  EXPECT_EQ(s->stats_path(), s->path + "/stats.json");
  const fs::path current = tmp.path + "/current";
  ASSERT_TRUE(fs::is_symlink(current));
  // Relative, so the state directory can be moved or mounted elsewhere.
  EXPECT_EQ(fs::read_symlink(current).string(), "2026-12-13T12-34-56Z");
  EXPECT_EQ(fs::canonical(current), fs::canonical(s->path));
  // Nothing else: no left-over temporary symlink.
  EXPECT_EQ(entries(tmp.path), (std::set<std::string>{"2026-12-13T12-34-56Z", "current"}));
}

TEST(OpenSession, ResumesCurrentUnlessANewSessionIsAsked) {
  TempDir tmp("nightsky-session");
  auto first = open_session(tmp.path, false, kT);
  ASSERT_TRUE(first) << first.error().message;
  const UtcNs later{kT.ns + 3600 * kNsPerSecond};

  auto again = open_session(tmp.path, false, later);
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_TRUE(again->resumed);
  EXPECT_EQ(again->path, fs::canonical(first->path).string());
  EXPECT_EQ(entries(tmp.path).size(), 2u);  // no new directory

  auto fresh = open_session(tmp.path, true, later);
  ASSERT_TRUE(fresh) << fresh.error().message;
  EXPECT_FALSE(fresh->resumed);
  EXPECT_EQ(fresh->path, tmp.path + "/2026-12-13T13-34-56Z");
  EXPECT_EQ(fs::read_symlink(tmp.path + "/current").string(), "2026-12-13T13-34-56Z");
  EXPECT_TRUE(fs::is_directory(first->path));  // the old session is kept
}

TEST(OpenSession, ATakenNameGetsASuffix) {
  TempDir tmp("nightsky-session");
  ASSERT_TRUE(open_session(tmp.path, true, kT));
  auto second = open_session(tmp.path, true, kT);
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_FALSE(second->resumed);
  EXPECT_EQ(second->path, tmp.path + "/2026-12-13T12-34-56Z-2");
  EXPECT_EQ(fs::read_symlink(tmp.path + "/current").string(), "2026-12-13T12-34-56Z-2");
  auto third = open_session(tmp.path, true, kT);
  ASSERT_TRUE(third) << third.error().message;
  EXPECT_EQ(third->path, tmp.path + "/2026-12-13T12-34-56Z-3");
  EXPECT_EQ(entries(tmp.path),
            (std::set<std::string>{"2026-12-13T12-34-56Z", "2026-12-13T12-34-56Z-2",
                                   "2026-12-13T12-34-56Z-3", "current"}));
}

TEST(OpenSession, ADanglingCurrentStartsANewSession) {
  TempDir tmp("nightsky-session");
  auto first = open_session(tmp.path, false, kT);
  ASSERT_TRUE(first);
  fs::remove_all(first->path);
  auto s = open_session(tmp.path, false, kT);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_FALSE(s->resumed);
  EXPECT_EQ(s->path, tmp.path + "/2026-12-13T12-34-56Z");
  EXPECT_TRUE(fs::is_directory(tmp.path + "/current"));
}

TEST(LockStateDir, CreatesTheDirectoryAndRecordsThePid) {
  TempDir tmp("nightsky-session");
  const std::string dir = tmp.path + "/a/b/state";
  auto lock = lock_state_dir(dir);
  ASSERT_TRUE(lock) << lock.error().message;
  EXPECT_TRUE(lock->valid());
  EXPECT_TRUE(fs::is_directory(dir));
  EXPECT_EQ(read_file(dir + "/.lock"), std::to_string(::getpid()) + "\n");
}

TEST(LockStateDir, ASecondLockFailsWithEbusyAndNamesTheHolder) {
  TempDir tmp("nightsky-session");
  auto first = lock_state_dir(tmp.path);
  ASSERT_TRUE(first) << first.error().message;
  // flock belongs to the open file description: a second open in this process conflicts like
  // another daemon would.
  auto second = lock_state_dir(tmp.path);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().errno_value, EBUSY);
  const std::string& msg = second.error().message;
  EXPECT_NE(msg.find("in use by another nightskyd"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(pid " + std::to_string(::getpid()) + ")"), std::string::npos) << msg;
  EXPECT_NE(msg.find(tmp.path + "/.lock"), std::string::npos) << msg;
  // The failed attempt must not have overwritten the holder's pid.
  EXPECT_EQ(read_file(tmp.path + "/.lock"), std::to_string(::getpid()) + "\n");
  // Released, it can be taken again.
  first->reset();
  auto third = lock_state_dir(tmp.path);
  EXPECT_TRUE(third) << third.error().message;
}

TEST(LockStateDir, AHolderWithoutPidIsStillReportedBusy) {
  TempDir tmp("nightsky-session");
  // A holder that wrote nothing into the lock file (an older or foreign locker).
  const std::string lock_path = tmp.path + "/.lock";
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  auto second = lock_state_dir(tmp.path);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().errno_value, EBUSY);
  EXPECT_EQ(second.error().message.find("(pid"), std::string::npos) << second.error().message;
  ::close(fd);
}

TEST(WriteFileAtomic, ReplacesTheContentAndLeavesNoTemporary) {
  TempDir tmp("nightsky-session");
  const std::string path = tmp.path + "/stats.json";
  ASSERT_TRUE(write_file_atomic(path, "{\"first\": 1, \"padding\": \"xxxxxxxxxxxx\"}\n"));
  EXPECT_EQ(read_file(path), "{\"first\": 1, \"padding\": \"xxxxxxxxxxxx\"}\n");
  // Keep the old file reachable: an atomic replacement is a new inode renamed over the name,
  // so the old one is untouched (a reader holding it never sees a half-written document).
  const std::string old_link = tmp.path + "/old";
  ASSERT_EQ(::link(path.c_str(), old_link.c_str()), 0);
  ASSERT_TRUE(write_file_atomic(path, "{\"second\": 2}\n"));  // shorter: no stale tail
  EXPECT_EQ(read_file(path), "{\"second\": 2}\n");
  EXPECT_EQ(read_file(old_link), "{\"first\": 1, \"padding\": \"xxxxxxxxxxxx\"}\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_EQ(entries(tmp.path), (std::set<std::string>{"old", "stats.json"}));
  ASSERT_TRUE(write_file_atomic(path, ""));
  EXPECT_EQ(fs::file_size(path), 0u);
}

TEST(WriteFileAtomic, ALeftOverTemporaryIsOverwrittenNotAppendedTo) {
  // A crash or a full disk can leave path.tmp behind, longer than the next document.
  TempDir tmp("nightsky-session");
  const std::string path = tmp.path + "/stats.json";
  {
    std::ofstream f(path + ".tmp");
    f << std::string(10000, 'x');
  }
  ASSERT_TRUE(write_file_atomic(path, "{}\n"));
  EXPECT_EQ(read_file(path), "{}\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(WriteFileAtomic, FailsWithTheOsErrorInAMissingDirectory) {
  TempDir tmp("nightsky-session");
  const std::string path = tmp.path + "/missing/stats.json";
  auto w = write_file_atomic(path, "x");
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().errno_value, ENOENT);
  EXPECT_NE(w.error().message.find(path + ".tmp"), std::string::npos) << w.error().message;
}

}  // namespace
}  // namespace nightsky
