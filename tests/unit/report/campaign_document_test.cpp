// The campaign document's readers (the page, nightsky-replay's text) read each analysed night's
// stats as a typed StatsSnapshot (campaign_night_stats): a night whose stats document lacks or
// renames a key is refused with the night and the key named, never printed as "-" or "n/a".
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/campaign/campaign_json.hpp"
#include "nightsky/report/campaign_html.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {
namespace {

using nlohmann::json;

/// Two analysed nights with the committed capture's stats document (the second a day later).
json two_nights() {
  std::ifstream in(std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.expected.json");
  std::stringstream text;
  text << in.rdbuf();
  std::vector<CampaignNight> nights(2);
  for (std::size_t i = 0; i < 2; ++i) {
    nights[i].input.session = i == 0 ? "night-a" : "night-b";
    nights[i].input.captures = {nights[i].input.session + ".cap"};
    nights[i].ok = true;
    nights[i].stats = stats_from_json(json::parse(text.str()));
  }
  nights[1].stats.first_utc = "2026-12-19T19:00:00.000Z";
  return make_campaign_json(nights);
}

template <class F>
StatsDocumentError refusal(F&& f) {
  try {
    f();
  } catch (const StatsDocumentError& e) {
    return e;
  }
  ADD_FAILURE() << "not refused";
  return StatsDocumentError("", "");
}

TEST(CampaignDocument, EachNightsStatsReadTypedGiveThePageAndTheTextTheirFigures) {
  const json doc = two_nights();
  const StatsSnapshot s = campaign_night_stats(doc["nights"][1], 1);
  ASSERT_TRUE(s.error_arcsec.x.std);
  EXPECT_EQ(s.first_utc, "2026-12-19T19:00:00.000Z");
  char stds[64];
  std::snprintf(stds, sizeof stds, "%.3f / %.3f / %.3f", *s.error_arcsec.x.std,
                *s.error_arcsec.y.std, *s.error_arcsec.z.std);
  const std::string text = format_campaign_text(doc);
  EXPECT_NE(text.find(stds), std::string::npos) << text;
  EXPECT_NE(text.find("2026-12-19T19:00:00.000Z"), std::string::npos) << text;
  const std::string html = render_campaign_html(doc);
  EXPECT_NE(html.find(std::to_string(s.samples.accepted) + " samples accepted, " +
                      std::to_string(s.samples.rejected.total()) + " rejected"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"l\">2026-12-19</td>"), std::string::npos);
}

TEST(CampaignDocument, ANightWhoseStatsLackOrRenameAKeyIsRefusedNamingTheNightAndTheKey) {
  {
    json doc = two_nights();  // a renamed key: error_arcsec -> errors_arcsec
    json& st = doc["nights"][1]["stats"];
    st["errors_arcsec"] = st["error_arcsec"];
    st.erase("error_arcsec");
    const auto page = refusal([&] { render_campaign_html(doc); });
    EXPECT_EQ(page.key(), "nights[1].stats.error_arcsec");
    EXPECT_STREQ(page.what(),
                 "campaign document: night night-b: stats document: `error_arcsec` is missing");
    const auto text = refusal([&] { format_campaign_text(doc); });
    EXPECT_EQ(text.key(), page.key());
    EXPECT_STREQ(text.what(), page.what());
  }
  {
    json doc = two_nights();  // a value of the wrong type, deep in the document
    doc["nights"][0]["stats"]["samples"]["rejected"]["crc"] = "three";
    const auto e = refusal([&] { render_campaign_html(doc); });
    EXPECT_EQ(e.key(), "nights[0].stats.samples.rejected.crc");
    EXPECT_STREQ(e.what(),
                 "campaign document: night night-a: stats document: `samples.rejected.crc`: "
                 "expected a non-negative integer, found string");
  }
  {
    json doc = two_nights();  // an analysed night without its stats at all
    doc["nights"][1].erase("stats");
    const auto e = refusal([&] { format_campaign_text(doc); });
    EXPECT_EQ(e.key(), "nights[1].stats");
    EXPECT_STREQ(e.what(), "campaign document: night night-b: `stats` is missing");
  }
  // A night that was not analysed has no stats to read: it is shown with its reason.
  json doc = two_nights();
  doc["nights"][1] = {{"session", "night-b"},
                      {"inputs", {"night-b.cap"}},
                      {"ok", false},
                      {"error", "night-b.cap:3: malformed"},
                      {"exit_status", 65}};
  EXPECT_NE(render_campaign_html(doc).find("not analysed: night-b.cap:3: malformed"),
            std::string::npos);
}

}  // namespace
}  // namespace nightsky
