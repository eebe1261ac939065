#include "nightsky/config/config.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace nightsky {
namespace {

const std::string kExampleConfig = std::string(NIGHTSKY_SOURCE_DIR) + "/config/nightsky.toml";

// Field by field, so that a failure names the field. Keep in step with config.hpp.
void expect_same(const Config& a, const Config& b) {
  EXPECT_EQ(a.earth.dut1_s, b.earth.dut1_s);
  EXPECT_EQ(a.earth.xp_arcsec, b.earth.xp_arcsec);
  EXPECT_EQ(a.earth.yp_arcsec, b.earth.yp_arcsec);
  EXPECT_EQ(a.earth.bpn_node_interval_s, b.earth.bpn_node_interval_s);
  EXPECT_EQ(a.estimator.aberration, b.estimator.aberration);
  EXPECT_EQ(a.estimator.outlier_gate_arcsec, b.estimator.outlier_gate_arcsec);
  EXPECT_EQ(a.estimator.startup_samples, b.estimator.startup_samples);
  EXPECT_EQ(a.estimator.windows_s, b.estimator.windows_s);
  EXPECT_EQ(a.estimator.earth_rate_tolerance, b.estimator.earth_rate_tolerance);
  EXPECT_EQ(a.estimator.pixel_scale_arcsec, b.estimator.pixel_scale_arcsec);
  EXPECT_EQ(a.estimator.fov_deg, b.estimator.fov_deg);
  EXPECT_EQ(a.tracker.convention.order, b.tracker.convention.order);
  EXPECT_EQ(a.tracker.convention.direction, b.tracker.convention.direction);
  EXPECT_EQ(a.tracker.convention.frame, b.tracker.convention.frame);
  EXPECT_EQ(a.tracker.protocol.host_address, b.tracker.protocol.host_address);
  EXPECT_EQ(a.tracker.protocol.tracker_address, b.tracker.protocol.tracker_address);
  EXPECT_EQ(a.tracker.protocol.go_flags, b.tracker.protocol.go_flags);
  EXPECT_EQ(a.tracker.protocol.selection, b.tracker.protocol.selection);
  EXPECT_EQ(a.tracker.protocol.valid_mask, b.tracker.protocol.valid_mask);
  EXPECT_EQ(a.tracker.protocol.init_address, b.tracker.protocol.init_address);
  EXPECT_EQ(a.tracker.protocol.max_data_bytes, b.tracker.protocol.max_data_bytes);
  EXPECT_EQ(a.tracker.protocol.image_base_offset, b.tracker.protocol.image_base_offset);
  EXPECT_EQ(a.tracker.protocol.init_to_ping_delay_ms, b.tracker.protocol.init_to_ping_delay_ms);
  EXPECT_EQ(a.tracker.detector_temp.formula, b.tracker.detector_temp.formula);
  EXPECT_EQ(a.tracker.detector_temp.scale_degC_per_count,
            b.tracker.detector_temp.scale_degC_per_count);
  EXPECT_EQ(a.tracker.detector_temp.offset_degC, b.tracker.detector_temp.offset_degC);
  EXPECT_EQ(a.tracker.processor_temp.formula, b.tracker.processor_temp.formula);
  EXPECT_EQ(a.tracker.processor_temp.scale_degC_per_count,
            b.tracker.processor_temp.scale_degC_per_count);
  EXPECT_EQ(a.tracker.processor_temp.offset_degC, b.tracker.processor_temp.offset_degC);
  EXPECT_EQ(a.tracker.protocol.latency_ns, b.tracker.protocol.latency_ns);
  EXPECT_EQ(a.acquisition.device, b.acquisition.device);
  EXPECT_EQ(a.acquisition.baud, b.acquisition.baud);
  EXPECT_EQ(a.acquisition.poll_interval_s, b.acquisition.poll_interval_s);
  EXPECT_EQ(a.acquisition.reply_timeout_s, b.acquisition.reply_timeout_s);
  EXPECT_EQ(a.acquisition.send_init, b.acquisition.send_init);
  EXPECT_EQ(a.acquisition.align_to_utc, b.acquisition.align_to_utc);
  EXPECT_EQ(a.daemon.state_dir, b.daemon.state_dir);
  EXPECT_EQ(a.daemon.socket, b.daemon.socket);
  EXPECT_EQ(a.daemon.fsync_interval_s, b.daemon.fsync_interval_s);
  EXPECT_EQ(a.daemon.stats_interval_s, b.daemon.stats_interval_s);
  EXPECT_EQ(a.daemon.max_clients, b.daemon.max_clients);
  EXPECT_EQ(a.daemon.max_request_bytes, b.daemon.max_request_bytes);
  EXPECT_EQ(a.daemon.client_queue_bytes, b.daemon.client_queue_bytes);
  EXPECT_EQ(a.daemon.client_idle_timeout_s, b.daemon.client_idle_timeout_s);
  EXPECT_EQ(a.session.new_night_after_gap_s, b.session.new_night_after_gap_s);
  EXPECT_EQ(a.session.new_night_at_sun_altitude_deg, b.session.new_night_at_sun_altitude_deg);
  EXPECT_EQ(a.site.latitude_deg, b.site.latitude_deg);
  EXPECT_EQ(a.site.longitude_deg, b.site.longitude_deg);
  EXPECT_EQ(a.clock.check_interval_s, b.clock.check_interval_s);
  EXPECT_EQ(a.clock.max_error_s, b.clock.max_error_s);
  EXPECT_EQ(a.clock.require_sync, b.clock.require_sync);
  EXPECT_EQ(a.clock.pps_device, b.clock.pps_device);
  EXPECT_EQ(a.spec.cross_boresight_1sigma_arcsec, b.spec.cross_boresight_1sigma_arcsec);
  EXPECT_EQ(a.spec.boresight_1sigma_arcsec, b.spec.boresight_1sigma_arcsec);
}

// A valid configuration in which every field with a default differs from it (the optional keys,
// unset by default and so absent from the example file, are tested on their own below).
Config all_changed() {
  Config c;
  c.earth = {0.1, 0.2, 0.3, 300.0};
  c.estimator.aberration = AberrationMode::none;
  c.estimator.outlier_gate_arcsec = 100.0;
  c.estimator.startup_samples = 9;
  c.estimator.windows_s = {60.0};
  c.estimator.earth_rate_tolerance = 0.5;
  c.estimator.pixel_scale_arcsec = 20.0;
  c.estimator.fov_deg = 10.0;
  c.tracker.convention = {QuatOrder::scalar_last, QuatDirection::body_to_inertial,
                          InertialFrame::j2000};
  c.tracker.protocol.host_address = 0x21;
  c.tracker.protocol.tracker_address = 0x22;
  c.tracker.protocol.go_flags = 0x01;
  c.tracker.protocol.selection = 0x3F;
  c.tracker.protocol.valid_mask = 0x41;
  c.tracker.protocol.init_address = 0x4000;
  c.tracker.protocol.max_data_bytes = 1024;
  c.tracker.protocol.latency_ns = 1000;
  c.tracker.protocol.image_base_offset = -2;
  c.tracker.protocol.init_to_ping_delay_ms = 25.0;
  c.tracker.detector_temp = {nsp::TempFormula::cosmos, 0.5, 1.5};
  c.tracker.processor_temp = {nsp::TempFormula::cosmos, 2.0, -3.0};
  c.acquisition = {"/dev/ttyUSB3", 9600, 0.25, 2.0, false};
  c.acquisition.align_to_utc = true;
  c.daemon.state_dir = "/tmp/state";
  c.daemon.socket = "/tmp/x.sock";
  c.daemon.fsync_interval_s = 1.0;
  c.daemon.stats_interval_s = 2.0;
  c.daemon.max_clients = 3;
  c.daemon.max_request_bytes = 512;
  c.daemon.client_queue_bytes = 100000;
  c.daemon.client_idle_timeout_s = 5.0;
  c.session.new_night_after_gap_s = 0.0;
  c.clock = {1.0, 0.5, false, "/dev/pps1"};
  c.spec = {1.0, 2.0};
  return c;
}

// The problems of a text that must not load.
std::vector<std::string> problems_of(const std::string& text) {
  try {
    load_config_string(text, "test.toml");
  } catch (const ConfigError& e) {
    return e.problems();
  }
  ADD_FAILURE() << "loaded without error:\n" << text;
  return {};
}

bool any_contains(const std::vector<std::string>& v, const std::string& a,
                  const std::string& b = "") {
  return std::any_of(v.begin(), v.end(), [&](const std::string& s) {
    return s.find(a) != std::string::npos && (b.empty() || s.find(b) != std::string::npos);
  });
}

TEST(Config, ExampleFileHoldsExactlyTheDefaults) {
  // The defaults, except that a new installation polls on the UTC grid (a configuration without
  // the key keeps the older, unaligned grid: the built-in default).
  Config shipped;
  shipped.acquisition.align_to_utc = true;
  expect_same(load_config_file(kExampleConfig), shipped);
  EXPECT_FALSE(Config{}.acquisition.align_to_utc);
  // Loaded over a base where every field differs, it still gives the defaults: so the file
  // names every key (a missing one would keep the base's value).
  Config base = all_changed();
  base.acquisition.align_to_utc = false;
  expect_same(load_config_file(kExampleConfig, base), shipped);
  EXPECT_NO_THROW(validate_config(Config{}));
  EXPECT_NO_THROW(validate_config(all_changed()));
}

TEST(Config, EveryReadingRoundTripsThroughTheRecordedToml) {
  // The capture's config event is to_toml(): each reading of issue 20 must come back from it.
  expect_same(load_config_string(to_toml(all_changed()), "recorded"), all_changed());
}

TEST(Config, SetAssignmentsReadTomlValuesAndBareWords) {
  Config c;
  apply_assignment(c, "tracker.quaternion_order=scalar-last");
  EXPECT_EQ(c.tracker.convention.order, QuatOrder::scalar_last);
  apply_assignment(c, "protocol.go_flags=0x0B");
  EXPECT_EQ(c.tracker.protocol.go_flags, 0x0B);
  apply_assignment(c, "protocol.image_base_offset=-2");
  EXPECT_EQ(c.tracker.protocol.image_base_offset, -2);
  apply_assignment(c, "tracker.detector_temp_formula=\"cosmos\"");
  EXPECT_EQ(c.tracker.detector_temp.formula, nsp::TempFormula::cosmos);
  apply_assignment(c, "tracker.detector_temp_scale_degC_per_count=0.0625");
  EXPECT_EQ(c.tracker.detector_temp.scale_degC_per_count, 0.0625);
  const auto message = [](const std::string& a) {
    Config x;
    try {
      apply_assignment(x, a);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("tracker.quaternion_order=sideways").find("scalar-first"), std::string::npos);
  EXPECT_NE(message("protocol.go_flags=0x1FF").find("between 0 and 255"), std::string::npos);
  EXPECT_NE(message("tracker.no_such_key=1").find("no_such_key"), std::string::npos);
  EXPECT_NE(message("noequals").find("SECTION.KEY=VALUE"), std::string::npos);
}

TEST(Config, EmptyTextKeepsTheBase) {
  expect_same(load_config_string("", "empty"), Config{});
  expect_same(load_config_string("# only a comment\n", "c", all_changed()), all_changed());
}

TEST(Config, ValuesAreRead) {
  const Config c = load_config_string(R"(
[earth]
dut1_s = -0.25
[estimator]
aberration = "none"
windows_s = [300, 1800.5]
startup_samples = 12
[tracker]
quaternion_order = "scalar-last"
quaternion_direction = "body-to-inertial"
[acquisition]
device = "/dev/serial/by-id/usb-FTDI-if00-port0"
poll_interval_s = 1
send_init = false
[clock]
pps_device = "/dev/pps0"
)",
                                      "t");
  EXPECT_EQ(c.earth.dut1_s, -0.25);
  EXPECT_EQ(c.estimator.aberration, AberrationMode::none);
  EXPECT_EQ(c.estimator.windows_s, (std::vector<double>{300.0, 1800.5}));
  EXPECT_EQ(c.estimator.startup_samples, 12u);
  EXPECT_EQ(c.tracker.convention.order, QuatOrder::scalar_last);
  EXPECT_EQ(c.tracker.convention.direction, QuatDirection::body_to_inertial);
  EXPECT_EQ(c.acquisition.device, "/dev/serial/by-id/usb-FTDI-if00-port0");
  EXPECT_EQ(c.acquisition.poll_interval_s, 1.0);  // an integer for a float key is fine
  EXPECT_FALSE(c.acquisition.send_init);
  EXPECT_EQ(c.clock.pps_device, "/dev/pps0");
  EXPECT_EQ(c.acquisition.baud, 115200);  // untouched keys keep the base
}

TEST(Config, ProtocolIntegersAcceptHexOctalBinary) {
  const Config c = load_config_string(R"(
[protocol]
host_address = 0x2A
tracker_address = 0o17
go_flags = 0b00111111
selection = 0xFFFFFF
valid_mask = 0xFFFFFFFF
init_address = 0x00008000
latency_ns = -250000
)",
                                      "t");
  EXPECT_EQ(c.tracker.protocol.host_address, 0x2A);
  EXPECT_EQ(c.tracker.protocol.tracker_address, 017);
  EXPECT_EQ(c.tracker.protocol.go_flags, 0x3F);
  EXPECT_EQ(c.tracker.protocol.selection, 0xFFFFFFu);
  EXPECT_EQ(c.tracker.protocol.valid_mask, 0xFFFFFFFFu);
  EXPECT_EQ(c.tracker.protocol.init_address, 0x8000u);
  EXPECT_EQ(c.tracker.protocol.latency_ns, -250000);
}

