// The simulated ST-16RT2's truth and noise model, shared by the capture generator and the live
// pseudo-terminal simulator (so both produce the same attitudes for the same request times).
//
// Truth: a sensor fixed to the ground at a geodetic site, boresight at (azimuth, elevation) with
// a roll about it, so C_body_itrs is constant. At the true instant t of a solution the tracker
// reports, in its own convention,
//     C_body_gcrs = exp(-[n x]) * C_body_itrs * C_itrs_gcrs(t) * Delta_aberration [* B^T]
// where n is the injected body-frame error (white per axis + optional slow sinusoid + optional
// linear mount drift + optional pixel-band and FOV-band periodic errors + a thermo-elastic error
// proportional to the detector temperature; method.md section 10), Delta is the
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
#include "nightsky/sim/mount_motion.hpp"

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
  /// Pixel (high-frequency) spatial error: a sinusoid per axis whose period is a star's
  /// crossing of a few pixels (method.md section 10: between tau_px / 4 and 10 tau_px; tau_px is
  /// ~2.4 s for 27.8 "/px at Dec 38 deg). Amplitude (peak) per axis; 0: none.
  Vec3 pixel_arcsec{0.0, 0.0, 0.0};
  double pixel_period_s = 7.0;
  /// FOV (low-frequency) spatial error: a sinusoid per axis with a period between 10 tau_px and
  /// tau_fov (~77 min for 15 deg at Dec 38 deg). Amplitude (peak) per axis; 0: none.
  Vec3 fov_arcsec{0.0, 0.0, 0.0};
  double fov_period_s = 1500.0;
  /// Thermo-elastic error: thermal * (T - T0) per axis, T the detector temperature
  /// (TemperatureProfile), T0 its value at the first sample, arcsec per deg C; 0: none.
  Vec3 thermal_arcsec_per_degC{0.0, 0.0, 0.0};
};

/// The detector temperature over a night, deg C, against the time since the first sample. The
/// simulated tracker reports it in its hardware telemetry (0.1 deg C per count,
/// nsp::kDetectorTempDegCPerCount) and the thermo-elastic error follows it.
struct TemperatureProfile {
  enum class Kind : std::uint8_t {
    cooling,  ///< start + (end - start)(1 - exp(-t / time_constant)): a night's cooling
    sine,     ///< start + amplitude sin(2 pi t / period): a thermal control cycle
    ramp,     ///< start + rate t
  };
  Kind kind = Kind::cooling;
  double start_degC = 12.0;  ///< at the first sample (dusk)
  double end_degC = 2.0;     ///< cooling: the asymptote
  double time_constant_s = 3.0 * 3600.0;
  double amplitude_degC = 0.0;   ///< sine
  double period_s = 7200.0;      ///< sine
  double rate_degC_per_h = 0.0;  ///< ramp

  double at(double t_s) const;
};

std::optional<TemperatureProfile::Kind> parse_temperature_kind(const std::string& s);
const char* to_string(TemperatureProfile::Kind k);

/// What was injected, per class of method.md section 10, over the samples drawn so far: the
/// sample std of each component (arcsec, per body axis), the truth the error classes recover.
struct InjectedClassStats {
  std::uint64_t count = 0;
  /// temporal (white), pixel, fov, slow (slow sinusoid + drift + thermal), total; and thermal
  /// alone.
  std::array<Vec3, 6> std_arcsec{};
  nlohmann::json to_json() const;
};

struct SkyConfig {
  Site site;
  Mounting mounting;
  NoiseModel noise;
  TemperatureProfile temperature;
  bool aberration = true;       ///< annual aberration in the observations (clock-free tracker)
  double dut1_true_s = 0.0;     ///< true UT1 - UTC
  double xp_true_arcsec = 0.0;  ///< true polar motion
  double yp_true_arcsec = 0.0;
  double clock_offset_s = 0.0;   ///< host time tag - true UTC (a constant offset)
  TrackerConvention convention;  ///< how the simulated tracker sends its quaternion
  std::uint64_t seed = 1;
  /// Several trackers on one mount (mount_model.hpp): the plate's common motion, applied as
  /// C_body_itrs exp(-[c(t) x]); nullopt: a fixed mount.
  std::optional<MountMotionConfig> mount;
  /// Host clock rate error: a request at true t is tagged t + offset + rate (t - clock_epoch).
  double clock_rate_ppm = 0.0;
  UtcNs clock_epoch;
};

/// East, north, up (rows) in ITRS at the site (geodetic normal).
Mat3 site_C_enu_itrs(const Site& site);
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

  /// The detector temperature at the request tagged t_tag, deg C (TemperatureProfile, time from
  /// the first sample). The first call, here or through the attitude, fixes that origin.
  double detector_temp_degC(UtcNs t_tag);
  /// The sample std of each injected component so far (the classes' truth).
  InjectedClassStats injected_class_stats() const;

  /// Body-frame angular velocity a fixed sensor sees: the Earth's rotation vector, rad/s.
  std::array<double, 3> angular_velocity_body() const;

  const Mat3& C_body_itrs() const { return C_body_itrs_; }
  const SkyConfig& config() const { return cfg_; }
  std::mt19937_64& rng() { return rng_; }
  /// The injected truth, as the JSON sidecar records it.
  nlohmann::json truth_json() const;
  /// The true instant of a request tagged t_tag by the host (its clock offset and rate removed).
  UtcNs true_time(UtcNs t_tag) const;

 private:
  Vec3 draw_error_rad(UtcNs t_true);
  double elapsed_s(UtcNs t_true);
  /// Running sums of each component (about its first value): the sample std's, O(1) per sample.
  struct ComponentSums {
    Vec3 first = Vec3::Zero(), sum = Vec3::Zero(), sum_sq = Vec3::Zero();
    void add(const Vec3& v, bool first_sample);
    Vec3 std_dev(std::uint64_t n) const;
  };
  std::array<ComponentSums, 6> parts_;
  std::uint64_t parts_n_ = 0;

  SkyConfig cfg_;
  Mat3 C_body_itrs_;
  EarthOrientation earth_;  ///< with the *true* DUT1 and polar motion
  AnnualAberration aberration_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::optional<UtcNs> t0_;
  std::optional<MountMotion> mount_;
};

}  // namespace nightsky::sim
