// The typed status reply (stats/daemon_status.hpp): a reply read and written again is the same
// text, the values read are the reply's, blocks that may be absent or null stay so, and a
// malformed reply is refused naming the key and what was expected. (A reply of a real nightskyd
// run makes the same round trip in DaemonFaults.SecondDaemonStartupErrorsAndSocketRequests.)
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/stats/daemon_status.hpp"
#include "support/status_reply.hpp"

namespace nightsky {
namespace {

using nlohmann::json;

/// The error status_from_json throws for `doc`, or a failure.
DaemonStatusError status_refusal(const json& doc) {
  try {
    (void)status_from_json(doc);
  } catch (const DaemonStatusError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << doc.dump().substr(0, 200);
  return DaemonStatusError("", "");
}

TEST(DaemonStatus, ReadAndWrittenAgainIsTheSameText) {
  const json reply = test::status_reply();
  const DaemonStatus s = status_from_json(reply);
  EXPECT_EQ(to_json(s).dump(), reply.dump());
  EXPECT_EQ(s.version, "0.9.0");
  EXPECT_EQ(s.pid, 4242);
  EXPECT_DOUBLE_EQ(s.uptime_s, 3725.0);
  EXPECT_EQ(s.link.requests, 3600u);
  EXPECT_EQ(s.acquisition.last_reply_latency_s, 0.031);
  EXPECT_EQ(s.clock.synchronised, false);
  EXPECT_EQ(s.clock.esterror_s, 16.0);
  EXPECT_FALSE(s.clock.last_step_s);
  EXPECT_FALSE(s.pps);
  ASSERT_TRUE(s.capture);
  EXPECT_EQ(s.capture->records, 7300u);
  ASSERT_TRUE(s.socket);
  ASSERT_TRUE(s.socket->sessions_index);
  EXPECT_EQ(s.socket->sessions_index->scans, 1u);
  EXPECT_EQ(status_from_json(to_json(s)), s);
}

TEST(DaemonStatus, NullAndAbsentPartsStaySo) {
  json reply = test::status_reply();
  // Before the clock is read: `ok` null, the reading's keys absent. A PPS device, no edge yet.
  reply["clock"] = {{"ok", nullptr},       {"read_errors", 3},
                    {"steps", 1},          {"step_threshold_s", 0.5},
                    {"last_step_s", -2.5}, {"last_step_utc", "2026-12-13T13:00:00.000000000Z"},
                    {"segments", 2},       {"headline_segment", 1}};
  reply["pps"] = {{"device", "/dev/pps0"}, {"open", false},       {"error", "EACCES"},
                  {"sequence", nullptr},   {"offset_s", nullptr}, {"assert_utc", nullptr}};
  reply.erase("capture");
  reply["socket"].erase("sessions_index");
  reply["acquisition"]["last_reply_age_s"] = nullptr;
  const DaemonStatus s = status_from_json(reply);
  EXPECT_EQ(to_json(s).dump(), reply.dump());
  EXPECT_FALSE(s.clock.ok);
  EXPECT_FALSE(s.clock.synchronised);
  EXPECT_EQ(s.clock.read_errors, 3u);
  EXPECT_EQ(s.clock.last_step_s, -2.5);
  ASSERT_TRUE(s.pps);
  EXPECT_EQ(s.pps->error, "EACCES");
  EXPECT_FALSE(s.pps->sequence);
  EXPECT_FALSE(s.capture);
  EXPECT_FALSE(s.socket->sessions_index);
  EXPECT_FALSE(s.acquisition.last_reply_age_s);
  // "id" (the request's) is not part of the document; unknown keys are left alone.
  reply["id"] = 42;
  reply["later_key"] = 1;
  EXPECT_EQ(status_from_json(reply), s);
}

TEST(DaemonStatus, AMalformedReplyNamesTheKey) {
  json missing = test::status_reply();
  missing["device"].erase("open");
  DaemonStatusError e = status_refusal(missing);
  EXPECT_EQ(e.key(), "device.open");
  EXPECT_STREQ(e.what(), "status document: `device.open` is missing");

  json wrong = test::status_reply();
  wrong["acquisition"]["poll_interval_s"] = "1";
  e = status_refusal(wrong);
  EXPECT_EQ(e.key(), "acquisition.poll_interval_s");
  EXPECT_STREQ(e.what(),
               "status document: `acquisition.poll_interval_s`: expected a number, found string");

  json negative = test::status_reply();
  negative["socket"]["sessions_index"]["scans"] = -1;
  e = status_refusal(negative);
  EXPECT_EQ(e.key(), "socket.sessions_index.scans");
  EXPECT_STREQ(e.what(),
               "status document: `socket.sessions_index.scans`: expected a non-negative integer, "
               "found number");

  json not_null = test::status_reply();
  not_null["clock"].erase("last_step_s");  // may be null, not absent
  EXPECT_EQ(status_refusal(not_null).key(), "clock.last_step_s");

  json block = test::status_reply();
  block["pps"] = 3;
  e = status_refusal(block);
  EXPECT_EQ(e.key(), "pps");
  EXPECT_STREQ(e.what(), "status document: `pps`: expected an object, found number");

  e = status_refusal(json::array());
  EXPECT_EQ(e.key(), "(document)");
}

TEST(DaemonStatus, AWatchLineReadAndWrittenAgainIsTheSameText) {
  const json line = json::parse(R"({"class":"watch","t":"2026-12-18T20:00:01.123456789Z",
    "accepted":504000,"rejected":50400,"cross_boresight_rms_arcsec":7.0681234567,
    "z_std_arcsec":null,"verdict":"inconclusive","acquiring":true,"slots_missed":1234,
    "last_sample":{"t":"2026-12-18T20:00:00.923456789Z","result":"outlier","error_arcsec":999.994}})");
  const DaemonWatch w = watch_from_json(line);
  EXPECT_EQ(to_json(w).dump(), line.dump());
  EXPECT_EQ(w.accepted, 504000u);
  EXPECT_FALSE(w.z_std_arcsec);
  ASSERT_TRUE(w.last_sample);
  EXPECT_EQ(w.last_sample->result, "outlier");

  json bad = line;
  bad["last_sample"].erase("error_arcsec");
  try {
    (void)watch_from_json(bad);
    ADD_FAILURE() << "accepted";
  } catch (const DaemonStatusError& e) {
    EXPECT_EQ(e.key(), "last_sample.error_arcsec");
    EXPECT_STREQ(e.what(), "watch line: `last_sample.error_arcsec` is missing");
  }
}

}  // namespace
}  // namespace nightsky
