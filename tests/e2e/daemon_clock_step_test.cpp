// Issue 21, clock steps through the real daemon: nightskyd runs under libfaketime (Debian's
// faketime package) with the monotonic clocks left alone (FAKETIME_DONT_FAKE_MONOTONIC=1), and the
// test steps its CLOCK_REALTIME by rewriting the timestamp file when an event has happened (the
// samples of a segment have arrived), never after a wall-clock wait: +1 h, then -10 min. The
// daemon logs each step, records it, shows it in status; the night's figures are per clock
// segment with no outlier flood, a step is not a new night (new_night_after_gap_s = 1800), and
// a replay of the capture gives the live stats.json.
#include <gtest/gtest.h>

#include <cstdio>

#include "support/daemon_harness.hpp"
#include "support/json_compare.hpp"

namespace nightsky::test {
namespace {

const char* kFaketime = "/usr/lib/x86_64-linux-gnu/faketime/libfaketimeMT.so.1";

/// The faked clock's offset, written atomically (libfaketime rereads it on every clock read).
void set_offset(const std::string& path, const std::string& spec) {
  const std::string tmp = path + ".tmp";
  std::ofstream(tmp) << spec << "\n";
  std::rename(tmp.c_str(), path.c_str());
}

std::uint64_t count_of(const std::string& text, const std::string& what) {
  std::uint64_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(DaemonClockStep, StepsForwardAndBackAreSegmentsNotOutliersNorNights) {
#if defined(__SANITIZE_ADDRESS__)
  // libfaketime, preloaded, would come before the ASan runtime, which then refuses to start;
  // the steps' logic runs under the sanitizers in the unit tests (ClockSegments.*).
  GTEST_SKIP() << "libfaketime cannot be preloaded into a sanitized nightskyd";
#endif
  ASSERT_TRUE(std::filesystem::exists(kFaketime))
      << kFaketime << " missing: install Debian's faketime package (tools/install-deps.sh)";
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 1.0, "[session]\nnew_night_after_gap_s = 1800.0\n");
  const std::string offset = tmp.path + "/faketime";
  set_offset(offset, "+0");
  ASSERT_TRUE(rig.start_sim({"--seed", "11"}));
  ASSERT_TRUE(rig.start_daemon(
      {}, {"LD_PRELOAD=" + std::string(kFaketime), "FAKETIME_TIMESTAMP_FILE=" + offset,
           "FAKETIME_NO_CACHE=1", "FAKETIME_DONT_FAKE_MONOTONIC=1"}));
  const auto status = [&] { return rig.request("status").value_or(nlohmann::json()); };
  const auto segment_samples = [&](std::uint64_t steps, std::uint64_t n) {
    const auto s = status();
    return s.is_object() && s["clock"]["steps"] == steps &&
           s["samples"]["current_segment_accepted"].get<std::uint64_t>() >= n;
  };
  ASSERT_TRUE(wait_until([&] { return segment_samples(0, 30); }, 120s)) << rig.daemon_log();
  set_offset(offset, "+3600");
  ASSERT_TRUE(wait_until([&] { return segment_samples(1, 30); }, 120s)) << rig.daemon_log();
  set_offset(offset, "+3000");  // back by 10 min
  ASSERT_TRUE(wait_until([&] { return segment_samples(2, 40); }, 120s)) << rig.daemon_log();

  const auto st = status();
  EXPECT_NEAR(st["clock"]["last_step_s"].get<double>(), -600.0, 0.5);
  EXPECT_EQ(st["clock"]["segments"], 3);
  EXPECT_EQ(st["session"]["new_nights"], 0);  // a step is never a new night
  const std::string session = current_target(rig.state);
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();

  const std::string log = rig.daemon_log();
  EXPECT_EQ(count_of(log, "clock step: the system clock moved by +3600."), 1u) << log;
  EXPECT_EQ(count_of(log, "clock step: the system clock moved by -600."), 1u) << log;
  EXPECT_EQ(count_of(read_file(session + "/capture"), "\"event\":\"clock_step\""), 2u);
  std::size_t dirs = 0;
  for (const auto& e : std::filesystem::directory_iterator(rig.state))
    if (e.is_directory() && !e.is_symlink()) ++dirs;
  EXPECT_EQ(dirs, 1u);

  auto live = parse_or_null(read_file(session + "/stats.json"));
  ASSERT_TRUE(live.is_object());
  const auto& cs = live["clock_segments"];
  ASSERT_EQ(cs["steps"], 2);
  ASSERT_EQ(cs["segments"].size(), 3u);
  EXPECT_NEAR(cs["segments"][1]["step_before_s"].get<double>(), 3600.0, 0.5);
  EXPECT_NEAR(cs["segments"][2]["step_before_s"].get<double>(), -600.0, 0.5);
  for (const auto& seg : cs["segments"]) {
    // No outlier flood: every segment judged in its own time base (at most the sample whose
    // request straddled a step is lost, as `clock`).
    EXPECT_GE(seg["samples"]["accepted"].get<std::uint64_t>(), 30u) << seg.dump();
    EXPECT_EQ(seg["samples"]["rejected"]["outlier"], 0) << seg.dump();
    EXPECT_LE(seg["samples"]["rejected"]["clock"].get<std::uint64_t>(), 1u) << seg.dump();
    EXPECT_TRUE(seg["error_arcsec"]["x"]["std"].is_number());
  }
  // The headline is the segment with the most accepted samples; its figures are the top level's.
  std::size_t best = 0;
  for (std::size_t i = 1; i < 3; ++i)
    if (cs["segments"][i]["samples"]["accepted"] > cs["segments"][best]["samples"]["accepted"])
      best = i;
  EXPECT_EQ(cs["headline"], best);
  EXPECT_EQ(live["samples"]["accepted"], cs["segments"][best]["samples"]["accepted"]);

  // Replay makes the same decisions from the recorded events: the same document.
  Child replay;
  ASSERT_TRUE(replay.start({bin("nightsky-replay"), "--json", session + "/capture"},
                           tmp.path + "/replay.err"));
  std::string out;
  while (auto line = replay.read_line(120s)) out += *line + "\n";
  ASSERT_EQ(replay.wait_exit(60s), 0) << read_file(tmp.path + "/replay.err");
  auto replayed = parse_or_null(out);
  ASSERT_TRUE(replayed.is_object()) << out.substr(0, 500);
  for (auto* j : {&live, &replayed}) {
    j->erase("source");
    j->erase("daemon");
    (*j)["link"].erase("resets");  // replay ends one more stream (the end of the file)
  }
  EXPECT_EQ(nightsky::test::json_diff(live, replayed, 1e-12, 0.0), "");
}

}  // namespace
}  // namespace nightsky::test
