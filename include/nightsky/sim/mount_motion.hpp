// The motion common to a mount carrying several simulated trackers (mount_model.hpp,
// docs/method.md section 11): a small rotation c(t) of the whole plate relative to ITRS, given in
// the site's east/north/up axes: a thermal tilt (a sinusoid about east, one in quadrature about
// north, and one about up) plus a random walk per axis (steps every walk_step_s, linear in
// between). The same path for every tracker for one seed.
#pragma once

#include "nightsky/sim/layer.hpp"

#include <cstdint>
#include <random>
#include <vector>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/time.hpp"

namespace nightsky::sim {

struct MountMotionConfig {
  Vec3 tilt_arcsec{3.0, 2.0, 0.0};  ///< amplitude about east, north (in quadrature), up
  double tilt_period_s = 6.0 * 3600.0;
  double walk_arcsec_per_sqrt_h = 1.0;  ///< random walk per ENU axis; 0: none
  double walk_step_s = 1.0;
  std::uint64_t seed = 1;
  UtcNs epoch;  ///< t = 0 of the motion (the night's start)
};

/// c(t), deterministic for a seed; queries in (roughly) increasing time are O(1).
class MountMotion {
 public:
  /// C_enu_itrs: the site's east, north, up axes (rows) in ITRS (site_C_enu_itrs).
  MountMotion(const MountMotionConfig& cfg, const Mat3& C_enu_itrs);
  /// The common rotation at true instant t, ITRS axes, rad.
  Vec3 rotation_itrs_rad(UtcNs t);
  /// The same in east/north/up axes, rad.
  Vec3 rotation_enu_rad(UtcNs t);
  const Mat3& C_enu_itrs() const { return C_enu_itrs_; }
  const MountMotionConfig& config() const { return cfg_; }

 private:
  MountMotionConfig cfg_;
  Mat3 C_enu_itrs_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<Vec3> walk_;  ///< walk at t = j * step, rad (grows with the night: 12 h at 1 s, 1 MB)
};

}  // namespace nightsky::sim
