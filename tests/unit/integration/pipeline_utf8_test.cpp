// Tier 2: a tracker whose PING identification is not UTF-8 (the simulator's ident set to raw
// bytes, with valid CRCs): the replayed stats document carries U+FFFD and even nlohmann's
// strict dump() (which threw type_error.316) accepts it.
#include <gtest/gtest.h>

#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "support/temp_files.hpp"

using namespace nightsky;

TEST(PipelineUtf8, NonUtf8PingReplyBecomesReplacementCharacters) {
  test::TempDir dir;
  sim::GeneratorConfig g;
  g.duration_s = 20.0;
  g.ident = "ST-16RT2 \xFF\xFE";
  const std::string cap = dir.path + "/ident.cap";
  (void)sim::generate_capture(g, cap);

  Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
  auto r = replay_captures({cap}, p);
  ASSERT_TRUE(r) << r.error().to_string();
  p.finish();
  EXPECT_EQ(p.ident(), "ST-16RT2 \xEF\xBF\xBD\xEF\xBF\xBD");
  const auto stats = p.stats_json();
  std::string text;
  ASSERT_NO_THROW(text = stats.dump());
  EXPECT_EQ(nlohmann::json::parse(text)["tracker"]["ident"], "ST-16RT2 \xEF\xBF\xBD\xEF\xBF\xBD");
  EXPECT_EQ(stats["samples"]["accepted"], 40u);
}