TEST(Config, ProtocolIntegersAreRangeChecked) {
  const auto p = problems_of(R"(
[protocol]
host_address = 0x100
go_flags = -1
selection = 0x1000000
valid_mask = 0x100000000
max_data_bytes = 8
latency_ns = 2000000000
)");
  EXPECT_EQ(p.size(), 6u);
  EXPECT_TRUE(any_contains(p, "protocol.host_address", "between 0 and 255 (got 256)"));
  EXPECT_TRUE(any_contains(p, "protocol.go_flags", "between 0 and 255 (got -1)"));
  EXPECT_TRUE(any_contains(p, "protocol.selection", "16777215"));
  EXPECT_TRUE(any_contains(p, "protocol.valid_mask", "4294967295"));
  EXPECT_TRUE(any_contains(p, "protocol.max_data_bytes", "between 16 and 65536"));
  EXPECT_TRUE(any_contains(p, "protocol.latency_ns"));
}

TEST(Config, EachKindOfTypeError) {
  const auto p = problems_of(R"(
[earth]
dut1_s = "0.1"
[estimator]
startup_samples = 5.0
windows_s = [600, "3600"]
aberration = 1
outlier_gate_arcsec = nan
[tracker]
quaternion_order = "scalar-middle"
[acquisition]
send_init = 1
device = 5
[daemon]
max_clients = -3
)");
  EXPECT_TRUE(any_contains(p, "earth.dut1_s", "must be a number, not a string"));
  EXPECT_TRUE(any_contains(p, "estimator.startup_samples", "must be an integer, not a float"));
  EXPECT_TRUE(any_contains(p, "estimator.windows_s", "element 2 is a string"));
  EXPECT_TRUE(any_contains(p, "estimator.aberration", "\"annual\", \"none\""));
  EXPECT_TRUE(any_contains(p, "estimator.outlier_gate_arcsec", "finite"));
  EXPECT_TRUE(any_contains(p, "tracker.quaternion_order", "(got \"scalar-middle\")"));
  EXPECT_TRUE(any_contains(p, "acquisition.send_init", "true or false, not an integer"));
  EXPECT_TRUE(any_contains(p, "acquisition.device", "must be a string"));
  EXPECT_TRUE(any_contains(p, "daemon.max_clients", "non-negative"));
  EXPECT_EQ(p.size(), 9u);
}

