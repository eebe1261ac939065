// The journal log format (journal_log.hpp): $JOURNAL_STREAM matched against a descriptor's
// device and inode, the level -> "<N>" mapping, and the two line formats as written.
#include "nightsky/daemon/journal_log.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include "support/temp_files.hpp"

namespace nightsky {
namespace {

TEST(JournalStream, MatchesOnlyTheExactDeviceAndInode) {
  EXPECT_TRUE(journal_stream_names("8:306630", 8, 306630));
  EXPECT_FALSE(journal_stream_names("8:306630", 8, 306631));
  EXPECT_FALSE(journal_stream_names("9:306630", 8, 306630));
  EXPECT_FALSE(journal_stream_names(nullptr, 8, 306630));
  EXPECT_FALSE(journal_stream_names("", 0, 0));
  EXPECT_FALSE(journal_stream_names("8", 8, 0));
  EXPECT_FALSE(journal_stream_names("8:", 8, 0));
  EXPECT_FALSE(journal_stream_names(":306630", 0, 306630));
  EXPECT_FALSE(journal_stream_names("8:306630x", 8, 306630));
  EXPECT_FALSE(journal_stream_names("-8:306630", 8, 306630));
  EXPECT_FALSE(journal_stream_names("8:306630:1", 8, 306630));
}

TEST(JournalStream, StderrIsTheJournalOnlyWhenTheVariableNamesIt) {
  // The test's own stderr, whatever it is: the variable naming its dev:ino says "journal",
  // anything else does not (a child that inherited the variable with another stderr).
  struct stat st {};
  ASSERT_EQ(::fstat(STDERR_FILENO, &st), 0);
  const char* saved = std::getenv("JOURNAL_STREAM");
  const std::string keep = saved != nullptr ? saved : "";
  const std::string mine = std::to_string(static_cast<unsigned long long>(st.st_dev)) + ":" +
                           std::to_string(static_cast<unsigned long long>(st.st_ino));
  ::setenv("JOURNAL_STREAM", mine.c_str(), 1);
  EXPECT_TRUE(stderr_is_journal());
  const std::string other = std::to_string(static_cast<unsigned long long>(st.st_dev)) + ":" +
                            std::to_string(static_cast<unsigned long long>(st.st_ino) + 1);
  ::setenv("JOURNAL_STREAM", other.c_str(), 1);
  EXPECT_FALSE(stderr_is_journal());
  ::unsetenv("JOURNAL_STREAM");
  EXPECT_FALSE(stderr_is_journal());
  if (saved != nullptr) ::setenv("JOURNAL_STREAM", keep.c_str(), 1);
}

TEST(JournalLog, LevelsMapToSdDaemonPriorities) {
  EXPECT_EQ(journal_priority(spdlog::level::critical), 2);
  EXPECT_EQ(journal_priority(spdlog::level::err), 3);
  EXPECT_EQ(journal_priority(spdlog::level::warn), 4);
  EXPECT_EQ(journal_priority(spdlog::level::info), 6);
  EXPECT_EQ(journal_priority(spdlog::level::debug), 7);
  EXPECT_EQ(journal_priority(spdlog::level::trace), 7);
}

std::string format_lines(bool journal) {
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  spdlog::logger log("nightskyd-test", sink);
  log.set_formatter(make_log_formatter(journal));
  log.set_level(spdlog::level::debug);
  log.error("e {}", 1);
  log.warn("clock: unsynchronised");
  log.info("i");
  log.debug("d");
  return out.str();
}

TEST(JournalLog, JournalLinesCarryThePriorityAndNoTimestamp) {
  EXPECT_EQ(format_lines(true), "<3>e 1\n<4>clock: unsynchronised\n<6>i\n<7>d\n");
}

TEST(JournalLog, PlainLinesCarryATimestampNameAndLevel) {
  const std::string s = format_lines(false);
  // "[2026-12-15 06:30:52.123] [nightskyd-test] [warning] clock: unsynchronised"
  std::istringstream in(s);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 4u) << s;
  EXPECT_EQ(lines[1].size(),
            std::string("[2026-12-15 06:30:52.123] ").size() +
                std::string("[nightskyd-test] [warning] clock: unsynchronised").size())
      << lines[1];
  EXPECT_EQ(lines[1][0], '[');
  EXPECT_EQ(lines[1][5], '-');
  EXPECT_EQ(lines[1][20], '.');
  EXPECT_NE(lines[1].find("] [nightskyd-test] [warning] clock: unsynchronised"), std::string::npos)
      << lines[1];
  EXPECT_EQ(lines[0].find('<'), std::string::npos) << lines[0];
}

}  // namespace
}  // namespace nightsky
