// The nights of a state directory (session_catalog.hpp) and their `nightskyctl sessions` lines.
#include "nightsky/daemon/session_catalog.hpp"

#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "nightsky/control/sessions_text.hpp"
#include "support/stats_document.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

namespace fs = std::filesystem;

void write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

const std::string kStats =
    test::stats_document(35604, {{"crc", 72}, {"timeout", 28}}, "2026-12-18T19:00:00.001Z",
                         "2026-12-19T04:59:59.002Z", 35999.0, "pass")
        .dump();

TEST(SessionCatalog, ListsSessionDirsWithTheirFilesAndMarksCurrent) {
  test::TempDir state("nightsky-catalog");
  const std::string a = state.path + "/2026-12-18T18-00-00Z";
  const std::string b = state.path + "/2026-12-19T18-00-00Z";
  const std::string c = state.path + "/2026-12-20T18-00-00Z";
  fs::create_directory(a);
  fs::create_directory(b);
  fs::create_directory(c);
  fs::create_directory(state.path + "/not-a-session");  // nothing in it: not listed
  write(a + "/capture.zst", "zzzz");
  write(a + "/stats.json", kStats);
  write(b + "/capture", "# nightsky-capture 1\n");
  write(b + "/capture.zst", "zz");
  write(c + "/capture", "# nightsky-capture 1\n");
  write(state.path + "/.lock", "1\n");
  ASSERT_EQ(::symlink("2026-12-20T18-00-00Z", (state.path + "/current").c_str()), 0);

  const auto s = scan_sessions(state.path);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].id, "2026-12-18T18-00-00Z");
  EXPECT_TRUE(s[0].has_archive);
  EXPECT_FALSE(s[0].has_capture);
  EXPECT_EQ(s[0].capture_bytes, 4u);
  EXPECT_TRUE(s[1].has_capture && s[1].has_archive);
  EXPECT_EQ(s[1].capture_bytes, 21u);  // the plain one: the file a reader takes
  EXPECT_FALSE(s[1].current);
  EXPECT_TRUE(s[2].current);

  // Never the current session; the one with both files is finished again.
  const auto todo = sessions_to_archive(s);
  ASSERT_EQ(todo.size(), 1u);
  EXPECT_EQ(todo[0].id, "2026-12-19T18-00-00Z");

  const nlohmann::json live =
      test::stats_document(7, {{"clock", 3}}, nullptr, nullptr, nullptr, "inconclusive");
  const auto rows = sessions_document(s, live);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0]["accepted"], 35604);
  EXPECT_EQ(rows[0]["rejected"], 100);
  EXPECT_EQ(rows[0]["verdict"], "pass");
  EXPECT_EQ(rows[0]["span_s"], 35999.0);
  EXPECT_EQ(rows[0]["capture"], "capture.zst");
  EXPECT_EQ(rows[0]["archived"], true);
  EXPECT_TRUE(rows[1]["accepted"].is_null());
  EXPECT_EQ(rows[1]["stats_error"], "no stats.json");
  EXPECT_EQ(rows[1]["archived"], false);
  EXPECT_EQ(rows[2]["accepted"], 7);
  EXPECT_EQ(rows[2]["rejected"], 3);
  EXPECT_EQ(rows[2]["current"], true);

  const std::string text =
      ctl::format_sessions_text(nlohmann::json{{"class", "sessions"}, {"sessions", rows}});
  EXPECT_NE(text.find("session"), std::string::npos);
  EXPECT_NE(text.find("2026-12-18T18-00-00Z  2026-12-18T19:00:00.001Z  2026-12-19T04:59:59.002Z  "
                      "10.00   35604     100       pass"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("*  2026-12-20T18-00-00Z"), std::string::npos) << text;
  EXPECT_NE(text.find("[no stats.json]"), std::string::npos) << text;
}

TEST(SessionCatalog, AStatsFileThatIsNotAStatsDocumentIsNamed) {
  test::TempDir state("nightsky-catalog");
  const std::string a = state.path + "/2026-12-18T18-00-00Z";
  const std::string b = state.path + "/2026-12-19T18-00-00Z";
  fs::create_directory(a);
  fs::create_directory(b);
  nlohmann::json doc = nlohmann::json::parse(kStats);
  doc["samples"]["accepted"] = "many";
  write(a + "/stats.json", doc.dump());
  write(b + "/capture", "# nightsky-capture 1\n");
  const auto rows = sessions_document(scan_sessions(state.path), nlohmann::json::object());
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0]["stats_error"],
            "stats document: `samples.accepted`: expected a non-negative integer, found string");
  EXPECT_TRUE(rows[0]["accepted"].is_null());
  EXPECT_TRUE(rows[0]["first_utc"].is_null());
  // A live session before its first document ({}): no figures, and nothing wrong.
  const auto live = session_row(scan_sessions(state.path)[1], nlohmann::json::object());
  EXPECT_TRUE(live["accepted"].is_null());
  EXPECT_FALSE(live.contains("stats_error"));
}

TEST(SessionCatalog, AnUnreadableStatsFileIsNamedNotFatal) {
  test::TempDir state("nightsky-catalog");
  const std::string a = state.path + "/2026-12-18T18-00-00Z";
  fs::create_directory(a);
  write(a + "/stats.json", "{truncated");
  const auto rows = sessions_document(scan_sessions(state.path), nlohmann::json::object());
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0]["stats_error"], "stats.json is not a JSON object");
  EXPECT_EQ(rows[0]["capture"], "");
}

}  // namespace
}  // namespace nightsky
