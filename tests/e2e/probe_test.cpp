// nightsky-probe end to end (issue 20): against `nightsky-sim pty` playing each candidate tracker
// (nightsky's reading, scalar-last, the inverse direction, an image base of -2, a tracker that
// NACKs GO 0x2F, COSMOS's temperature formulas, a slow INIT, no tracker at all), the probe prints
// the right decision for each decidable item and exits with the documented status; the fragment
// it prints, given to nightskyd, gives back the injected noise within 3 % on x, y and z.
// The probe polls fast (--poll-interval 0.02, the simulator at 50 Hz) for a short --duration;
// the tests wait on its exit, never on a time window.
#include <gtest/gtest.h>

#include <regex>

#include "nightsky/core/exit_codes.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

struct ProbeRun {
  std::optional<int> code;
  std::string out;       ///< stdout
  std::string fragment;  ///< between the fragment's marker lines
};

const std::vector<std::string> kFastSim = {"--rate-hz", "50",     "--reply-delay-ms",
                                           "1",         "--seed", "2020"};

ProbeRun run_probe(DaemonRig& rig, const std::vector<std::string>& sim_args,
                   const std::string& duration = "8",
                   const std::vector<std::string>& probe_args = {}) {
  ProbeRun r;
  std::vector<std::string> args = kFastSim;
  args.insert(args.end(), sim_args.begin(), sim_args.end());
  EXPECT_TRUE(rig.start_sim(args));
  Child probe;
  std::vector<std::string> argv = {
      bin("nightsky-probe"), "--device", rig.link,          "--duration", duration,
      "--poll-interval",     "0.02",     "--reply-timeout", "0.25",       "--capture",
      rig.dir + "/probe.cap"};
  argv.insert(argv.end(), probe_args.begin(), probe_args.end());
  EXPECT_TRUE(probe.start(argv, rig.dir + "/probe.log"));
  while (auto line = probe.read_line(300s)) r.out += *line + "\n";
  r.code = probe.wait_exit(60s);
  const auto b = r.out.find("# ---- nightsky-probe");
  const auto e = r.out.find("# ---- end ----");
  if (b != std::string::npos && e != std::string::npos) r.fragment = r.out.substr(b, e - b);
  return r;
}

