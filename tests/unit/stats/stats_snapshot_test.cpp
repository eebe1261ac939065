// The typed stats document (stats/stats_snapshot.hpp): a committed document read and written
// again is the same text; the values read are the document's; a malformed document is refused
// with the key and what was expected; a document from before the extensions' keys still reads.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/core/json_text.hpp"
#include "nightsky/stats/stats_snapshot.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

using nlohmann::json;

const std::string kExpected = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.expected.json";

std::string file_text(const json& j) {
  return json_text(j, 2) + "\n";
}

json committed() {
  return json::parse(test::read_file(kExpected));
}

/// The error stats_from_json throws for `doc`, or a failure.
StatsDocumentError refusal(const json& doc) {
  try {
    (void)stats_from_json(doc);
  } catch (const StatsDocumentError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << doc.dump().substr(0, 200);
  return StatsDocumentError("", "");
}

TEST(StatsSnapshot, TheCommittedDocumentReadAndWrittenIsTheSameText) {
  const std::string text = test::read_file(kExpected);
  ASSERT_GT(text.size(), 10000u);
  EXPECT_EQ(file_text(to_json(stats_from_json(json::parse(text)))), text);
}

TEST(StatsSnapshot, TheValuesReadAreTheDocuments) {
  const json d = committed();
  const StatsSnapshot s = stats_from_json(d);
  EXPECT_EQ(s.source, "replay");
  EXPECT_EQ(s.samples.accepted, d["samples"]["accepted"].get<std::uint64_t>());
  EXPECT_EQ(s.samples.rejected[Rejection::timeout],
            d["samples"]["rejected"]["timeout"].get<std::uint64_t>());
  EXPECT_EQ(s.link.bad_frames, d["link"]["bad_frames"].get<std::uint64_t>());
  ASSERT_TRUE(s.link.crc_errors);
  EXPECT_EQ(*s.link.crc_errors, d["link"]["crc_errors"].get<std::uint64_t>());
  ASSERT_TRUE(s.error_arcsec.z.std);
  EXPECT_DOUBLE_EQ(*s.error_arcsec.z.std, d["error_arcsec"]["z"]["std"].get<double>());
  ASSERT_TRUE(s.error_arcsec.x.std_ci95);
  EXPECT_DOUBLE_EQ((*s.error_arcsec.x.std_ci95)[1],
                   d["error_arcsec"]["x"]["std_ci95"][1].get<double>());
  ASSERT_TRUE(s.verdict);
  EXPECT_EQ(s.verdict->result, d["verdict"]["result"].get<std::string>());
  EXPECT_DOUBLE_EQ(s.verdict->spec_1sigma_arcsec.z, 55.0);
  ASSERT_TRUE(s.error_classes_arcsec && s.error_classes_arcsec->thermal);
  EXPECT_FALSE(s.error_classes_arcsec->x.fov_spatial);  // null in the document
  EXPECT_EQ(s.error_classes_arcsec->thermal->samples,
            d["error_classes_arcsec"]["thermal"]["samples"].get<std::uint64_t>());
  ASSERT_EQ(s.windows.count("last_600s"), 1u);
  EXPECT_EQ(s.windows.at("last_600s").samples,
            d["windows"]["last_600s"]["samples"].get<std::uint64_t>());
  ASSERT_TRUE(s.allan_deviation_arcsec);
  EXPECT_EQ(s.allan_deviation_arcsec->tau_s.size(), d["allan_deviation_arcsec"]["tau_s"].size());
  ASSERT_TRUE(s.fixed_frame.q_body_itrs && s.fixed_frame.mean_of_axes);
  EXPECT_DOUBLE_EQ((*s.fixed_frame.q_body_itrs)[0],
                   d["fixed_frame"]["q_body_itrs"][0].get<double>());
  ASSERT_TRUE(s.tracker);
  EXPECT_EQ(s.tracker->ident, d["tracker"]["ident"].get<std::string>());
  EXPECT_FALSE(s.clock_segments);
  EXPECT_FALSE(s.daemon);
}

TEST(StatsSnapshot, AMalformedDocumentNamesTheKeyAndWhatWasExpected) {
  {
    json d = committed();
    d["error_arcsec"]["x"]["std"] = "five";
    const auto e = refusal(d);
    EXPECT_EQ(e.key(), "error_arcsec.x.std");
    EXPECT_STREQ(e.what(), "stats document: `error_arcsec.x.std`: expected a number, found string");
  }
  {
    json d = committed();
    d["samples"].erase("accepted");
    const auto e = refusal(d);
    EXPECT_EQ(e.key(), "samples.accepted");
    EXPECT_STREQ(e.what(), "stats document: `samples.accepted` is missing");
  }
  {
    json d = committed();
    d["link"]["bad_frames"] = -1;
    const auto e = refusal(d);
    EXPECT_EQ(e.key(), "link.bad_frames");
    EXPECT_STREQ(e.what(),
                 "stats document: `link.bad_frames`: expected a non-negative integer, "
                 "found number");
  }
  {
    json d = committed();
    d["fixed_frame"]["q_body_itrs"].erase(3);
    EXPECT_EQ(refusal(d).key(), "fixed_frame.q_body_itrs");
  }
  {
    json d = committed();
    d["windows"]["last_600s"]["error_arcsec"]["cross_boresight"] = json::array();
    const auto e = refusal(d);
    EXPECT_EQ(e.key(), "windows.last_600s.error_arcsec.cross_boresight");
    EXPECT_STREQ(e.what(),
                 "stats document: `windows.last_600s.error_arcsec.cross_boresight`: "
                 "expected an object, found array");
  }
  {
    json d = committed();
    d["allan_deviation_arcsec"]["ci95"]["y"][0] = json::array({1.0});
    EXPECT_EQ(refusal(d).key(), "allan_deviation_arcsec.ci95.y[0]");
  }
  {
    json d = committed();
    d["schema"] = "nightsky-joint/1";
    const auto e = refusal(d);
    EXPECT_EQ(e.key(), "schema");
    EXPECT_STREQ(
        e.what(),
        "stats document: `schema`: expected \"nightsky-stats/1\", found \"nightsky-joint/1\"");
  }
  EXPECT_EQ(refusal(json::array()).key(), "(document)");
  EXPECT_EQ(refusal(json::object()).key(), "schema");
}

TEST(StatsSnapshot, ADocumentWithoutTheExtensionsKeysStillReads) {
  // The keys docs/stats-json-extensions.md added, removed: what an older nightsky wrote.
  json d = committed();
  d["samples"]["rejected"].erase("clock");
  for (const char* k : {"crc_errors", "junk_runs", "framing_errors", "stray_frames", "frames_ok",
                        "requests", "bytes_rx", "bytes_tx", "resets"})
    d["link"].erase(k);
  for (const char* k : {"inertial_frame", "dut1_s", "polar_motion_arcsec"})
    d["corrections"].erase(k);
  for (const char* k : {"slope_sigma_rad_s", "check", "reason"}) d["earth_rate"].erase(k);
  d["fixed_frame"].erase("mean_of_axes");
  for (const char* k : {"clock", "marks", "marks_total", "marks_dropped", "marks_dropped_utc",
                        "tracker", "allan_deviation_arcsec"})
    d.erase(k);
  for (auto& [key, w] : d["windows"].items()) {
    w.erase("error_classes_arcsec");
    w.erase("error_classes_ci95_arcsec");
  }
  const StatsSnapshot s = stats_from_json(d);
  EXPECT_EQ(s.samples.rejected[Rejection::clock], 0u);
  EXPECT_EQ(s.samples.rejected[Rejection::crc],
            d["samples"]["rejected"]["crc"].get<std::uint64_t>());
  EXPECT_FALSE(s.link.crc_errors);
  EXPECT_FALSE(s.corrections.inertial_frame);
  EXPECT_FALSE(s.earth_rate.check);
  EXPECT_FALSE(s.fixed_frame.mean_of_axes);
  EXPECT_FALSE(s.clock);
  EXPECT_FALSE(s.marks);
  EXPECT_FALSE(s.tracker);
  EXPECT_FALSE(s.allan_deviation_arcsec);
  EXPECT_FALSE(s.windows.at("last_3600s").error_classes_arcsec);
  // Written again, it is the document it was, with the keys that are always present and may be
  // null written as null (and the `clock` reason as 0).
  json again = d;
  again["samples"]["rejected"]["clock"] = 0;
  again["earth_rate"]["slope_sigma_rad_s"] = nullptr;
  for (auto& [key, w] : again["windows"].items()) {
    w["error_classes_arcsec"] = nullptr;
    w["error_classes_ci95_arcsec"] = nullptr;
  }
  EXPECT_EQ(to_json(s), again);
}

TEST(StatsSnapshot, AKeyAddedLaterMayBeAbsentAndIsWrittenAsItsRuleSays) {
  // Keys always written (null when empty) that older documents lack: absent reads as nullopt
  // and is written back as null.
  json d = committed();
  d["error_arcsec"]["y"].erase("n_eff");
  d["error_arcsec"]["y"].erase("std_ci95");
  d["error_arcsec"]["cross_boresight"].erase("std");
  d["error_classes_arcsec"].erase("reasons");
  d["allan_deviation_arcsec"].erase("edf");
  StatsSnapshot s = stats_from_json(d);
  EXPECT_FALSE(s.error_arcsec.y.n_eff);
  EXPECT_FALSE(s.error_arcsec.y.std_ci95);
  EXPECT_TRUE(s.error_arcsec.x.n_eff);
  EXPECT_FALSE(s.error_arcsec.cross_boresight.std);
  ASSERT_TRUE(s.error_classes_arcsec && s.allan_deviation_arcsec);
  EXPECT_TRUE(s.error_classes_arcsec->reasons.empty());  // absent: none
  EXPECT_TRUE(s.allan_deviation_arcsec->edf.z.empty());  // absent: written before the intervals
  const json again = to_json(s);
  EXPECT_TRUE(again["error_arcsec"]["y"]["n_eff"].is_null());
  EXPECT_TRUE(again["error_arcsec"]["y"]["std_ci95"].is_null());
  EXPECT_TRUE(again["error_arcsec"]["cross_boresight"]["std"].is_null());
  EXPECT_EQ(again["error_classes_arcsec"]["reasons"], json::object());
  EXPECT_EQ(again["allan_deviation_arcsec"]["edf"]["x"], json::array());
  // A block only written when there: null reads as nullopt and is not written.
  d = committed();
  d["verdict"] = nullptr;
  d["fixed_frame"]["mean_of_axes"] = nullptr;
  s = stats_from_json(d);
  EXPECT_FALSE(s.verdict);
  EXPECT_FALSE(s.fixed_frame.mean_of_axes);
  EXPECT_FALSE(to_json(s).contains("verdict"));
  EXPECT_FALSE(to_json(s)["fixed_frame"].contains("mean_of_axes"));
  // marks_dropped_utc goes with the marks: without them it is not written.
  s.marks.reset();
  EXPECT_FALSE(to_json(s).contains("marks_dropped_utc"));
}

TEST(StatsSnapshot, ARequiredKeyAbsentOrANullThatWasNeverWrittenNamesItsPath) {
  const auto missing = [](const char* section, const char* key, const std::string& path) {
    json d = committed();
    json& at = *section ? d[json::json_pointer(section)] : d;
    at.erase(key);
    const auto e = refusal(d);
    EXPECT_EQ(e.key(), path);
    EXPECT_EQ(std::string(e.what()), "stats document: `" + path + "` is missing");
  };
  // A key that may be null must still be there.
  missing("/error_arcsec/y", "rms", "error_arcsec.y.rms");
  missing("/error_arcsec/cross_boresight", "three_sigma",
          "error_arcsec.cross_boresight.three_sigma");
  missing("", "first_utc", "first_utc");
  missing("/earth_rate", "relative_error", "earth_rate.relative_error");
  missing("/windows/last_600s", "error_arcsec", "windows.last_600s.error_arcsec");
  missing("/error_classes_arcsec/thermal/z", "ci95", "error_classes_arcsec.thermal.z.ci95");
  missing("/samples/rejected", "outlier", "samples.rejected.outlier");
  // Written only when there, thermal is read only when there: null is refused.
  json d = committed();
  d["error_classes_arcsec"]["thermal"] = nullptr;
  auto e = refusal(d);
  EXPECT_EQ(e.key(), "error_classes_arcsec.thermal");
  EXPECT_STREQ(e.what(),
               "stats document: `error_classes_arcsec.thermal`: expected an object, found null");
  // Always written, `reasons` may be absent but not null.
  d = committed();
  d["error_classes_arcsec"]["reasons"] = nullptr;
  EXPECT_EQ(refusal(d).key(), "error_classes_arcsec.reasons");
  // A clock segments block read alone names its keys under clock_segments.
  try {
    (void)clock_segments_from_json(json{{"steps", 1}, {"headline", 0}, {"headline_rule", "most"}});
    ADD_FAILURE() << "accepted";
  } catch (const StatsDocumentError& err) {
    EXPECT_STREQ(err.what(), "stats document: `clock_segments.segments` is missing");
  }
}

TEST(StatsSnapshot, AFewSamplesDocumentKeepsItsNulls) {
  json d = committed();
  for (const char* axis : {"x", "y", "z"})
    for (auto& [k, v] : d["error_arcsec"][axis].items()) v = nullptr;
  for (auto& [k, v] : d["error_arcsec"]["cross_boresight"].items()) v = nullptr;
  d["first_utc"] = nullptr;
  d["span_s"] = nullptr;
  d["fixed_frame"] = {{"q_body_itrs", nullptr}};
  d["error_classes_arcsec"] = nullptr;
  d["error_classes_ci95_arcsec"] = nullptr;
  d["marks_dropped_utc"] = json::array({"2026-12-18T19:00:00.000Z", "2026-12-18T19:00:01.000Z"});
  const StatsSnapshot s = stats_from_json(d);
  EXPECT_FALSE(s.error_arcsec.y.rms);
  EXPECT_FALSE(s.first_utc);
  EXPECT_FALSE(s.fixed_frame.q_body_itrs);
  ASSERT_TRUE(s.marks_dropped_utc);
  EXPECT_EQ((*s.marks_dropped_utc)[1], "2026-12-18T19:00:01.000Z");
  EXPECT_EQ(file_text(to_json(s)), file_text(d));
}

TEST(StatsSnapshot, ANonFiniteNumberWrittenAsNullReadsBackAsNaN) {
  // nlohmann writes a non-finite double as null; a plain number read from null is NaN, so the
  // document written again is the same text.
  json d = committed();
  d["earth_rate"]["reference_rad_s"] = std::nan("");
  const std::string text = json_text(d, 2);
  const StatsSnapshot s = stats_from_json(json::parse(text));
  EXPECT_TRUE(std::isnan(s.earth_rate.reference_rad_s));
  EXPECT_EQ(json_text(to_json(s), 2), text);
}

}  // namespace
}  // namespace nightsky
