// The simulated ST-16RT2's truth and noise model, shared by the capture generator and the live
// pseudo-terminal simulator (so both produce the same attitudes for the same request times).
//
// Truth: a sensor fixed to the ground at a geodetic site, boresight at (azimuth, elevation) with
// a roll about it, so C_body_itrs is constant. At the true instant t of a solution the tracker
// reports, in its own convention,
//     C_body_gcrs = exp(-[n x]) * C_body_itrs * C_itrs_gcrs(t) * Delta_aberration [* B^T]
// where n is the injected body-frame error (white per axis + optional slow sinusoid + optional
// linear mount drift), Delta is the
// annual aberration a clock-free tracker sees (method.md section 5; optional) and B the J2000 frame
// bias (when the convention's frame is J2000). Truth uses the full IAU 2006/2000A computation with
// the *true* DUT1 and polar motion, which need not be what the estimator is configured with (the
// invariance tests).
#pragma once

#include "nightsky/sim/layer.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/rotation.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/earth/aberration.hpp"
#include "nightsky/earth/earth_config.hpp"
#include "nightsky/earth/earth_orientation.hpp"

namespace nightsky::sim {

struct Site {
  double latitude_deg = 35.7;   ///< geodetic
  double longitude_deg = 51.4;  ///< east positive
  double height_m = 1200.0;     ///< irrelevant to the attitude; recorded in the sidecar
};

struct Mounting {
  double azimuth_deg = 0.0;     ///< of the boresight, from north through east
  double elevation_deg = 90.0;  ///< 90 = zenith
  double roll_deg = 0.0;        ///< about the boresight
};

struct NoiseModel {
  Vec3 white_arcsec{5.0, 5.0, 55.0};  ///< 1-sigma per body axis
  Vec3 slow_arcsec{0.0, 0.0, 0.0};    ///< amplitude of a slow sinusoidal error per axis
  double slow_period_s = 7200.0;
  /// Mount drift: a constant angular rate of the body relative to ITRS, per body axis,
  /// arcsec/hour (the error grows linearly from the first sample).
  Vec3 drift_arcsec_per_h{0.0, 0.0, 0.0};
};

struct SkyConfig {
  Site site;
  Mounting mounting;
  NoiseModel noise;
  bool aberration = true;       ///< annual aberration in the observations (clock-free tracker)
  double dut1_true_s = 0.0;     ///< true UT1 - UTC
  double xp_true_arcsec = 0.0;  ///< true polar motion
  double yp_true_arcsec = 0.0;
  double clock_offset_s = 0.0;   ///< host time tag - true UTC (a constant offset)
  TrackerConvention convention;  ///< how the simulated tracker sends its quaternion
  std::uint64_t seed = 1;
};

/// C_body_itrs of a ground-fixed sensor (body +Z = boresight).
Mat3 mounting_C_body_itrs(const Site& site, const Mounting& m);

class SkyModel {
 public:
  explicit SkyModel(const SkyConfig& cfg);

  /// The true attitude at true UTC instant t (no noise, no aberration): C_body_gcrs.
  Mat3 true_C_body_gcrs(UtcNs t_true) const;
  /// What the tracker reports for a request time-tagged t_tag by the host: C_body_gcrs with
  /// aberration and noise (the convention, incl. J2000, is applied by reported_quaternion); draws
  /// the noise from the model's generator.
  Mat3 reported_C_body_inertial(UtcNs t_tag);
  /// The same as the tracker's four numbers (convention applied).
  std::array<double, 4> reported_quaternion(UtcNs t_tag);
  /// An outlier (star misidentification): the reported attitude turned by 0.2 to 5 degrees.
  std::array<double, 4> outlier_quaternion(UtcNs t_tag);

  /// Body-frame angular velocity a fixed sensor sees: the Earth's rotation vector, rad/s.
  std::array<double, 3> angular_velocity_body() const;

  const Mat3& C_body_itrs() const { return C_body_itrs_; }
  const SkyConfig& config() const { return cfg_; }
  std::mt19937_64& rng() { return rng_; }
  /// The injected truth, as the JSON sidecar records it.
  nlohmann::json truth_json() const;

 private:
  Vec3 draw_error_rad(UtcNs t_true);

  SkyConfig cfg_;
  Mat3 C_body_itrs_;
  EarthOrientation earth_;  ///< with the *true* DUT1 and polar motion
  AnnualAberration aberration_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::optional<UtcNs> t0_;
};

}  // namespace nightsky::sim
