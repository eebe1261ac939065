// Tier 1: the Sun's altitude against ERFA's eraAtco13 (refraction off) and against the published
// solstice geometry: at the June (December) solstice the Sun's declination is +(-) the true
// obliquity of the ecliptic (IAU 2006 eraObl06 + IAU 2000A nutation eraNut06a), so its highest
// altitude that day at geodetic latitude phi is 90 - |phi - decl| (e.g. Greenwich, 51.4778 N:
// 61.96 deg on 2026-06-21).
#include "nightsky/earth/sun_position.hpp"

#include <gtest/gtest.h>

#include <erfa.h>

#include <algorithm>
#include <cmath>

#include "nightsky/core/units.hpp"
#include "support/sun_reference.hpp"

namespace nightsky {
namespace {

constexpr std::int64_t kS = kNsPerSecond;

double altitude_deg(SunPosition& sun, UtcNs t, double lat_deg, double lon_deg) {
  return sun.altitude_rad(t, lat_deg * kRadPerDeg, lon_deg * kRadPerDeg) / kRadPerDeg;
}

/// The true obliquity of the ecliptic at t (TT ~ UTC + 69 s is close enough for 0.1"), deg.
double true_obliquity_deg(UtcNs t) {
  const JulianDate tt = TimeScales().tt(t);
  double dpsi = 0.0, deps = 0.0;
  eraNut06a(tt.jd1, tt.jd2, &dpsi, &deps);
  return (eraObl06(tt.jd1, tt.jd2) + deps) / kRadPerDeg;
}

/// The highest altitude in [from, from + span] at 10 s steps.
double highest_deg(SunPosition& sun, UtcNs from, std::int64_t span_s, double lat, double lon) {
  double best = -90.0;
  for (std::int64_t s = 0; s <= span_s; s += 10)
    best = std::max(best, altitude_deg(sun, UtcNs{from.ns + s * kS}, lat, lon));
  return best;
}

TEST(SunPosition, NoonAltitudeAtTheJuneSolsticeIs90MinusLatitudeMinusObliquity) {
  // 2026-06-21 (solstice 08:24 UTC), Greenwich; local noon ~12:02 UTC: 11:45 to 12:15.
  const UtcNs from{1'782'042'300LL * kS};
  const double lat = 51.4778, lon = 0.0;
  const double eps = true_obliquity_deg(UtcNs{from.ns + 900 * kS});
  EXPECT_NEAR(eps, 23.438, 0.001);  // 23.4358 mean (IAU 2006) + 7.6" nutation in obliquity
  SunPosition sun;
  const double want = 90.0 - (lat - eps);
  // Measured: -0.5" (parallax 8.8" x sin(28 deg) is left out, as is the Sun's ecliptic latitude).
  EXPECT_NEAR(highest_deg(sun, from, 1800, lat, lon), want, 0.001) << "want " << want;
}

TEST(SunPosition, NoonAltitudeAtTheDecemberSolsticeInTheSouth) {
  // 2026-12-21 (solstice 20:50 UTC); local noon at 132.5 W is ~20:48 UTC: 20:00 to 21:40.
  const UtcNs from{1'797'883'200LL * kS};
  const double lat = -45.0, lon = -132.5;
  const double decl = -true_obliquity_deg(UtcNs{from.ns + 3000 * kS});
  SunPosition sun;
  const double want = 90.0 - std::abs(lat - decl);                                      // 68.44
  EXPECT_NEAR(highest_deg(sun, from, 6000, lat, lon), want, 0.001) << "want " << want;  // -0.8"
}

TEST(SunPosition, AgreesWithEraAtco13WithoutRefractionToOneArcsecond) {
  // Dates across 2026 and sites across the globe, every 37 min over a day (all altitudes).
  struct Site {
    double lat, lon;
  };
  const Site sites[] = {
      {35.7, 51.4}, {51.4778, 0.0}, {-33.87, 151.21}, {69.65, 18.96}, {0.0, -80.0}};
  const std::int64_t days[] = {1'773'964'800LL, 1'782'042'300LL, 1'788'220'800LL, 1'797'552'000LL};
  double worst_deg = 0.0;
  int n = 0;
  for (const Site& site : sites) {
    for (const std::int64_t d : days) {
      SunPosition sun;
      for (std::int64_t s = 0; s < 86400; s += 37 * 60) {
        const UtcNs t{(d + s) * kS};
        const double ours = altitude_deg(sun, t, site.lat, site.lon);
        const double ref = test::atco13_sun_altitude_deg(t, site.lat, site.lon);
        ASSERT_TRUE(std::isfinite(ref));
        worst_deg = std::max(worst_deg, std::abs(ours - ref));
        ++n;
      }
    }
  }
  EXPECT_EQ(n, 5 * 4 * 39);
  // What differs is the diurnal aberration (<= 0.3"), which eraAtco13 applies: measured 0.37".
  // (eraAtco13 takes the Sun at infinity, so neither has its 8.8" parallax.) The 0.05 deg wanted
  // is 180".
  EXPECT_LT(worst_deg * 3600.0, 1.0) << worst_deg * 3600.0 << " arcsec";
}

TEST(SunPosition, Dut1AndPolarMotionAreUsed) {
  // DUT1 of 0.5 s turns the Earth by 7.5": the altitude changes by up to that much.
  const UtcNs t{(1'797'552'000LL + 13 * 3600) * kS};
  SunPosition a(EarthConfig{0.0, 0.0, 0.0, 600.0});
  SunPosition b(EarthConfig{0.5, 0.0, 0.0, 600.0});
  const double d_arcsec =
      std::abs(altitude_deg(a, t, 35.7, 51.4) - altitude_deg(b, t, 35.7, 51.4)) * 3600.0;
  EXPECT_GT(d_arcsec, 1.0);
  EXPECT_LT(d_arcsec, 7.6);
  EXPECT_NEAR(altitude_deg(b, t, 35.7, 51.4), test::atco13_sun_altitude_deg(t, 35.7, 51.4, 0.5),
              10.0 / 3600.0);
  EXPECT_EQ(a.evaluations(), 1u);
}

}  // namespace
}  // namespace nightsky