TEST(Config, UnknownSectionsAndKeysAreErrors) {
  const auto p = problems_of(R"(
[earth]
dut1 = 0.1
[acquisiton]
baud = 9600
[clock.extra]
x = 1
[daemon]
socket = "/run/nightsky/nightsky.sock"
)");
  EXPECT_EQ(p.size(), 3u);
  EXPECT_TRUE(any_contains(p, "earth.dut1", "unknown key"));
  EXPECT_TRUE(any_contains(p, "acquisiton", "unknown section [acquisiton]"));
  EXPECT_TRUE(any_contains(p, "clock.extra", "unknown key"));

  const auto top = problems_of("baud = 9600\n");
  ASSERT_EQ(top.size(), 1u);
  EXPECT_NE(top[0].find("unknown section [baud]"), std::string::npos);

  const auto not_table = problems_of("earth = 3\n");
  ASSERT_EQ(not_table.size(), 1u);
  EXPECT_NE(not_table[0].find("must be a table"), std::string::npos);
}

TEST(Config, RangesAreValidated) {
  const auto p = problems_of(R"(
[earth]
dut1_s = 0.9
xp_arcsec = 1.5
bpn_node_interval_s = 0
[estimator]
outlier_gate_arcsec = 0
windows_s = [600, -1, 600]
earth_rate_tolerance = 1.5
[acquisition]
baud = 115201
poll_interval_s = -0.5
reply_timeout_s = 0
[daemon]
state_dir = ""
fsync_interval_s = 0
max_request_bytes = 10
client_queue_bytes = 4096
client_idle_timeout_s = -1
[session]
new_night_after_gap_s = -1
[clock]
check_interval_s = 0
max_error_s = 0
[spec]
boresight_1sigma_arcsec = -55
)");
  for (const char* key :
       {"earth.dut1_s", "earth.xp_arcsec", "earth.bpn_node_interval_s",
        "estimator.outlier_gate_arcsec", "estimator.earth_rate_tolerance", "acquisition.baud",
        "acquisition.poll_interval_s", "acquisition.reply_timeout_s", "daemon.state_dir",
        "daemon.fsync_interval_s", "daemon.max_request_bytes", "daemon.client_queue_bytes",
        "daemon.client_idle_timeout_s", "session.new_night_after_gap_s", "clock.check_interval_s",
        "clock.max_error_s", "spec.boresight_1sigma_arcsec"}) {
    EXPECT_TRUE(any_contains(p, std::string(key) + ":")) << key;
  }
  EXPECT_TRUE(any_contains(p, "estimator.windows_s", "element 2 must be > 0"));
  EXPECT_TRUE(any_contains(p, "estimator.windows_s", "listed twice"));
  EXPECT_TRUE(any_contains(p, "earth.dut1_s", "|dut1| < 0.9"));
  EXPECT_TRUE(any_contains(p, "acquisition.baud", "standard rate"));
  EXPECT_EQ(p.size(), 19u);
}

