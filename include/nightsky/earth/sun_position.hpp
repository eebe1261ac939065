// The Sun's direction and its altitude above a site's horizon, for deciding when a night begins
// ([session] new_night_at_sun_altitude_deg, docs/method.md section "nights"). Accuracy wanted:
// 0.05 deg (the Sun moves 0.05 deg in altitude in ~12 s at dusk); obtained: < 0.003 deg (the
// parallax left out, below).
//
//   s_gcrs   the geocentric direction of the Sun: minus the Earth's heliocentric position
//            (eraEpv00, BCRS axes = GCRS axes to < 1 mas), with annual aberration applied
//            (eraAb, <= 20.5"). Light time (the Sun moves 0.02" in 8.3 min as seen from the
//            Earth, beyond what aberration accounts for) and light deflection (zero in the Sun's
//            own direction) are left out.
//   s_itrs = C_itrs_gcrs * s_gcrs   (earth_orientation.hpp: IAU 2006/2000A, ERA, polar motion)
//   up     = (cos phi cos lambda, cos phi sin lambda, sin phi)   the geodetic vertical
//   altitude = asin(up . s_itrs)    geocentric: the Sun's diurnal parallax (<= 8.8") and the
//            diurnal aberration (<= 0.3") are left out; no refraction (the altitude of the
//            geometric direction: -0.833 deg is the usual "sunset" with refraction and the
//            Sun's semi-diameter).
// Against eraAtco13 (refraction off: phpa = 0; it takes the Sun at infinity, so it has no
// parallax either) the altitude agrees to < 1" (0.37" measured: the diurnal aberration),
// tests/unit/earth/sun_position_test.cpp.
#pragma once

#include "nightsky/earth/layer.hpp"

#include <cstdint>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/earth/earth_config.hpp"
#include "nightsky/earth/earth_orientation.hpp"

namespace nightsky {

class SunPosition {
 public:
  explicit SunPosition(const EarthConfig& cfg = {});

  /// The apparent geocentric direction of the Sun (unit, GCRS) at t.
  Vec3 direction_gcrs(UtcNs t) const;
  /// The Sun's altitude above the geodetic horizon of (latitude, longitude), rad, at t. Uses
  /// EarthOrientation's cached path: queries are expected roughly in time order (not
  /// thread-safe).
  double altitude_rad(UtcNs t, double latitude_rad, double longitude_rad);

  /// Number of altitude_rad() calls (for benchmarks and tests).
  std::uint64_t evaluations() const { return evaluations_; }

 private:
  EarthOrientation eo_;
  std::uint64_t evaluations_ = 0;
};

}  // namespace nightsky
