// The running Earth-fixed-frame estimator (method.md sections 3-7): everything nightsky publishes
// about one night is computed here, from timestamped attitudes, without ever reading a clock.
// Live acquisition and replay feed the same samples in the same order, so their figures agree
// exactly.
#pragma once

#include "nightsky/estimator/layer.hpp"

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "nightsky/core/rejection.hpp"
#include "nightsky/core/ring.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/earth/earth_config.hpp"
#include "nightsky/estimator/allan.hpp"
#include "nightsky/estimator/error_classes.hpp"
#include "nightsky/estimator/estimator_config.hpp"
#include "nightsky/estimator/frame_accumulator.hpp"
#include "nightsky/estimator/observation.hpp"
#include "nightsky/estimator/series_stats.hpp"
#include "nightsky/estimator/variance_interval.hpp"

namespace nightsky {

struct AxisCheck {
  std::optional<double> dec_std_arcsec;  ///< std of the axis' CIRS declination (constant ideally)
  std::optional<double> ra_rate_rad_s;   ///< LSQ slope of unwrapped RA (the Earth rate ideally)
};

enum class EarthRateVerdict { pass, fail, insufficient };

struct EarthRateCheck {
  std::optional<double> measured_rad_s;     ///< boresight (Z) RA slope
  double reference_rad_s = 0.0;             ///< ERA rate
  std::optional<double> relative_error;     ///< (measured - reference) / reference
  std::optional<double> slope_sigma_rad_s;  ///< standard error of the measured slope
  EarthRateVerdict verdict = EarthRateVerdict::insufficient;
  std::string reason;  ///< why it failed (empty on pass)
};

/// A published std with its 95 % interval (method.md section 9): the std itself is the exact one
/// of ErrorFigures, n_eff (effective independent samples for a variance) comes from the error
/// series' own correlation, so the interval is right for correlated errors too.
struct SpreadInterval {
  double std_arcsec = 0.0;
  double n_eff = 0.0;
  StdInterval ci95_arcsec;
};

/// The intervals of one set of figures: per body axis and for the cross-boresight combination
/// sqrt(std_x^2 + std_y^2). nullopt with fewer than 2 samples.
struct FigureIntervals {
  std::array<std::optional<SpreadInterval>, 3> axis;
  std::optional<SpreadInterval> cross_boresight;
};

struct WindowFigures {
  double seconds = 0.0;
  ErrorFigures figures;
  FigureIntervals intervals;
  /// The window's error budget by time scale (method.md section 10), about the window's own
  /// frame; the classes the window is too short to hold are null with their reasons. nullopt
  /// with fewer than 3 samples.
  std::optional<ErrorClassesResult> error_classes;
};

struct EstimatorSummary {
  std::uint64_t accepted = 0;
  RejectionCounts rejected;
  std::uint64_t pending_startup = 0;     ///< samples still awaiting the start-up consensus
  std::optional<UtcNs> first_t, last_t;  ///< of accepted samples
  AberrationMode aberration = AberrationMode::annual;
  ErrorFigures figures;
  FigureIntervals intervals;  ///< of figures.error and figures.cross_boresight
  /// The paper's mean-of-axes frame (eq. 23-27) and its angle from the Wahba frame
  /// figures.C_body_itrs_opt (arcsec); nullopt with no accepted sample.
  std::optional<Mat3> C_body_itrs_mean_of_axes;
  std::optional<double> mean_of_axes_angle_arcsec;
  /// The error budget by time scale (docs/method.md section 10) and the thermal slope (when the
  /// samples carried detector temperatures); nullopt before 3 accepted samples.
  std::optional<ErrorClassesResult> error_classes;
  std::optional<ThermalSlopeResult> thermal;
  std::array<AxisCheck, 3> axes;
  EarthRateCheck earth_rate;
  std::vector<WindowFigures> windows;
  AllanResult allan;  ///< Allan deviation of e per axis (empty until enough samples)
};

/// The estimator's decision about one sample with a valid attitude (method.md section 7): made
/// once, when the sample arrives (or, during the start-up consensus, when the consensus is
/// reached), and never revised. Everything that shows samples (CSV, report, watch) reads this.
struct SampleDecision {
  const Observation* obs = nullptr;  ///< the sample in Earth-fixed axes (M_i, C_body_cirs)
  bool accepted = false;             ///< false: Rejection::outlier
  /// The sample's error about the frame it was judged against (the frame of the samples accepted
  /// before it; at start-up, the consensus frame), rad, body axes.
  Vec3 error_rad = Vec3::Zero();
};

class Estimator {
 public:
  using DecisionSink = std::function<void(const SampleDecision&)>;

  Estimator(const EstimatorConfig& est, const EarthConfig& earth);

  /// A sample with a valid, unit quaternion (already C_body_gcrs at the protocol boundary), and
  /// the detector temperature it was taken at, when the tracker reported one.
  void add(UtcNs t, const Mat3& C_body_gcrs_reported,
           std::optional<double> detector_temp_degC = std::nullopt);
  /// A sample that produced no usable attitude (crc, timeout, nack, invalid, clock).
  void reject(Rejection r) { rejected_.add(r); }
  /// End of the data: samples still waiting for the start-up consensus are decided now, by the
  /// largest agreeing group (summary() does the same on a copy while data may still come).
  void finish() { resolve_startup(true); }
  /// Receives every decision, in the order the samples were added.
  void set_decision_sink(DecisionSink sink) { sink_ = std::move(sink); }

