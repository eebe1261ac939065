#include "nightsky/daemon/dusk_crossings.hpp"

#include <algorithm>
#include <cmath>

#include "nightsky/core/floor_div.hpp"
#include "nightsky/core/units.hpp"

namespace nightsky {

DuskCrossings::DuskCrossings(double altitude_deg, double latitude_deg, double longitude_deg,
                             const EarthConfig& earth)
    : sun_(earth),
      altitude_deg_(altitude_deg),
      h_rad_(altitude_deg * kRadPerDeg),
      latitude_rad_(latitude_deg * kRadPerDeg),
      longitude_rad_(longitude_deg * kRadPerDeg) {}

double DuskCrossings::grid_altitude_rad(std::int64_t k) {
  return sun_.altitude_rad(UtcNs{k * kGridNs}, latitude_rad_, longitude_rad_);
}

double DuskCrossings::sun_altitude_deg(UtcNs t) {
  return sun_.altitude_rad(t, latitude_rad_, longitude_rad_) / kRadPerDeg;
}

std::optional<UtcNs> DuskCrossings::first_in(UtcNs after, UtcNs until) {
  if (until <= after) return std::nullopt;
  // Cell k covers (g_k, g_k+1]: the cells from the one holding `after` to the one holding `until`.
  std::int64_t ka = floor_div(after.ns, kGridNs);
  const std::int64_t kb = floor_div(until.ns - 1, kGridNs) + 1;  // first grid point >= until
  if (kb - ka > kMaxCells) ka = kb - kMaxCells;
  if (!scanned_ || ka < k_lo_ || ka > k_hi_) {
    scanned_ = true;
    k_lo_ = k_hi_ = ka;
    alt_hi_rad_ = grid_altitude_rad(ka);
    crossings_.clear();
  }
  // Cells before ka are never asked about again unless the time tags step back (then rescanned).
  k_lo_ = ka;
  while (!crossings_.empty() && crossings_.front().ns <= k_lo_ * kGridNs) crossings_.pop_front();
  while (k_hi_ < kb) {
    const double a = alt_hi_rad_;
    const double b = grid_altitude_rad(k_hi_ + 1);
    if (a > h_rad_ && b <= h_rad_) {
      const double f = (a - h_rad_) / (a - b);  // in (0, 1]
      std::int64_t dt = static_cast<std::int64_t>(std::llround(f * static_cast<double>(kGridNs)));
      dt = std::clamp<std::int64_t>(dt, 1, kGridNs);
      crossings_.push_back(UtcNs{k_hi_ * kGridNs + dt});
    }
    ++k_hi_;
    alt_hi_rad_ = b;
  }
  for (const UtcNs c : crossings_) {
    if (c > until) break;
    if (c > after) return c;
  }
  return std::nullopt;
}

}  // namespace nightsky
