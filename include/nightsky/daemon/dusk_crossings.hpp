// When the Sun sets through an altitude ([session] new_night_at_sun_altitude_deg): the
// descending crossings of the Sun's altitude (earth/sun_position.hpp) through h at the site.
//
// The Sun's altitude is evaluated on a fixed grid, every kGridNs (60 s) since the POSIX epoch (so
// the answer does not depend on which samples asked: live == a test's chosen time tags), never per
// sample: a grid cell [g_k, g_k+1] holds a descending crossing when alt(g_k) > h >= alt(g_k+1),
// at the time where the linear interpolation between the two is h. Over 60 s the altitude departs
// from a straight line by < 1" (its second derivative is <= Omega^2 = 5e-9 rad/s^2), so the
// crossing time is as good as the altitude (< 1 s at dusk). A dip below h and back within one cell
// (the Sun grazing h at its lowest or highest point, at polar latitudes only) is not seen.
//
// Cost: one Sun evaluation per 60 s of time asked about (each grid point once, in time order);
// a query in an already evaluated cell is a few comparisons.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <deque>
#include <optional>

#include "nightsky/core/time.hpp"
#include "nightsky/earth/earth_config.hpp"
#include "nightsky/earth/sun_position.hpp"

namespace nightsky {

class DuskCrossings {
 public:
  static constexpr std::int64_t kGridNs = 60 * kNsPerSecond;
  /// A query spanning more than this many cells is searched over its last kMaxCells only (a
  /// resumed session weeks old, a clock step of years, must not stall the daemon): 8 days,
  /// 11,520 Sun evaluations (their cost: docs/performance.md, the dusk rule). Outside the polar
  /// circles the Sun sets every day, so a gap that long holds a dusk in its last 8 days anyway.
  static constexpr std::int64_t kMaxCells = 8 * 1440;

  DuskCrossings(double altitude_deg, double latitude_deg, double longitude_deg,
                const EarthConfig& earth);

  /// The first descending crossing t_c with after < t_c <= until; nullopt: none.
  std::optional<UtcNs> first_in(UtcNs after, UtcNs until);

  /// The Sun's altitude at t (not on the grid), deg: for messages and tests.
  double sun_altitude_deg(UtcNs t);
  double altitude_deg() const { return altitude_deg_; }
  /// Sun evaluations so far (grid points and sun_altitude_deg calls).
  std::uint64_t evaluations() const { return sun_.evaluations(); }

 private:
  double grid_altitude_rad(std::int64_t k);

  SunPosition sun_;
  double altitude_deg_;
  double h_rad_;
  double latitude_rad_;
  double longitude_rad_;
  // The cells [k_lo_, k_hi_) have been searched; alt_hi_rad_ is the altitude at grid point k_hi_;
  // crossings_ are the descending crossings found in them, in time order.
  bool scanned_ = false;
  std::int64_t k_lo_ = 0;
  std::int64_t k_hi_ = 0;
  double alt_hi_rad_ = 0.0;
  std::deque<UtcNs> crossings_;
};

}  // namespace nightsky