  /// Which figures summary() computes: all of them, or all but the rolling windows (which are
  /// exact two-pass figures over up to an hour of samples: milliseconds, not microseconds).
  enum class Scope : std::uint8_t { all, without_windows };
  EstimatorSummary summary(Scope scope = Scope::all) const;
  std::uint64_t accepted() const { return acc_.count(); }
  /// The detector temperature's range over the accepted samples that carried one, deg C (min,
  /// max); nullopt: none did.
  std::optional<std::array<double, 2>> temperature_range_degC() const {
    return thermal_.temperature_range_degC();
  }
  const EstimatorConfig& config() const { return cfg_; }

 private:
  void resolve_startup(bool final);
  /// id: the sample's number among valid samples (0 for samples replayed from the start-up
  /// buffer, whose RA increments are recomputed).
  void accept(const Observation& o, std::uint64_t id = 0);
  /// Temperatures of the samples waiting for the start-up consensus (same order as startup_).
  std::vector<std::optional<double>> startup_temp_;
  std::optional<double> temp_now_;  ///< the temperature of the sample being accepted
  void decide(const Observation& o, bool accepted, const Vec3& error_rad) const {
    if (sink_) sink_(SampleDecision{&o, accepted, error_rad});
  }
  /// Unwrapped RA of each body axis against time, and its least-squares lines (one time axis
  /// shared by the three: each line is RunningLine's recurrence, term for term).
  struct RaTrack {
    std::uint64_t n = 0;
    double mean_t = 0.0, m2_t = 0.0;
    std::array<double, 3> mean_ra{}, m2_ra{}, c_t_ra{};
    std::array<double, 3> ra{};              ///< unwrapped RA of the previous sample, rad
    std::array<double, 3> px{}, py{};        ///< its CIRS x, y
    std::array<double, 3> step{};            ///< the RA increments of the last sample added
    std::uint64_t last_id = 0, prev_id = 0;  ///< ids of the last two samples (0: unknown)
    /// Adds sample `id` (0: unknown). If `peer` has just added the same sample after the same
    /// previous one, its RA increments are this track's too and are taken, not recomputed.
    void add(const Observation& o, UtcNs t0, std::uint64_t id, const RaTrack* peer = nullptr);
    RunningLine line(std::size_t k) const {
      return {n, mean_t, mean_ra[k], m2_t, m2_ra[k], c_t_ra[k]};
    }
  };
  void finalize(EstimatorSummary& s, Scope scope) const;

  EstimatorConfig cfg_;
  DecisionSink sink_;
  ObservationBuilder builder_;
  double gate_rad_;
  FrameAccumulator acc_;
  RejectionCounts rejected_;
  std::vector<Observation> startup_;  ///< buffered until the consensus is reached
  std::optional<UtcNs> first_t_, last_t_;
  // RA/Dec checks (method.md section 6).
  std::array<Welford, 3> dec_;                     ///< Dec - Dec0 of each body axis, rad
  std::array<double, 3> dec0_sin_{}, dec0_cos_{};  ///< sin, cos of the first accepted Dec0
  RaTrack ra_accepted_;  ///< RA lines of accepted samples (the published rates)
  RaTrack ra_valid_;     ///< of every valid sample: tells a wrong convention that makes outliers
  std::optional<UtcNs> check_t0_;
  std::uint64_t valid_seen_ = 0;
  // Allan deviation: errors about a fixed reference (the first accepted frame; a
  // constant offset cancels in block differences), at the nominal period: the median of the first
  // intervals. A gap longer than 5 periods breaks the series' continuity.
  /// d_ref: the sample's error about ref_ (-log(M ref^T)).
  void add_allan(const Observation& o, const Vec3& d_ref);
  std::optional<AllanAccumulator> allan_;
  std::vector<double> allan_intervals_s_;
  /// A fixed reference frame for the series statistics that need one (Allan deviation, the std
  /// intervals): the first accepted M. A constant offset cancels in both; the intervals take the
  /// final frame's offset from it at query time (StdIntervalAccumulator::result).
  Mat3 ref_ = Mat3::Identity();
  StdIntervalAccumulator spread_;
  Mat3 sum_dM_ = Mat3::Zero();
  ErrorClassAccumulator classes_;
  ThermalSlope thermal_;  ///< sum (M_i - ref_): B = sum_dM_ + n ref_, well conditioned
  std::optional<UtcNs> allan_prev_t_;
  // Rolling windows: the samples of the longest window (bounded by its duration).
  double longest_window_s_ = 0.0;
  // The samples of the longest window, oldest first: matrices and times in rings of their own.
  Ring<Mat3> window_M_;
  Ring<std::int64_t> window_t_ns_;
};

std::string to_string(EarthRateVerdict v);

}  // namespace nightsky
