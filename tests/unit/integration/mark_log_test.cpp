// Operator marks are bounded in count and text, in memory and in the stats document, also when
// they come back from a capture (a resumed session replays its capture through the pipeline).
#include <gtest/gtest.h>

#include <string>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/control/stats_text.hpp"
#include "nightsky/pipeline/mark_log.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/stats_json.hpp"

using namespace nightsky;

namespace {

constexpr std::int64_t kT0 = 1'797'000'000'000'000'000;

CaptureRecord mark_record(std::int64_t t_ns, const std::string& text) {
  CaptureRecord r;
  r.t_ns = t_ns;
  r.dir = CaptureRecord::Dir::ev;
  r.type = "ev";
  r.text = format_event(MarkEvent{text});
  return r;
}

}  // namespace

TEST(MarkText, ShortValidTextIsKeptAsItIs) {
  bool cut = true;
  EXPECT_EQ(bounded_mark_text("dew heater on \xC2\xB0"
                              "C",
                              &cut),
            "dew heater on \xC2\xB0"
            "C");
  EXPECT_FALSE(cut);
}

TEST(MarkText, ControlCharactersAndInvalidBytesAreReplaced) {
  EXPECT_EQ(bounded_mark_text("a\tb\x01"
                              "c\x7F"),
            "a b c ");
  // Latin-1 e-acute, a lone continuation byte, an overlong '/', a surrogate: each U+FFFD.
  EXPECT_EQ(bounded_mark_text("caf\xE9"), "caf\xEF\xBF\xBD");
  EXPECT_EQ(bounded_mark_text("\x80"), "\xEF\xBF\xBD");
  EXPECT_EQ(bounded_mark_text("\xC0\xAF"), "\xEF\xBF\xBD\xEF\xBF\xBD");
  EXPECT_EQ(bounded_mark_text("\xED\xA0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD");
}

TEST(MarkText, LongTextIsCutAtACharacterBoundaryWithinTheLimit) {
  bool cut = false;
  const std::string exact(kMaxMarkTextBytes, 'a');
  EXPECT_EQ(bounded_mark_text(exact, &cut), exact);
  EXPECT_FALSE(cut);
  const std::string t = bounded_mark_text(std::string(1000, 'a'), &cut);
  EXPECT_TRUE(cut);
  EXPECT_EQ(t.size(), kMaxMarkTextBytes);
  EXPECT_EQ(t.substr(t.size() - 3), "...");
  // Two-byte characters: the cut never splits one (198 = 99 of them, then "...": 201 > 200).
  std::string wide;
  for (int i = 0; i < 300; ++i) wide += "\xC3\xA9";
  const std::string w = bounded_mark_text(wide, &cut);
  EXPECT_TRUE(cut);
  EXPECT_LE(w.size(), kMaxMarkTextBytes);
  EXPECT_EQ(w.size(), 196u + 3u);
  EXPECT_EQ(bounded_mark_text(w), w);  // valid UTF-8, unchanged a second time
  // Invalid bytes growing to U+FFFD count against the limit too.
  const std::string bad = bounded_mark_text(std::string(150, '\xFF'), &cut);
  EXPECT_TRUE(cut);
  EXPECT_LE(bad.size(), kMaxMarkTextBytes);
}

TEST(MarkLog, KeepsTheNewestAndCountsTheDropped) {
  MarkLog log;
  for (std::int64_t i = 0; i < 2500; ++i) log.add(UtcNs{kT0 + i}, "m" + std::to_string(i));
  EXPECT_EQ(log.total(), 2500u);
  EXPECT_EQ(log.kept().size(), kMaxMarks);
  EXPECT_EQ(log.dropped(), 1500u);
  EXPECT_EQ(log.kept().front().text, "m1500");
  EXPECT_EQ(log.kept().back().text, "m2499");
  ASSERT_TRUE(log.dropped_first());
  EXPECT_EQ(log.dropped_first()->ns, kT0);
  EXPECT_EQ(log.dropped_last()->ns, kT0 + 1499);
  EXPECT_EQ(log.truncated(), 0u);
}

TEST(MarkLog, TwentyThousandMarksFromACaptureKeepTheStatsDocumentBounded) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  // The worst text for the document: 1000 bytes of '"' (each escaped as \" in JSON).
  const std::string text(1000, '"');
  for (std::int64_t i = 0; i < 20'000; ++i) p.on_record(mark_record(kT0 + i * 3'000'000, text));
  EXPECT_EQ(p.marks().size(), kMaxMarks);
  const auto doc = p.stats_json();
  EXPECT_EQ(doc["marks"].size(), kMaxMarks);
  EXPECT_EQ(doc["marks_total"], 20'000);
  EXPECT_EQ(doc["marks_dropped"], 19'000);
  EXPECT_EQ(p.mark_log().truncated(), 20'000u);
  ASSERT_TRUE(doc["marks_dropped_utc"].is_array());
  EXPECT_EQ(doc["marks_dropped_utc"][0], format_utc_iso(UtcNs{kT0}));
  EXPECT_EQ(doc["marks"][0]["t_ns"], kT0 + 19'000LL * 3'000'000);
  const std::size_t bytes = doc.dump().size();
  // Every mark at its largest: 200 bytes of text escaped to 400, plus its time fields; the
  // whole document under half of the control socket's default 1 MiB client queue.
  EXPECT_LT(bytes, 512u * 1024u) << bytes;
  EXPECT_GT(bytes, kMaxMarks * 2 * (kMaxMarkTextBytes - 3));
}

TEST(MarkLog, StatsTextShowsTheTotalAndTheLastMarks) {
  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  for (std::int64_t i = 0; i < 1003; ++i)
    p.on_record(mark_record(kT0 + i * 1'000'000'000, "mark " + std::to_string(i)));
  const std::string text = format_stats_text(p.stats_json());
  EXPECT_NE(text.find("marks      1003 (3 oldest not kept); the last 5:"), std::string::npos)
      << text;
  EXPECT_NE(text.find(format_utc_iso(UtcNs{kT0 + 1002LL * 1'000'000'000}) + "  mark 1002"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("  mark 998\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("  mark 997\n"), std::string::npos) << text;
}