// Issue 21: 1e-9 s spun a core at 100 %, 1e300 s never fired (or overflowed the clock) and
// client_idle_timeout_s = 1e300 failed later "limits must be positive" without the key.
TEST(Config, EveryIntervalIsRangeCheckedBothWaysWithItsKeyNamed) {
  const char* keys[][2] = {
      {"acquisition", "poll_interval_s"},   {"acquisition", "reply_timeout_s"},
      {"acquisition", "silence_warning_s"}, {"daemon", "fsync_interval_s"},
      {"daemon", "stats_interval_s"},       {"daemon", "client_idle_timeout_s"},
      {"clock", "check_interval_s"},        {"clock", "max_error_s"}};
  for (const char* value : {"1e-9", "1e300"}) {
    for (const auto& k : keys) {
      const std::string key = std::string(k[0]) + "." + k[1];
      if (key == "clock.max_error_s" && std::string(value) == "1e-9") continue;  // a threshold
      SCOPED_TRACE(key + " = " + value);
      const auto p =
          problems_of("[" + std::string(k[0]) + "]\n" + k[1] + " = " + std::string(value) + "\n");
      ASSERT_EQ(p.size(), 1u);
      EXPECT_TRUE(any_contains(p, key + ": must be ")) << p[0];
      EXPECT_TRUE(any_contains(p, key, std::string(value) == "1e-9" ? "e-09)" : "e+300)")) << p[0];
    }
  }
  const auto w = problems_of("[estimator]\nwindows_s = [600, 1e300]\n");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_TRUE(any_contains(w, "estimator.windows_s", "element 2 must be > 0 and at most 1e7 s"));
  const auto q = problems_of("[daemon]\nclient_queue_bytes = 2147483647\n");
  ASSERT_EQ(q.size(), 1u);
  EXPECT_TRUE(any_contains(q, "daemon.client_queue_bytes", "must be between 65536 and")) << q[0];
  // The edges themselves are accepted.
  EXPECT_NO_THROW(load_config_string(
      "[acquisition]\npoll_interval_s = 0.01\n[daemon]\nclient_idle_timeout_s = 604800\n",
      "edges.toml"));
}

