// A replay uses the configuration recorded in the capture (config/replay_config.hpp): found before
// the first traffic, replaced by --config, overridden by flags, with the differing keys named.
#include "nightsky/config/replay_config.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "nightsky/capture/capture_event.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

std::string write(const test::TempDir& dir, const std::string& name, const std::string& text) {
  const std::string path = dir.path + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string capture_with(const Config& c) {
  return "# nightsky-capture 1\n1 ev " + format_event(SessionEvent{}) + "\n2 ev " +
         format_event(ConfigEvent{"9.9.9", to_toml(c)}) + "\n3 tx c00e1192c0\n";
}

TEST(ReplayConfig, FindsTheRecordedConfigurationBeforeTheTraffic) {
  const test::TempDir dir("nightsky-replay-config");
  Config live;
  live.estimator.outlier_gate_arcsec = 123.0;
  live.clock.require_sync = false;
  const std::string cap = write(dir, "a.cap", capture_with(live));
  auto rec = find_recorded_config({cap});
  ASSERT_TRUE(rec) << rec.error().to_string();
  ASSERT_TRUE(rec.value());
  EXPECT_EQ(rec.value()->version, "9.9.9");

  const ReplayConfig plain = resolve_replay_config(rec.value(), "");
  EXPECT_EQ(plain.config.estimator.outlier_gate_arcsec, 123.0);
  EXPECT_FALSE(plain.config.clock.require_sync);
  EXPECT_EQ(plain.provenance.source, "capture");
  EXPECT_TRUE(plain.provenance.differs_from_capture.empty());

  // A config event after the first traffic is not the recording of that capture's start.
  const std::string late = write(dir, "late.cap",
                                 "# nightsky-capture 1\n1 tx c00e1192c0\n2 ev " +
                                     format_event(ConfigEvent{"1", to_toml(live)}) + "\n");
  auto none = find_recorded_config({late});
  ASSERT_TRUE(none);
  EXPECT_FALSE(none.value());
}

TEST(ReplayConfig, FileAndFlagsOverrideAndTheDifferencesAreNamed) {
  const test::TempDir dir("nightsky-replay-config");
  Config live;
  live.estimator.outlier_gate_arcsec = 123.0;
  const auto rec = find_recorded_config({write(dir, "a.cap", capture_with(live))});
  ASSERT_TRUE(rec && rec.value());

  const ReplayConfig flags = resolve_replay_config(
      rec.value(), "", [](Config& c) { c.estimator.aberration = AberrationMode::none; });
  EXPECT_EQ(flags.provenance.source, "flags");
  EXPECT_EQ(flags.config.estimator.outlier_gate_arcsec, 123.0);
  EXPECT_EQ(flags.provenance.differs_from_capture,
            std::vector<std::string>{"estimator.aberration"});

  const std::string file = write(dir, "n.toml", "[spec]\nboresight_1sigma_arcsec = 30.0\n");
  const ReplayConfig f = resolve_replay_config(rec.value(), file);
  EXPECT_EQ(f.provenance.source, "file");
  EXPECT_EQ(f.config.estimator.outlier_gate_arcsec, 300.0);  // the file replaces the recording
  EXPECT_EQ(
      f.provenance.differs_from_capture,
      (std::vector<std::string>{"estimator.outlier_gate_arcsec", "spec.boresight_1sigma_arcsec"}));
  ASSERT_FALSE(f.notes.empty());
  EXPECT_NE(f.notes[0].find("spec.boresight_1sigma_arcsec"), std::string::npos) << f.notes[0];
}

TEST(ReplayConfig, OldCapturesWithoutARecordingUseTheDefaults) {
  const test::TempDir dir("nightsky-replay-config");
  auto rec = find_recorded_config({std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap"});
  ASSERT_TRUE(rec);
  EXPECT_FALSE(rec.value());
  const ReplayConfig r = resolve_replay_config(rec.value(), "");
  EXPECT_EQ(r.provenance.source, "defaults");
  EXPECT_TRUE(r.provenance.differs_from_capture.empty());
  // A recording this version cannot read is a configuration error naming it, not silence.
  const std::string bad = write(
      dir, "bad.cap",
      "# nightsky-capture 1\n1 ev " + format_event(ConfigEvent{"0", "[nosuch]\nkey = 1\n"}) + "\n");
  auto b = find_recorded_config({bad});
  ASSERT_TRUE(b && b.value());
  EXPECT_THROW(resolve_replay_config(b.value(), ""), ConfigError);
}

}  // namespace
}  // namespace nightsky
