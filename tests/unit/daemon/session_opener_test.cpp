// Which session nightskyd records into and its capture opened (session_opener.hpp), in a
// temporary state directory: new, resumed, archived (a new one), header-less (written again),
// a capture that cannot be opened (73, a new session abandoned), a clock that names no session.
#include "nightsky/daemon/session_opener.hpp"

#include <time.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "support/temp_files.hpp"

namespace nightsky {
namespace {

namespace fs = std::filesystem;

/// 2026-12-13T12:34:56Z, and an hour later, as clock_gettime gives them; the same in ns.
constexpr timespec kOpenerT{1'797'165'296, 0};
constexpr timespec kOpenerLater{kOpenerT.tv_sec + 3600, 250'000'000};
constexpr std::int64_t kOpenerT_ns = kOpenerT.tv_sec * kNsPerSecond;
constexpr std::int64_t kOpenerLater_ns = kOpenerLater.tv_sec * kNsPerSecond + 250'000'000;

const std::string kOpenerHeader =
    "# nightsky-capture 1\n# device: /dev/ttyST16\n# baud: 115200\n# writer: nightskyd 9.8.7\n";

SessionOpener opener_in(const test::TempDir& dir) {
  return SessionOpener(dir.path, {"/dev/ttyST16", 115200, "9.8.7"});
}

std::set<std::string> opener_entries(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

void opener_write(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// A session begun at kOpenerT with one record after its header; its directory.
std::string opener_recorded_session(const SessionOpener& opener) {
  auto c = opener.choose(false, kOpenerT);
  EXPECT_TRUE(c) << c.error().message;
  auto w = opener.open_capture(c->dir);
  EXPECT_TRUE(w) << w.error().message;
  w->append_event(kOpenerT_ns, "mark first");
  w->close();
  return c->dir.path;
}

TEST(SessionOpener, AFreshStateDirGivesANewSessionWithItsHeaderOnDisk) {
  test::TempDir tmp("nightsky-opener");
  const SessionOpener opener = opener_in(tmp);
  auto c = opener.choose(false, kOpenerT);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_FALSE(c->dir.resumed);
  EXPECT_FALSE(c->resume_capture);
  EXPECT_EQ(c->dir.path, tmp.path + "/2026-12-13T12-34-56Z");
  EXPECT_EQ(fs::read_symlink(tmp / "current").string(), "2026-12-13T12-34-56Z");
  auto w = opener.open_capture(c->dir);
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_FALSE(w->resumed());
  // Durable: on the disk when open_capture returns, before any record.
  EXPECT_EQ(test::read_file(c->dir.capture_path()), kOpenerHeader);
}

TEST(SessionOpener, ACurrentSessionWithACaptureIsResumedAndItsCaptureReadFirst) {
  test::TempDir tmp("nightsky-opener");
  const SessionOpener opener = opener_in(tmp);
  const std::string first = opener_recorded_session(opener);
  const std::string before = test::read_file(first + "/capture");
  ASSERT_EQ(before, kOpenerHeader + std::to_string(kOpenerT_ns) + " ev mark first\n");

  auto c = opener.choose(false, kOpenerLater);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_TRUE(c->dir.resumed);
  EXPECT_EQ(c->dir.path, first);
  ASSERT_TRUE(c->resume_capture);
  EXPECT_EQ(*c->resume_capture, first + "/capture");
  // Choosing reads nothing and writes nothing: the resume read sees the capture as it was.
  EXPECT_EQ(test::read_file(first + "/capture"), before);
  auto w = opener.open_capture(c->dir);
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_TRUE(w->resumed());
  w->append_event(kOpenerLater_ns, "mark second");
  w->close();
  // Appended to, with no second header.
  EXPECT_EQ(test::read_file(first + "/capture"),
            before + std::to_string(kOpenerLater_ns) + " ev mark second\n");

  // --new-session: another session, however resumable the current one is.
  auto fresh = opener.choose(true, kOpenerLater);
  ASSERT_TRUE(fresh) << fresh.error().message;
  EXPECT_FALSE(fresh->dir.resumed);
  EXPECT_FALSE(fresh->resume_capture);
  EXPECT_EQ(fresh->dir.path, tmp.path + "/2026-12-13T13-34-56Z");
}

TEST(SessionOpener, AnArchivedSessionGivesANewOneAndIsLeftUntouched) {
  test::TempDir tmp("nightsky-opener");
  const SessionOpener opener = opener_in(tmp);
  const std::string old = opener_recorded_session(opener);
  // What the archiver leaves: capture.zst, no plain capture.
  fs::rename(old + "/capture", old + "/capture.zst");
  const std::string archived = test::read_file(old + "/capture.zst");

  auto c = opener.choose(false, kOpenerLater);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_FALSE(c->dir.resumed);
  EXPECT_FALSE(c->resume_capture);
  EXPECT_EQ(c->dir.path, tmp.path + "/2026-12-13T13-34-56Z");
  EXPECT_EQ(fs::read_symlink(tmp / "current").string(), "2026-12-13T13-34-56Z");
  ASSERT_TRUE(opener.open_capture(c->dir));
  EXPECT_EQ(opener_entries(old), (std::set<std::string>{"capture.zst"}));
  EXPECT_EQ(test::read_file(old + "/capture.zst"), archived);
  EXPECT_EQ(test::read_file(c->dir.capture_path()), kOpenerHeader);
}

TEST(SessionOpener, AHeaderlessCaptureIsWrittenAgainInTheSameDirectory) {
  for (const std::string& torn : {std::string{}, std::string("# nightsky-cap")}) {
    SCOPED_TRACE("capture of " + std::to_string(torn.size()) + " bytes");
    test::TempDir tmp("nightsky-opener");
    const SessionOpener opener = opener_in(tmp);
    const std::string dir = opener_recorded_session(opener);
    opener_write(dir + "/capture", torn);

    auto c = opener.choose(false, kOpenerLater);
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_FALSE(c->dir.resumed);  // nothing was recorded: a session begun, not resumed
    EXPECT_FALSE(c->resume_capture);
    EXPECT_EQ(c->dir.path, dir);
    auto w = opener.open_capture(c->dir);
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(test::read_file(dir + "/capture"), kOpenerHeader);
  }
}

TEST(SessionOpener, ACurrentSessionWithoutACaptureIsResumedWithNothingToRead) {
  test::TempDir tmp("nightsky-opener");
  const SessionOpener opener = opener_in(tmp);
  const std::string dir = opener_recorded_session(opener);
  fs::remove(dir + "/capture");
  auto c = opener.choose(false, kOpenerLater);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_TRUE(c->dir.resumed);
  EXPECT_FALSE(c->resume_capture);
  EXPECT_EQ(c->dir.path, dir);
}

TEST(SessionOpener, ANewSessionWhoseCaptureCannotBeOpenedIs73AndLeavesNoSession) {
  test::TempDir tmp("nightsky-opener");
  const SessionOpener opener = opener_in(tmp);
  auto c = opener.choose(false, kOpenerT);
  ASSERT_TRUE(c) << c.error().message;
  // Never appended through a link (root opens anything, but not that).
  fs::create_symlink(tmp / "elsewhere", c->dir.capture_path());
  auto w = opener.open_capture(c->dir);
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().code, kExitCantCreate);
  EXPECT_EQ(w.error().message, "cannot open capture: " + c->dir.capture_path() +
                                   ": is a symbolic link: refused, not opened for appending: " +
                                   "Too many levels of symbolic links (no session was begun)");
  // Abandoned: neither its directory nor DIR/current is left to resume; nothing was created
  // through the link.
  EXPECT_TRUE(opener_entries(tmp.path).empty());
}

TEST(SessionOpener, AResumedSessionWhoseCaptureCannotBeOpenedIs73AndIsKept) {
  test::TempDir tmp("nightsky-opener");
  const SessionOpener opener = opener_in(tmp);
  const std::string dir = opener_recorded_session(opener);
  fs::remove(dir + "/capture");
  fs::create_directory(dir + "/capture");
  auto c = opener.choose(false, kOpenerLater);
  ASSERT_TRUE(c) << c.error().message;
  ASSERT_TRUE(c->dir.resumed);
  auto w = opener.open_capture(c->dir);
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().code, kExitCantCreate);
  EXPECT_EQ(w.error().message.rfind("cannot open capture: " + dir + "/capture: ", 0), 0u)
      << w.error().message;
  EXPECT_EQ(w.error().message.find("no session was begun"), std::string::npos) << w.error().message;
  EXPECT_TRUE(fs::is_directory(dir + "/capture"));
  EXPECT_EQ(fs::read_symlink(tmp / "current").string(), fs::path(dir).filename().string());
}

TEST(SessionOpener, AClockOutsideTheSupportedDatesIs75AndCreatesNothing) {
  test::TempDir tmp("nightsky-opener");
  const SessionOpener opener = opener_in(tmp);
  // 2263 (whose nanoseconds would overflow), 1678 (a wrapped 2263), a moment before 1970.
  for (const auto& [clock, s] : {std::pair{timespec{9'246'182'400, 0}, "9246182400"},
                                 std::pair{timespec{-9'200'561'674, 0}, "-9200561674"},
                                 std::pair{timespec{-2, 500'000'000}, "-2"}}) {
    auto c = opener.choose(false, clock);
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, kExitTempFail);
    EXPECT_EQ(c.error().message.rfind(
                  std::string("the system clock reads ") + s + " s since 1970: year ", 0),
              0u)
        << c.error().message;
    EXPECT_TRUE(c.error().message.ends_with("; no session is begun until the clock is set"))
        << c.error().message;
  }
  EXPECT_TRUE(opener_entries(tmp.path).empty());
}

}  // namespace
}  // namespace nightsky