TEST(Config, AllProblemsAtOnceOnePerLineWithPositions) {
  const std::string text =
      "[estimator]\n"               // 1
      "outlier_gate_arcsec = -1\n"  // 2
      "colour = \"red\"\n"          // 3
      "[protocol]\n"                // 4
      "host_address = 0x0E\n"       // 5: same as tracker_address
      "[acquisition]\n"             // 6
      "baud = \"fast\"\n";          // 7
  try {
    load_config_string(text, "site.toml");
    FAIL() << "loaded";
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.problems().size(), 4u);
    EXPECT_EQ(e.problems()[0],
              "site.toml:2:23: estimator.outlier_gate_arcsec: must be > 0 (got -1)");
    EXPECT_EQ(e.problems()[1], "site.toml:3:10: estimator.colour: unknown key");
    EXPECT_EQ(e.problems()[2],
              "site.toml:5:16: protocol.host_address: must differ from protocol.tracker_address "
              "(both 14)");
    EXPECT_EQ(e.problems()[3], "site.toml:7:8: acquisition.baud: must be an integer, not a string");
    // what() is the same list, one problem per line.
    const std::string what = e.what();
    EXPECT_EQ(std::count(what.begin(), what.end(), '\n'), 3);
    for (const auto& p : e.problems()) EXPECT_NE(what.find(p), std::string::npos);
  }
}

