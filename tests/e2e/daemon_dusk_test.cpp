// nightskyd's dusk rule ([session] new_night_at_sun_altitude_deg) end to end. The daemon tags
// samples with the real clock, so the Sun is made to set between two runs of the daemon on one
// session: the first run records a few samples and stops; the site is chosen (on the equator,
// at the longitude where the Sun is now about 5 deg below the horizon and setting) and the
// altitude set to the Sun's altitude 1.5 s after the first run's last sample; the second run
// resumes the session, and its first usable sample, after that dusk and a few seconds after the
// previous sample (no gap), starts a new night. The new night's capture holds its own PING reply:
// its stats and a replay of its capture alone name the tracker.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "nightsky/core/time.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/earth/sun_position.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

namespace fs = std::filesystem;

UtcNs now_utc() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return UtcNs{ts.tv_sec * kNsPerSecond + ts.tv_nsec};
}

double altitude_deg(UtcNs t, double lon_deg) {
  SunPosition sun;
  return sun.altitude_rad(t, 0.0, lon_deg * kRadPerDeg) / kRadPerDeg;
}

TEST(DaemonDusk, TheFirstSampleAfterTheSunSetThroughTheAltitudeStartsANewNight) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 1.0);
  ASSERT_TRUE(rig.start_sim({"--seed", "21"}));
  ASSERT_TRUE(rig.start_daemon());
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 10; }, 60s)) << rig.daemon_log();
  const std::string first = current_target(rig.state);
  ASSERT_FALSE(first.empty());
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0);
  const nlohmann::json first_stats = parse_or_null(read_file(first + "/stats.json"));
  ASSERT_TRUE(first_stats["last_utc"].is_string());
  const auto last = parse_utc_iso(first_stats["last_utc"].get<std::string>());
  ASSERT_TRUE(last);

  // The site: the equator, where the Sun is now 4 to 6 deg below the horizon and setting
  // (it goes down by ~0.25 deg a minute there).
  const UtcNs t0 = now_utc();
  std::optional<double> lon;
  for (double l = -180.0; l < 180.0 && !lon; l += 0.25) {
    const double a = altitude_deg(t0, l);
    if (a < -4.0 && a > -6.0 && altitude_deg(UtcNs{t0.ns + 60 * kNsPerSecond}, l) < a) lon = l;
  }
  ASSERT_TRUE(lon);
  // Dusk 1.5 s after the last sample: the restarted daemon's samples come after it (waited for).
  const UtcNs dusk{last->ns + 1'500'000'000};
  const double h = altitude_deg(dusk, *lon);
  ASSERT_TRUE(wait_until([&] { return now_utc().ns > last->ns + 3 * kNsPerSecond; }, 10s));
  ASSERT_GT(altitude_deg(*last, *lon), h);
  ASSERT_LT(altitude_deg(now_utc(), *lon), h);
  std::ostringstream extra;
  extra.precision(17);
  extra << "[session]\nnew_night_at_sun_altitude_deg = " << h << "\n[site]\nlatitude_deg = 0.0\n"
        << "longitude_deg = " << *lon << "\n";
  rig.write_config(0.1, 1.0, 1.0, extra.str());

  rig.daemon.reset();
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(
      wait_until([&] { return rig.daemon_log().find("new night:") != std::string::npos; }, 60s))
      << rig.daemon_log();
  const std::string log = rig.daemon_log();
  EXPECT_NE(log.find("resumed session " + first), std::string::npos) << log;
  EXPECT_NE(log.find("the Sun set through"), std::string::npos) << log;
  // The crossing the daemon found is the one put there (the grid's interpolation: < 1 s).
  const auto at = log.find("deg at ", log.find("the Sun set through"));
  ASSERT_NE(at, std::string::npos);
  const auto found = parse_utc_iso(log.substr(at + 7, 24));
  ASSERT_TRUE(found) << log.substr(at + 7, 24);
  EXPECT_LT(std::abs(seconds_between(dusk, *found)), 1.0) << format_utc_iso(*found);
  ASSERT_TRUE(wait_until([&] { return current_target(rig.state) != first; }, 10s));
  const std::string second = current_target(rig.state);

  // The new night names the tracker (its own PING), and only one night began.
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = rig.request("stats");
        return s && (*s)["daemon"]["session"] == second && (*s)["samples"]["accepted"] > 5 &&
               !(*s)["tracker"]["ident"].get<std::string>().empty();
      },
      60s))
      << rig.daemon_log();
  const auto stats = rig.request("stats");
  ASSERT_TRUE(stats);
  const auto first_t = parse_utc_iso((*stats)["first_utc"].get<std::string>());
  ASSERT_TRUE(first_t);
  EXPECT_GT(*first_t, dusk);
  EXPECT_LT(seconds_between(*last, *first_t), 10800.0);  // not the gap rule
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0);
  EXPECT_EQ(rig.daemon_log().find("new night:"), rig.daemon_log().rfind("new night:"));

  const nlohmann::json replayed =
      parse_or_null(run_capture(bin("nightsky-replay") + " --json " + second + " 2>/dev/null"));
  ASSERT_TRUE(replayed.is_object());
  EXPECT_EQ(replayed["tracker"]["ident"], (*stats)["tracker"]["ident"]);
  EXPECT_FALSE(replayed["tracker"]["ident"].get<std::string>().empty());
  EXPECT_EQ(parse_or_null(read_file(second + "/stats.json"))["tracker"]["ident"],
            replayed["tracker"]["ident"]);
}

}  // namespace
}  // namespace nightsky::test
