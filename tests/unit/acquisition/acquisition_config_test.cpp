#include "nightsky/acquisition/acquisition_config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace nightsky {
namespace {

using Problems = std::vector<std::pair<std::string, std::string>>;

struct Settings {
  AcquisitionConfig acquisition;
  DaemonConfig daemon;
  SessionConfig session;
  SiteConfig site;
};

Problems problems_in(const Settings& s) {
  Problems out;
  check_acquisition_ranges(s.acquisition, s.daemon, s.session, s.site,
                           [&](std::string key, std::string message) {
                             out.emplace_back(std::move(key), std::move(message));
                           });
  return out;
}

std::vector<std::string> keys_of(const Problems& p) {
  std::vector<std::string> keys;
  for (const auto& [k, m] : p) keys.push_back(k);
  return keys;
}

TEST(AcquisitionRanges, TheDefaultsAreInRange) {
  EXPECT_TRUE(problems_in(Settings{}).empty());
}

TEST(AcquisitionRanges, EachLimitIsInclusiveAndTheFirstValueBeyondItIsOneProblem) {
  // Both ends of every interval in seconds: the bound itself passes, the next double past it
  // fails, and the message quotes the bounds as written and the value to 17 digits.
  const double below = std::nextafter(0.01, 0.0);
  Settings s;
  s.acquisition.poll_interval_s = 0.01;
  s.acquisition.reply_timeout_s = 60.0;
  s.daemon.client_idle_timeout_s = 604800.0;
  EXPECT_TRUE(problems_in(s).empty());
  s.acquisition.poll_interval_s = below;
  s.acquisition.reply_timeout_s = std::nextafter(60.0, 100.0);
  const Problems p = problems_in(s);
  ASSERT_EQ(p.size(), 2U);
  EXPECT_EQ(p[0].first, "acquisition.poll_interval_s");
  EXPECT_EQ(p[0].second, "must be between 0.01 and 3600 s (got " + setting_number(below) + ")");
  EXPECT_EQ(p[1].first, "acquisition.reply_timeout_s");
  EXPECT_EQ(p[1].second, "must be between 0.001 and 60 s (got 60.000000000000007)");
}

TEST(AcquisitionRanges, NotANumberIsOutOfEveryRange) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Settings s;
  s.acquisition.silence_warning_s = nan;
  s.daemon.stats_interval_s = nan;
  s.daemon.mark_rate_hz = nan;
  s.session.new_night_after_gap_s = nan;
  EXPECT_EQ(keys_of(problems_in(s)),
            (std::vector<std::string>{"acquisition.silence_warning_s", "daemon.stats_interval_s",
                                      "daemon.mark_rate_hz", "session.new_night_after_gap_s"}));
}

TEST(AcquisitionRanges, ANonStandardBaudRateNamesTheRatesATtyAccepts) {
  Settings s;
  s.acquisition.baud = 115201;
  const Problems p = problems_in(s);
  ASSERT_EQ(p.size(), 1U);
  EXPECT_EQ(p[0].first, "acquisition.baud");
  EXPECT_NE(p[0].second.find("must be a standard rate (1200, 2400, "), std::string::npos);
  EXPECT_NE(p[0].second.find(", 4000000; got 115201)"), std::string::npos);
  for (int ok : {9600, 115200, 921600, 4000000}) {
    s.acquisition.baud = ok;
    EXPECT_TRUE(problems_in(s).empty()) << ok;
  }
}

TEST(AcquisitionRanges, TheSocketPathFitsSockaddrUn) {
  Settings s;
  s.daemon.socket = "/" + std::string(106, 's');  // 107 bytes and the NUL: sun_path's 108
  EXPECT_TRUE(problems_in(s).empty());
  s.daemon.socket += "s";
  const Problems p = problems_in(s);
  ASSERT_EQ(p.size(), 1U);
  EXPECT_EQ(p[0].first, "daemon.socket");
  EXPECT_EQ(p[0].second, "must be at most 107 bytes (a Unix socket path limit; got 108)");
}

TEST(AcquisitionRanges, ClientLimitsAndMarkBudgetsAreBounded) {
  Settings s;
  s.daemon.state_dir.clear();
  s.daemon.max_clients = 0;
  s.daemon.max_request_bytes = 63;
  s.daemon.client_queue_bytes = 64 * 1024 - 1;
  s.daemon.mark_burst = 0.5;
  s.daemon.max_marks_per_session = 10'000'001;
  const Problems p = problems_in(s);
  EXPECT_EQ(keys_of(p),
            (std::vector<std::string>{"daemon.state_dir", "daemon.max_clients",
                                      "daemon.max_request_bytes", "daemon.client_queue_bytes",
                                      "daemon.mark_burst", "daemon.max_marks_per_session"}));
  EXPECT_EQ(p[4].second, "must be between 1 and 1000000 marks (got 0.5)");
  s = Settings{};
  s.daemon.max_clients = 1024;
  s.daemon.max_request_bytes = 1U << 20;
  s.daemon.client_queue_bytes = std::size_t{1} << 30;
  s.daemon.max_marks_per_session = 1;
  EXPECT_TRUE(problems_in(s).empty());
}

TEST(AcquisitionRanges, TheDuskRuleNeedsTheSiteAndAnAltitudeOfDusk) {
  Settings s;
  s.session.new_night_at_sun_altitude_deg = -6.0;
  EXPECT_EQ(keys_of(problems_in(s)),
            (std::vector<std::string>{"site.latitude_deg", "site.longitude_deg"}));
  s.site.latitude_deg = 35.7;
  s.site.longitude_deg = 51.4;
  EXPECT_TRUE(problems_in(s).empty());
  for (double ok : {-18.0, 5.0}) {
    s.session.new_night_at_sun_altitude_deg = ok;
    EXPECT_TRUE(problems_in(s).empty()) << ok;
  }
  s.session.new_night_at_sun_altitude_deg = -18.5;
  const Problems p = problems_in(s);
  ASSERT_EQ(p.size(), 1U);
  EXPECT_EQ(p[0].second, "must be between -18 and +5 deg (the Sun's altitude at dusk; got -18.5)");
  // Without the dusk rule the site is not needed, and a gap of 0 means never.
  s = Settings{};
  s.session.new_night_after_gap_s = 0.0;
  EXPECT_TRUE(problems_in(s).empty());
  s.session.new_night_after_gap_s = -1.0;
  EXPECT_EQ(keys_of(problems_in(s)), (std::vector<std::string>{"session.new_night_after_gap_s"}));
}

TEST(SettingNumber, ReadsBackAsTheSameDouble) {
  for (double v : {0.1, 1.0 / 3.0, 1e-300, 6.02214076e23, -18.5, 10800.0}) {
    EXPECT_EQ(std::stod(setting_number(v)), v) << setting_number(v);
  }
  EXPECT_EQ(setting_number(0.1), "0.10000000000000001");
  EXPECT_EQ(setting_number(10800.0), "10800");
}

}  // namespace
}  // namespace nightsky