TEST(Config, SyntaxErrorNamesTheLine) {
  const auto p = problems_of("[earth]\ndut1_s = = 0.1\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].rfind("test.toml:2:", 0), 0u) << p[0];
  EXPECT_NE(p[0].find("TOML syntax error"), std::string::npos);
}

TEST(Config, MissingFileIsAConfigError) {
  try {
    load_config_file("/nonexistent/nightsky.toml");
    FAIL() << "loaded";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/nightsky.toml: cannot read"),
              std::string::npos);
  }
}

TEST(Config, ValidateAfterFlagsListsEveryProblem) {
  Config c;
  c.acquisition.baud = 12345;         // e.g. from --baud
  c.acquisition.poll_interval_s = 0;  // from --poll-interval
  c.daemon.socket = std::string(200, 's');
  c.estimator.windows_s.clear();
  try {
    validate_config(c);
    FAIL() << "validated";
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.problems().size(), 4u);
    const auto& p = e.problems();
    EXPECT_TRUE(any_contains(p, "acquisition.baud: must be a standard rate"));
    EXPECT_TRUE(any_contains(p, "acquisition.poll_interval_s: must be between 0.01 and 3600 s"));
    EXPECT_TRUE(any_contains(p, "daemon.socket: must be at most 107 bytes"));
    EXPECT_TRUE(any_contains(p, "estimator.windows_s: must list at least one window"));
  }
}

TEST(Config, AberrationModeNames) {
  EXPECT_EQ(parse_aberration_mode("annual"), AberrationMode::annual);
  EXPECT_EQ(parse_aberration_mode("none"), AberrationMode::none);
  EXPECT_FALSE(parse_aberration_mode("Annual"));
  EXPECT_EQ(to_string(AberrationMode::annual), "annual");
  EXPECT_EQ(to_string(AberrationMode::none), "none");
  for (auto m : {AberrationMode::annual, AberrationMode::none}) {
    EXPECT_EQ(parse_aberration_mode(to_string(m)), m);
  }
}

// The record nightskyd writes into every capture reads back to the same configuration, every key
// (defaults, and a configuration in which every key differs), with doubles bit for bit.
TEST(Config, ToTomlReadsBackToTheSameConfiguration) {
  expect_same(load_config_string(to_toml(Config{}), "defaults"), Config{});
  const Config c = all_changed();
  const std::string text = to_toml(c);
  expect_same(load_config_string(text, "all-changed"), c);
  Config odd = c;
  odd.earth.dut1_s = 1.0 / 3.0;  // needs all 17 digits
  odd.estimator.windows_s = {0.1, 1e-3, 86400.0};
  odd.acquisition.device = "/dev/serial/by-id/usb-\"quoted\" name\twith tab";
  expect_same(load_config_string(to_toml(odd), "odd"), odd);
  EXPECT_TRUE(config_differences(load_config_string(to_toml(odd), "odd"), odd).empty());
}

