// SessionsIndex: the `sessions` reply built from the index is the document the loop used to build
// by reading every stats.json (sessions_document), and a rescan rereads only the stats.json files
// that changed.
#include "nightsky/daemon/sessions_index.hpp"

#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/stats_document.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

namespace fs = std::filesystem;

std::string stats(int accepted) {
  return test::stats_document(static_cast<std::uint64_t>(accepted), {{"crc", 2}},
                              "2026-12-18T19:00:00.001Z", nullptr, nullptr, "pass")
      .dump();
}

TEST(SessionsIndex, ReplyEqualsTheDocumentReadOnTheSpotAndRereadsOnlyChanges) {
  test::TempDir state("nightsky-sessions-index");
  for (int i = 0; i < 50; ++i) {
    const std::string d =
        state.path + "/2026-11-" + (i < 9 ? "0" : "") + std::to_string(i + 1) + "T18-00-00Z";
    if (i >= 30) continue;
    fs::create_directory(d);
    std::ofstream(d + "/stats.json") << stats(100 + i);
    if (i % 2 == 0) std::ofstream(d + "/capture.zst") << "zz";
  }
  const std::string cur = state.path + "/2026-12-18T18-00-00Z";
  fs::create_directory(cur);
  std::ofstream(cur + "/capture") << "# nightsky-capture 1\n";
  fs::create_directory_symlink(fs::path(cur).filename(), state.path + "/current");

  auto idx = SessionsIndex::start(state.path, std::chrono::milliseconds(3600'000));
  ASSERT_TRUE(idx);
  auto& index = *idx.value();
  const nlohmann::json live = nlohmann::json::parse(stats(7));
  const auto expected = [&] {
    return nlohmann::json{{"class", "sessions"},
                          {"sessions", sessions_document(scan_sessions(state.path), live)}};
  };
  auto snap = index.snapshot();
  ASSERT_TRUE(snap);
  EXPECT_EQ(nlohmann::json::parse(SessionsIndex::reply_line(*snap, live)), expected());
  EXPECT_EQ(snap->entries.size(), 31u);
  EXPECT_EQ(index.counters().stats_reads, 30u);  // the current one's comes from `live`

  // Nothing changed: a rescan reads nothing.
  index.wait_fresh();
  EXPECT_EQ(index.counters().stats_reads, 30u);
  // One stats.json rewritten (as the daemon does: a new file renamed over it), one session
  // archived, one added: three reads, and the reply follows.
  const std::string first = state.path + "/2026-11-01T18-00-00Z";
  std::ofstream(first + "/stats.json.tmp") << stats(999);
  fs::rename(first + "/stats.json.tmp", first + "/stats.json");
  std::ofstream(state.path + "/2026-11-02T18-00-00Z/capture.zst") << "zzzz";
  fs::create_directory(state.path + "/2026-12-01T18-00-00Z");
  std::ofstream(state.path + "/2026-12-01T18-00-00Z/stats.json") << stats(5);
  index.wait_fresh();
  EXPECT_EQ(index.counters().stats_reads, 33u);
  snap = index.snapshot();
  const auto reply = nlohmann::json::parse(SessionsIndex::reply_line(*snap, live));
  EXPECT_EQ(reply, expected());
  EXPECT_EQ(reply["sessions"][0]["accepted"], 999);
  EXPECT_EQ(reply["sessions"].back()["current"], true);
  EXPECT_EQ(reply["sessions"].back()["accepted"], 7);
}

}  // namespace
}  // namespace nightsky