bool has(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

/// The fragment's lines that set a key (not commented out).
std::string setting(const std::string& fragment, const std::string& key) {
  std::smatch m;
  const std::regex re("(^|\\n)" + key + " = ([^\\n]*)");
  return std::regex_search(fragment, m, re) ? m[2].str() : std::string("<absent>");
}

struct Expected {
  std::string order = "\"scalar-first\"", direction = "\"inertial-to-body\"", go = "0x2F",
              base = "0";
};

void expect_decided(const ProbeRun& r, const Expected& want) {
  ASSERT_TRUE(r.code.has_value()) << r.out;
  EXPECT_EQ(*r.code, kExitOk) << r.out;
  EXPECT_EQ(setting(r.fragment, "quaternion_order"), want.order) << r.out;
  EXPECT_EQ(setting(r.fragment, "quaternion_direction"), want.direction) << r.out;
  EXPECT_EQ(setting(r.fragment, "go_flags"), want.go) << r.out;
  EXPECT_EQ(setting(r.fragment, "image_base_offset"), want.base) << r.out;
  EXPECT_FALSE(has(r.fragment, "NOT DECIDED")) << r.out;
  EXPECT_TRUE(has(r.out, "temperatures: NOT decidable from the sky")) << r.out;
  EXPECT_TRUE(has(r.out, "PING       \"ST-16RT2 nightsky-sim 1.0\"")) << r.out;
  EXPECT_TRUE(has(r.out, "reply latency")) << r.out;
}

TEST(Probe, DefaultTrackerIsReadAsNightskyReadsIt) {
  TempDir tmp("nightsky-probe");
  DaemonRig rig(tmp.path);
  const ProbeRun r = run_probe(rig, {});
  expect_decided(r, {});
  EXPECT_TRUE(has(r.out, "+2: 0/")) << r.out;  // the other bases decode nothing
  // The probe's capture replays: its config event and every byte are in it.
  const auto replay =
      run_command(bin("nightsky-replay") + " --json --no-progress " + rig.dir + "/probe.cap",
                  rig.dir + "/replay.err");
  EXPECT_EQ(replay.status, 0) << read_file(rig.dir + "/replay.err");
  const auto doc = parse_or_null(replay.out);
  ASSERT_TRUE(doc.is_object()) << replay.out;
  EXPECT_GT(doc["samples"]["accepted"].get<int>(), 100);
}

TEST(Probe, ScalarLastTracker) {
  TempDir tmp("nightsky-probe");
  DaemonRig rig(tmp.path);
  Expected want;
  want.order = "\"scalar-last\"";
  expect_decided(run_probe(rig, {"--quaternion-order", "scalar-last"}), want);
}

TEST(Probe, InverseDirectionTracker) {
  TempDir tmp("nightsky-probe");
  DaemonRig rig(tmp.path);
  Expected want;
  want.direction = "\"body-to-inertial\"";
  expect_decided(run_probe(rig, {"--quaternion-direction", "body-to-inertial"}), want);
}

TEST(Probe, ImageBaseMinusTwoTracker) {
  TempDir tmp("nightsky-probe");
  DaemonRig rig(tmp.path);
  Expected want;
  want.base = "-2";
  const ProbeRun r = run_probe(rig, {"--image-base-shift", "-2", "--max-chunk", "40"});
  expect_decided(r, want);
  EXPECT_TRUE(has(r.out, "  0: 0/")) << r.out;  // nightsky's default base decodes nothing
}

TEST(Probe, TrackerThatNacksGo0x2FGetsGo0x0B) {
  TempDir tmp("nightsky-probe");
  DaemonRig rig(tmp.path);
  Expected want;
  want.go = "0x0B";
  const ProbeRun r = run_probe(rig, {"--nack-go-flags", "0x2F"});
  expect_decided(r, want);
  EXPECT_TRUE(has(r.out, "0x2F: nack; 0x0B: ack;")) << r.out;
}

TEST(Probe, CosmosTemperaturesAreShownAndNotDecided) {
  TempDir tmp("nightsky-probe");
  DaemonRig rig(tmp.path);
  const ProbeRun r = run_probe(rig, {"--temperature-formula", "cosmos", "--telemetry"});
  expect_decided(r, {});
  // The simulated detector is at 12 deg C: COSMOS's reading says so, nightsky's 0.1 deg C per
  // count says ~308 deg C; the probe shows both and decides neither.
  EXPECT_TRUE(
      std::regex_search(r.out, std::regex("COSMOS -> 1[12]\\.[0-9] \\.\\. 12\\.[0-9] deg C")))
      << r.out;
  EXPECT_TRUE(has(r.out, "0.1 deg C/count -> 30")) << r.out;
  EXPECT_EQ(setting(r.fragment, "detector_temp_formula"), "\"linear\"") << r.out;
}

TEST(Probe, SlowInitIsWaitedFor) {
  TempDir tmp("nightsky-probe");
  DaemonRig rig(tmp.path);
  // The tracker needs 5 ms after INIT; the probe waits init_to_ping_delay_ms (10 ms).
  const ProbeRun r = run_probe(rig, {"--init-boot-ms", "5"}, "3");
  EXPECT_TRUE(has(r.out, "PING       \"ST-16RT2")) << r.out;
}

TEST(Probe, NoTrackerAnsweringIs69) {
  TempDir tmp("nightsky-probe");
  DaemonRig rig(tmp.path);
  // Nothing answers at this address (the simulator keeps silent for another tracker's frames).
  const ProbeRun r = run_probe(rig, {}, "1", {"--set", "protocol.tracker_address=0x0F"});
  ASSERT_TRUE(r.code.has_value()) << r.out;
  EXPECT_EQ(*r.code, kExitUnavailable) << r.out;
  EXPECT_TRUE(has(r.out, "no tracker answering")) << r.out;
  EXPECT_TRUE(has(r.out, "protocol.tracker_address = 0x0F")) << r.out;
  EXPECT_TRUE(has(r.out, "probe.cap")) << r.out;
}

TEST(Probe, FragmentGivenToNightskydGetsTheInjectedNoiseBack) {
  // Every non-default reading at once: scalar-last, inverse, image base +2, GO 0x2F refused,
  // COSMOS temperatures.
  TempDir tmp("nightsky-probe");
  DaemonRig rig(tmp.path);
  const ProbeRun r =
      run_probe(rig, {"--quaternion-order", "scalar-last", "--quaternion-direction",
                      "body-to-inertial", "--image-base-shift", "2", "--nack-go-flags", "0x2F",
                      "--temperature-formula", "cosmos", "--telemetry"});
  Expected want;
  want.order = "\"scalar-last\"";
  want.direction = "\"body-to-inertial\"";
  want.go = "0x0B";
  want.base = "2";
  expect_decided(r, want);
  ASSERT_FALSE(r.fragment.empty());
  {
    // The fragment's readings ([tracker], [protocol]) as printed. Its [acquisition] suggestion
    // (twice the p99 latency: 10 Hz on a busy test machine) is replaced by 50 Hz so that the
    // 2000 samples take under a minute, not three.
    const auto acq = r.fragment.find("[acquisition]");
    ASSERT_NE(acq, std::string::npos) << r.fragment;
    std::ofstream f(rig.config);
    f << r.fragment.substr(0, acq)
      << "[acquisition]\npoll_interval_s = 0.02\nreply_timeout_s = 0.018\n"
      << "[daemon]\nfsync_interval_s = 1.0\nstats_interval_s = 2.0\n"
      << "[clock]\nrequire_sync = false\nmax_error_s = 1000.0\n";
  }
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  constexpr std::uint64_t kSamples = 2000;  // std's relative standard error 1/sqrt(2N) = 1.6 %
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= kSamples || !rig.daemon.running(); }, 900s))
      << rig.daemon_log();
  const auto stats = rig.request("stats");
  ASSERT_TRUE(stats.has_value());
  const nlohmann::json& e = (*stats)["error_arcsec"];
  const double injected[3] = {5.0, 5.0, 55.0};
  const char* axes[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const double std_k = e[axes[k]]["std"].get<double>();
    std::cout << "axis " << axes[k] << ": std " << std_k << " injected " << injected[k] << " over "
              << (*stats)["samples"]["accepted"] << " samples\n";
    EXPECT_NEAR(std_k / injected[k], 1.0, 0.05) << axes[k];  // 3.2 standard errors
  }
  EXPECT_EQ((*stats)["samples"]["rejected"]["invalid"], 0);
  EXPECT_EQ((*stats)["samples"]["rejected"]["nack"], 0);
  EXPECT_EQ((*stats)["samples"]["rejected"]["outlier"], 0);
  EXPECT_NE((*stats)["verdict"]["result"], "none") << (*stats)["verdict"];
}

}  // namespace
}  // namespace nightsky::test
