// Tier 2: the Prometheus textfile (pipeline/prometheus_text.hpp) of a stats document: every
// family with HELP and TYPE, the values of the document, nulls left out, label values escaped.
// tests/e2e/prometheus_export_test.cpp reads the daemon's file with a real exposition-format
// parser.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/pipeline/prometheus_text.hpp"

using namespace nightsky;
using json = nlohmann::json;

namespace {

/// The committed night's document (a full stats document, as the textfile reads only those)
/// with the values the tests look for, and the daemon's block.
json document() {
  std::ifstream f(std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.expected.json");
  json d = json::parse(f);
  d["samples"] = {
      {"accepted", 7100},
      {"rejected",
       {{"crc", 3}, {"timeout", 2}, {"nack", 0}, {"invalid", 1}, {"outlier", 4}, {"clock", 0}}}};
  d["last_utc"] = "2026-12-18T20:00:00.250Z";
  d["error_arcsec"]["x"]["std"] = 4.987;
  d["error_arcsec"]["y"]["std"] = 5.009;
  d["error_arcsec"]["z"]["std"] = 55.086;
  json w = d["windows"]["last_600s"];
  w["error_arcsec"]["x"]["std"] = 4.5;
  w["error_arcsec"]["y"]["std"] = nullptr;
  w["error_arcsec"]["z"]["std"] = 50.25;
  d["windows"] = {{"last_600s", w}};
  d["verdict"]["x"]["result"] = "pass";
  d["verdict"]["y"]["result"] = "inconclusive";
  d["verdict"]["z"]["result"] = "fail";
  d["verdict"]["result"] = "fail";
  d["verdict"]["spec_1sigma_arcsec"] = {{"x", 5.0}, {"y", 5.0}, {"z", 55.0}};
  d["clock"]["synchronised"] = true;
  d["clock"]["esterror_s"] = 2.5e-05;
  d["link"]["bad_frames"] = 91;
  d["daemon"] = {
      {"device_open", false},      {"reconnects", 2},
      {"device_losses", 3},        {"polls_sent", 7200},
      {"slots_missed", 0},         {"session", "/var/lib/nightsky/sessions/2026-12-18T19-00-00Z"},
      {"capture_write_errors", 5}, {"capture_dropped_records", 7}};
  d["tracker"]["ident"] = "ST-16RT2 \"a\\b\"\nv2";
  return d;
}

const UtcNs kNow{1797624010250000000};  // 2026-12-18T20:00:10.250Z: 10 s after last_utc

bool has_line(const std::string& text, const std::string& line) {
  return text.find("\n" + line + "\n") != std::string::npos || text.rfind(line + "\n", 0) == 0;
}

}  // namespace

TEST(PrometheusText, EveryFamilyHasHelpAndTypeThenItsSamples) {
  const std::string t = format_prometheus_textfile(document(), kNow);
  const char* families[][2] = {{"nightsky_samples_total", "counter"},
                               {"nightsky_error_std_arcsec", "gauge"},
                               {"nightsky_verdict", "gauge"},
                               {"nightsky_clock_synchronised", "gauge"},
                               {"nightsky_device_connected", "gauge"},
                               {"nightsky_last_sample_age_seconds", "gauge"},
                               {"nightsky_last_sample_timestamp_seconds", "gauge"},
                               {"nightsky_tracker_info", "gauge"},
                               {"nightsky_clock_estimated_error_seconds", "gauge"},
                               {"nightsky_link_bad_frames_total", "counter"},
                               {"nightsky_link_reconnects_total", "counter"},
                               {"nightsky_device_losses_total", "counter"},
                               {"nightsky_capture_write_errors_total", "counter"},
                               {"nightsky_capture_dropped_records_total", "counter"},
                               {"nightsky_build_info", "gauge"},
                               {"nightsky_spec_std_arcsec", "gauge"}};
  for (const auto& [name, type] : families) {
    const std::string help = std::string("# HELP ") + name + " ";
    const auto h = t.find(help);
    ASSERT_NE(h, std::string::npos) << name << "\n" << t;
    const auto type_at = t.find('\n', h) + 1;
    EXPECT_EQ(t.substr(type_at, t.find('\n', type_at) - type_at),
              std::string("# TYPE ") + name + " " + type);
  }
  EXPECT_EQ(t.back(), '\n');
}

TEST(PrometheusText, SamplesCountersByResult) {
  const std::string t = format_prometheus_textfile(document(), kNow);
  EXPECT_TRUE(has_line(t, "nightsky_samples_total{result=\"accepted\"} 7100")) << t;
  EXPECT_TRUE(has_line(t, "nightsky_samples_total{result=\"crc\"} 3"));
  EXPECT_TRUE(has_line(t, "nightsky_samples_total{result=\"outlier\"} 4"));
  EXPECT_TRUE(has_line(t, "nightsky_samples_total{result=\"clock\"} 0"));
}

TEST(PrometheusText, ErrorStdPerAxisAndWindowWithNullsLeftOut) {
  const std::string t = format_prometheus_textfile(document(), kNow);
  EXPECT_TRUE(has_line(t, "nightsky_error_std_arcsec{axis=\"x\",window=\"night\"} 4.987")) << t;
  EXPECT_TRUE(has_line(t, "nightsky_error_std_arcsec{axis=\"z\",window=\"night\"} 55.086"));
  EXPECT_TRUE(has_line(t, "nightsky_error_std_arcsec{axis=\"x\",window=\"last_600s\"} 4.5"));
  EXPECT_TRUE(has_line(t, "nightsky_error_std_arcsec{axis=\"z\",window=\"last_600s\"} 50.25"));
  EXPECT_EQ(t.find("axis=\"y\",window=\"last_600s\""), std::string::npos);
}

TEST(PrometheusText, VerdictEncoding) {
  const std::string t = format_prometheus_textfile(document(), kNow);
  EXPECT_TRUE(has_line(t, "nightsky_verdict{axis=\"x\"} 1")) << t;
  EXPECT_TRUE(has_line(t, "nightsky_verdict{axis=\"y\"} 0"));
  EXPECT_TRUE(has_line(t, "nightsky_verdict{axis=\"z\"} -1"));
  EXPECT_EQ(prometheus_verdict_value("none"), std::nullopt);
}

TEST(PrometheusText, ClockDeviceAndLastSampleAge) {
  const std::string t = format_prometheus_textfile(document(), kNow);
  EXPECT_TRUE(has_line(t, "nightsky_clock_synchronised 1")) << t;
  EXPECT_TRUE(has_line(t, "nightsky_device_connected 0"));
  EXPECT_TRUE(has_line(t, "nightsky_last_sample_age_seconds 10"));
  EXPECT_TRUE(has_line(t, "nightsky_last_sample_timestamp_seconds 1797624000.25"));
}

TEST(PrometheusText, ClockErrorLinkFaultsCaptureLossesAndBuild) {
  const std::string t = format_prometheus_textfile(document(), kNow);
  EXPECT_TRUE(has_line(t, "nightsky_clock_estimated_error_seconds 2.5e-05")) << t;
  EXPECT_TRUE(has_line(t, "nightsky_link_bad_frames_total 91"));
  EXPECT_TRUE(has_line(t, "nightsky_spec_std_arcsec{axis=\"x\"} 5"));
  EXPECT_TRUE(has_line(t, "nightsky_spec_std_arcsec{axis=\"z\"} 55"));
  EXPECT_TRUE(has_line(t, "nightsky_link_reconnects_total 2"));
  EXPECT_TRUE(has_line(t, "nightsky_device_losses_total 3"));
  EXPECT_TRUE(has_line(t, "nightsky_capture_write_errors_total 5"));
  EXPECT_TRUE(has_line(t, "nightsky_capture_dropped_records_total 7"));
  EXPECT_TRUE(
      has_line(t, std::string("nightsky_build_info{version=\"") + NIGHTSKY_VERSION + "\"} 1"));
  // A replay's document has no daemon block: no daemon counters, still the build.
  json replay = document();
  replay.erase("daemon");
  const std::string r = format_prometheus_textfile(replay, kNow);
  EXPECT_EQ(r.find("nightsky_link_reconnects_total"), std::string::npos) << r;
  EXPECT_EQ(r.find("nightsky_capture_dropped_records_total"), std::string::npos) << r;
  EXPECT_NE(r.find("nightsky_build_info{"), std::string::npos) << r;
}

TEST(PrometheusText, LabelValuesAreEscaped) {
  const std::string t = format_prometheus_textfile(document(), kNow);
  EXPECT_TRUE(has_line(t, R"(nightsky_tracker_info{ident="ST-16RT2 \"a\\b\"\nv2"} 1)")) << t;
}

TEST(PrometheusText, BeforeAnySampleOnlyWhatIsKnown) {
  // A fresh daemon: no verdict values, no statistics, clock state not known yet.
  json d = document();
  d["last_utc"] = nullptr;
  for (const char* a : {"x", "y", "z"}) {
    d["error_arcsec"][a]["std"] = nullptr;
    d["verdict"][a]["result"] = "none";
  }
  d["windows"] = json::object();
  d["clock"]["synchronised"] = nullptr;
  d["clock"]["esterror_s"] = nullptr;
  const std::string t = format_prometheus_textfile(d, kNow);
  EXPECT_TRUE(has_line(t, "nightsky_samples_total{result=\"accepted\"} 7100"));
  for (const char* absent :
       {"nightsky_error_std_arcsec", "nightsky_verdict", "nightsky_clock_synchronised",
        "nightsky_last_sample_age_seconds", "nightsky_clock_estimated_error_seconds"})
    EXPECT_EQ(t.find(absent), std::string::npos) << absent << "\n" << t;
  EXPECT_TRUE(has_line(t, "nightsky_device_connected 0"));
}

TEST(PrometheusText, ADocumentThatIsNotOneIsRefusedNamingTheKey) {
  json d = document();
  d["samples"]["accepted"] = "many";
  try {
    (void)format_prometheus_textfile(d, kNow);
    ADD_FAILURE() << "accepted";
  } catch (const StatsDocumentError& e) {
    EXPECT_EQ(e.key(), "samples.accepted");
  }
}