TEST(Config, DifferencesNameEveryChangedKey) {
  EXPECT_TRUE(config_differences(Config{}, Config{}).empty());
  Config b;
  b.estimator.outlier_gate_arcsec = 250.0;
  b.clock.require_sync = false;
  b.estimator.windows_s = {600.0};
  EXPECT_EQ(config_differences(Config{}, b),
            (std::vector<std::string>{"estimator.outlier_gate_arcsec", "estimator.windows_s",
                                      "clock.require_sync"}));
  // Every key of all_changed() differs from its default: one name per key with a default.
  EXPECT_EQ(config_differences(Config{}, all_changed()).size(), 51u);
}

TEST(Config, TheDuskRuleIsOffByDefaultAndNeedsTheSite) {
  EXPECT_FALSE(Config{}.session.new_night_at_sun_altitude_deg);
  EXPECT_FALSE(Config{}.site.latitude_deg);
  EXPECT_FALSE(Config{}.site.longitude_deg);
  const Config c = load_config_string(
      "[session]\nnew_night_at_sun_altitude_deg = -6\n[site]\nlatitude_deg = 35.7\n"
      "longitude_deg = 51.4\n",
      "dusk.toml");
  ASSERT_TRUE(c.session.new_night_at_sun_altitude_deg);
  EXPECT_EQ(*c.session.new_night_at_sun_altitude_deg, -6.0);
  EXPECT_EQ(c.site.latitude_deg, 35.7);
  EXPECT_EQ(c.site.longitude_deg, 51.4);
  // Recorded and read back (a capture's config event), and absent stays absent.
  expect_same(load_config_string(to_toml(c), "rec"), c);
  EXPECT_EQ(to_toml(Config{}).find("new_night_at_sun_altitude_deg"), std::string::npos);
  EXPECT_EQ(to_toml(Config{}).find("latitude_deg"), std::string::npos);
  EXPECT_EQ(config_differences(Config{}, c),
            (std::vector<std::string>{"session.new_night_at_sun_altitude_deg", "site.latitude_deg",
                                      "site.longitude_deg"}));
  // The site alone is fine (nothing reads it).
  EXPECT_NO_THROW(load_config_string("[site]\nlatitude_deg = -33.9\nlongitude_deg = 151.2\n", "s"));

  // Errors name the key.
  auto p = problems_of("[session]\nnew_night_at_sun_altitude_deg = -6\n");
  EXPECT_TRUE(any_contains(p, "site.latitude_deg", "must be set when"));
  EXPECT_TRUE(any_contains(p, "site.longitude_deg", "must be set when"));
  p = problems_of(
      "[session]\nnew_night_at_sun_altitude_deg = -19\n[site]\nlatitude_deg = 0\nlongitude_deg = "
      "0\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_TRUE(any_contains(
      p, "test.toml:2:", "session.new_night_at_sun_altitude_deg: must be between -18 and +5 deg"))
      << p[0];
  EXPECT_TRUE(any_contains(p, "got -19"));
  EXPECT_EQ(problems_of("[session]\nnew_night_at_sun_altitude_deg = 5.5\n[site]\nlatitude_deg = "
                        "0\nlongitude_deg = 0\n")
                .size(),
            1u);
  p = problems_of("[site]\nlatitude_deg = 91\nlongitude_deg = -181\n");
  EXPECT_TRUE(any_contains(p, "site.latitude_deg", "between -90 and 90"));
  EXPECT_TRUE(any_contains(p, "site.longitude_deg", "between -180 and 360"));
  p = problems_of("[session]\nnew_night_at_sun_altitude_deg = \"dusk\"\n");
  EXPECT_TRUE(any_contains(p, "session.new_night_at_sun_altitude_deg", "must be a number"));
  // The ends of the range are allowed.
  for (const char* h : {"-18", "5", "0"}) {
    EXPECT_NO_THROW(load_config_string(std::string("[session]\nnew_night_at_sun_altitude_deg = ") +
                                           h + "\n[site]\nlatitude_deg = 0\nlongitude_deg = 0\n",
                                       "ends"))
        << h;
  }
}

}  // namespace
}  // namespace nightsky
