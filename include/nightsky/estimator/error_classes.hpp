// Error classes by time scale (method.md section 10; ECSS-E-ST-60-20C's star-sensor error
// classes): each body axis's error variance partitioned into temporal noise, pixel spatial
// error, FOV spatial error and slower-than-FOV error (thermo-elastic, mount drift), and the
// thermo-elastic part's least-squares slope against detector temperature. Bias is not observable
// in a relative test (it is absorbed by the fixed frame) and is not estimated here.
//
// Time scales. On a fixed mount the stars drift across the detector at
// w = omega_E cos(Dec) (Dec of the boresight, CIRS), which turns the detector's spatial errors
// into time: one pixel is crossed in tau_px = pixel_scale / w, the field of view in
// tau_fov = fov / w (method.md section 10).
//
// The partition. The errors of a contiguous run go through an orthonormal Haar multi-resolution
// analysis, computed incrementally like the Allan tree (allan.hpp): level j (j >= 1) pairs two
// complete blocks of 2^(j-1) samples with sums S_a, S_b into one detail coefficient
// (S_a - S_b) / sqrt(2^j), and keeps, per axis, the energy E_j (sum of squared coefficients) and
// the count n_j. By Parseval, sum_j E_j plus the energy R between the blocks never paired (a
// run's leftover blocks, and the runs' means about the overall mean) is exactly the sum of
// squared deviations about the mean, so the class variances (energy / (N - 1)) add up to the
// total variance up to rounding. Level j stands for periods [2^j tau, 2^(j+1) tau] (tau the mean
// interval between consecutive samples of a run): the half-band it holds for white noise (a
// white series puts the fraction 2^-j of its energy in level j, as an ideal dyadic filter
// bank would). R is slower than any complete level of a run: it goes to "slow".
//
// The drift. A drift linear in time leaks into every Haar level (a ramp of slope r gives the
// same detail -r 4^(j-1) at every detail of level j: a share ~(3/4)(L/N)^2 of its variance at
// block length L). Its least-squares slope over the night (running sums of t, t^2, t e) is
// removed from every detail exactly (sum of (d - u)^2 from the sums of d^2 and d per level), so
// its energy is R's, i.e. slow's.
//
// Leakage. The Haar filter is a poor band filter: a sinusoid of frequency f (cycles per sample)
// puts the fraction F_k(f) = sin^4(pi f 2^k) / (4^k sin^2(pi f)) of its energy into level k + 1
// (about half of it into the neighbouring octaves), so a level's energy is not its octave's. The
// partition deconvolves it. Let band i (i >= 1) be the octave of periods [2^(i+1), 2^(i+2)]
// samples and p_i the variance the errors hold there beyond white; white noise of variance
// sigma_w^2 gives every level the mean square sigma_w^2 (the transform is orthonormal). Then the
// levels' mean squares are, in expectation, S_k^2 = sigma_w^2 + sum_i g(k, i) p_i with g(k, i)
// the mean square of level k + 1 for a unit-variance error spread evenly over band i
// (2^(k+1) times F_k averaged over the band), and the K levels give K equations for the K
// unknowns sigma_w^2, p_1 .. p_(K-1): band 0, the shortest octave, is taken as white (the
// sample-to-sample part is temporal noise, method.md section 10). The solution is linear in the
// S_k^2. The classes' variances, with N the samples:
//   temporal noise  sigma_w^2, plus the bands below tau_px / 4;
//   pixel spatial   the bands in tau_px / 4 .. 10 tau_px;
//   FOV spatial     the bands in 10 tau_px .. tau_fov;
//   slow            the bands beyond tau_fov, plus R / (N - 1) less R's white share dim(R)
//                   sigma_w^2 and less what the bands are expected to hold there (the energy of
//                   band i outside the levels, N - sum_k n_k g(k, i), and its share along the
//                   removed drift, 12 / (w N)^2 of a sinusoid's energy on average over its phase);
// each band i contributes N p_i / (N - 1), shared among the classes by the overlap, in
// log(period), of its octave with each class's range. The published classes are these
// estimates clamped at zero, except temporal noise, which is what the other classes (and
// `unresolved`) leave of the total: the partition adds up exactly while that remainder is not
// negative (its interval is the linear estimate's, widened to hold it). A class whose range the
// data cannot hold is null with its reason (pixel needs a contiguous run of 10 tau_px, FOV of
// tau_fov, slow of 2 tau_fov); its estimate is reported as `unresolved`.
//
// Known limits (stated where the figures are published):
//  - Where in its octave an error lies is not known to the filter bank. The point estimate takes
//    every band as spread evenly over its frequencies; the intervals (below) are the envelope of
//    the intervals for that and for four other shapes: a line at a quarter and at three quarters
//    of the band, and the sidelobes into slower levels at their crest and at their zero (a line
//    can sit anywhere between). On the test nights of sinusoids the estimates are within 3 % in
//    the pixel and FOV classes, and 10 % in slow (tests/unit/estimator/error_classes_test.cpp).
//  - Levels count samples, not seconds: a missing sample (rejection) shortens the run and
//    stretches the levels slightly; the mean interval tau absorbs a steady rejection rate. A gap
//    longer than 5 nominal periods ends the run (as for the Allan deviation, estimator.hpp).
//  - The errors are taken about a fixed reference (the estimator's Allan reference, its first
//    accepted frame). A constant offset does not change any figure (details are differences,
//    the total is about the mean); about the final frame, e_i = L d_i - c, the per-axis
//    variances differ by O(|c|) relative (L = I - [c x]/2 rotates the error by |c|/2 rad,
//    ~1e-4 for c of tens of arcseconds), far below the figures' noise.
//
// Intervals. Each class's variance is a linear combination of the bands' mean squares,
// V = sum_q lambda_q S_q^2, S_q^2 = E_q / n_q for a level (n_q details) and for R (dim(R)
// dimensions), with coefficients of both signs (the deconvolution). Each S_q^2 is taken as
// sigma_q^2 chi2(n_q) / n_q: the Haar details of a level are orthonormal projections,
// independent for white Gaussian errors and nearly so within an octave for any smooth spectrum.
// The 95 % interval of V is the modified large-sample interval for a linear combination of mean
// squares with coefficients of both signs (Graybill & Wang 1980; Ting, Burdick, Graybill & Gui
// 1990; Burdick & Graybill, "Confidence Intervals on Variance Components", 1992; the cross terms
// are left out):
//   L = V - sqrt(sum_(lambda>0) G_q^2 l_q^2 + sum_(lambda<0) H_q^2 l_q^2),
//   U = V + sqrt(sum_(lambda>0) H_q^2 l_q^2 + sum_(lambda<0) G_q^2 l_q^2),
//   l_q = lambda_q S_q^2,  G_q = 1 - n_q / chi2_(1-p)(n_q),  H_q = n_q / chi2_p(n_q) - 1,
// with p = 2.5 % for U and p = kClassLowerTail for L (below), which is the exact chi-square
// interval when a single positive term remains. The class's std interval is
// [sqrt(max(L, 0)), sqrt(U)] (widened to hold the clamped point estimate), the envelope over the
// band shapes above.
// Significance. A night asks twelve questions at once (temporal noise, pixel, FOV and slow
// error, on three axes), so the lower ends are taken at 2.5 % / 12 (Bonferroni): a night of
// white noise alone calls any of its twelve classes significant with a chance of at most 2.5 %,
// as a single class with an ordinary 95 % interval would; with every lower end at 2.5 %, about
// one night in fifteen called one. Each interval is still a 95 % interval (it misses its truth
// with a chance of at most 2.5 % + 2.5 % / 12), wider at its lower end. A class is significant
// when its interval excludes zero (L > 0 for every shape), and otherwise published as
// "< sqrt(U)". The detection limit is sqrt of L's margin with every S_q^2 at the white level: the
// std a class needs, on a night with this white noise and these band counts, for its interval
// to exclude zero. Coverage on 100 simulated nights per case: docs/method-notes.md.
//
// Cost: add() is O(1) amortised (two levels on average; 40 levels reserved, so no allocation),
// memory O(log N): one carry, energies and detail sums per level. result() solves five K x K
// systems (K = log2 of the longest run) and evaluates the leakage table once per process.
#pragma once

#include "nightsky/estimator/layer.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/time.hpp"

namespace nightsky {

// ST-16RT2 defaults (tracker.fov_deg, tracker.pixel_scale_arcsec). method.md section 10 takes
// 15 deg across the short side and ~28 "/px; the full field is quoted as 15 x 21 deg for the
// Sinclair Interplanetary / Rocket Lab ST-16 family, which could not be checked against the
// ST-16RT2 datasheet here, and the pixel scale is not a datasheet figure. Assumption: a
// 2592 x 1944 pixel (5 Mpixel) detector across that field, so 15 deg / 1944 px = 27.8 "/px on
// the short side (21 deg / 2592 px = 29.2 "/px on the long one; ~28 "/px either way). Check
// both against the unit's ICD and set the configuration if they differ: the class boundaries
// scale with them.
inline constexpr double kSt16rt2FovShortSideDeg = 15.0;
inline constexpr double kSt16rt2FovLongSideDeg = 21.0;
inline constexpr double kSt16rt2DetectorShortSidePx = 1944.0;  ///< assumed, see above
inline constexpr double kSt16rt2PixelScaleArcsec =
    kSt16rt2FovShortSideDeg * 3600.0 / kSt16rt2DetectorShortSidePx;

/// The two time scales of method.md section 10, seconds.
struct ErrorClassTimescales {
  double tau_px_s = 0.0;   ///< one pixel crossed by the drifting stars
  double tau_fov_s = 0.0;  ///< the field of view crossed
};

/// tau_px = pixel_scale / w, tau_fov = fov / w, w = 7.2921e-5 rad/s * cos(Dec) (the Earth
/// rotation rate, kEraRateRadPerS). |Dec| < 90 deg; near the pole both grow as 1 / cos(Dec).
ErrorClassTimescales tau_scales(double boresight_dec_rad,
                                double pixel_scale_arcsec = kSt16rt2PixelScaleArcsec,
                                double fov_deg = kSt16rt2FovShortSideDeg);

/// The boresight's declination from the fixed frame C_body_itrs (v_body = C v_itrs): the body
/// +Z axis in ITRS is C's third row, Dec = asin(C(2,2)). ITRS and CIRS share their z axis up to
/// polar motion (< 1"), negligible for a drift rate.
double boresight_dec_rad(const Mat3& C_body_itrs);

enum class ErrorClass : std::size_t { kTemporalNoise = 0, kPixelSpatial, kFovSpatial, kSlow };
inline constexpr std::size_t kErrorClassCount = 4;

/// "temporal_noise", "pixel_spatial", "fov_spatial", "slow" (the stats document's keys).
const char* to_key(ErrorClass c);

/// A class's 95 % interval and detection limit (the file comment's "Intervals").
/// The lower tail of each class's interval: the night's twelve questions (four classes, three
/// axes) share the 2.5 % of one interval's lower tail (Bonferroni).
inline constexpr double kClassLowerTail = 0.025 / 12.0;

struct ClassInterval {
  /// [lower, upper] of the class's std, rad: a 95 % interval whose lower end is at the night's
  /// shared tail (kClassLowerTail); 0 when the variance's lower bound is not above zero.
  std::array<double, 2> ci95_std_rad{};
  bool significant = false;  ///< the variance's lower bound is above zero
  /// The smallest std this class could have shown on this night: with every band at the
  /// night's white level, the std whose interval would just exclude zero, rad.
  double detection_limit_std_rad = 0.0;
};

/// One axis's classes, standard deviations in radians.
struct AxisErrorClasses {
  std::array<std::optional<double>, kErrorClassCount> std_rad;  ///< by ErrorClass; null: reason
  /// by ErrorClass, present with std_rad.
  std::array<std::optional<ClassInterval>, kErrorClassCount> interval;
  double total_std_rad = 0.0;       ///< the axis std, (N - 1) normalisation
  double unresolved_std_rad = 0.0;  ///< energy of the null classes' ranges (0 when none null)
  /// sum of the classes' variances plus unresolved^2 over total^2 (1 up to rounding).
  double additivity = 1.0;
};

struct ErrorClassesResult {
  ErrorClassTimescales tau;
  double sample_interval_s = 0.0;  ///< tau: mean interval between consecutive samples of a run
  double longest_run_s = 0.0;      ///< samples of the longest run times tau
  std::uint64_t count = 0;         ///< samples
  std::uint64_t runs = 0;          ///< contiguous runs (gaps + 1)
  std::array<AxisErrorClasses, 3> axis;  ///< body x, y, z
  /// Why a class is null (empty when published), e.g. "fov_spatial needs at least 4600 s of
  /// contiguous samples (tau_fov); the longest run is 3600 s".
  std::array<std::string, kErrorClassCount> null_reason;
};

/// The incremental partition, fed one error vector per accepted sample (see the file comment).
///
/// Use from the estimator: feed the same vector and time as the Allan deviation
/// (-so3_log(M_i A_ref^T), radians, about the first accepted frame) for every accepted sample;
/// at summary time call result(tau_scales(boresight_dec_rad(frame), pixel_scale, fov)).
class ErrorClassAccumulator {
 public:
  /// Intervals whose median is the nominal period when none is given.
  static constexpr std::size_t kIntervalsForPeriod = 16;
  /// A gap longer than this many nominal periods ends a contiguous run.
  static constexpr double kGapPeriods = 5.0;

  /// nominal_period_s: the request period; 0 to learn it as the median of the first
  /// kIntervalsForPeriod intervals (gaps before that are not detected).
  explicit ErrorClassAccumulator(double nominal_period_s = 0.0);

  /// One accepted sample's error (body axes, radians) at time t (non-decreasing).
  void add(UtcNs t, const Vec3& e_rad);

  /// Every later sample is given as e + delta_rad for the same physical error (the reference
  /// moved); no figure changes. Like AllanAccumulator::shift().
  void shift(const Vec3& delta_rad);

  /// End the current run (reconnect): no detail straddles this point.
  void break_continuity();

  /// The classes, or nullopt with fewer than 3 samples. O(levels).
  std::optional<ErrorClassesResult> result(const ErrorClassTimescales& tau) const;

  std::uint64_t count() const { return n_; }
  std::size_t levels() const { return levels_.size(); }  ///< memory bound: log2(longest run)
  double nominal_period_s() const { return nominal_period_s_; }

 private:
  struct Level {
    Vec3 carry = Vec3::Zero();     ///< sum of a complete 2^k block awaiting its partner, rad
    Vec3 energy = Vec3::Zero();    ///< sum of squared detail coefficients of level k + 1, rad^2
    Vec3 diff_sum = Vec3::Zero();  ///< sum of the unnormalised details S_a - S_b, rad
    std::uint64_t details = 0;     ///< n_(k+1)
    double scale = 1.0;            ///< 2^-(k+1), the detail's squared normalisation
    bool has_carry = false;
  };

  void learn_period(double dt_s);

  double nominal_period_s_;
  std::array<double, kIntervalsForPeriod> first_intervals_s_{};
  std::size_t first_interval_count_ = 0;
  std::optional<UtcNs> prev_t_;
  double contiguous_dt_sum_s_ = 0.0;  ///< over intervals inside runs
  std::uint64_t contiguous_dt_count_ = 0;
  std::uint64_t run_samples_ = 0, longest_run_samples_ = 0, runs_ = 0;
  std::uint64_t n_ = 0;
  // Total sum of squares, about the first sample (raw sums stay well conditioned: the mean
  // about it is of the order of the std).
  Vec3 anchor_ = Vec3::Zero();
  Vec3 sum_ = Vec3::Zero();
  Vec3 sum_sq_ = Vec3::Zero();
  // The least-squares drift in time: t in seconds since the first sample (t0_).
  UtcNs t0_{};
  double sum_t_ = 0.0, sum_tt_ = 0.0;
  Vec3 sum_td_ = Vec3::Zero();
  std::vector<Level> levels_;  ///< levels_[k]: carries of 2^k blocks, details of level k + 1
};

/// The thermo-elastic slope of one axis, method.md section 10.
struct ThermalSlopeAxis {
  double slope_rad_per_degC = 0.0;
  std::array<double, 2> ci95_rad_per_degC{};  ///< Student t (see ThermalSlope)
  double standard_error_rad_per_degC = 0.0;   ///< with correlated residuals (batch means)
  double n_eff = 0.0;                         ///< 3 <= n_eff <= N
};

struct ThermalSlopeResult {
  std::uint64_t count = 0;
  double temperature_std_degC = 0.0;
  std::array<ThermalSlopeAxis, 3> axis;
};

/// Running least squares of each axis's error against detector temperature, e = a + b T, with
/// the 95 % interval of b.
///
/// The residuals of a night are far from white (FOV error, drift), and the temperature is
/// smooth, so the iid standard error s / sqrt(S_TT) is too small. The variance of
/// b - b_true = sum (T_i - Tbar) r_i / S_TT is measured by batch means, as variance_interval.hpp
/// does for a variance: blocks keep the sums n, T, T^2, e, T e (about the first sample), which
/// give each block's z_j = sum_blk (T - Tbar)(e - ebar - b (T - Tbar)) at query time;
/// Var(b) = (sum_j z_j^2 + 2 sum_k sum_j z_j z_(j+k)) / S_TT^2, the lags summed by Geyer's
/// initial positive sequence (until a pair of consecutive lags sums to <= 0).
/// N_eff = N Var_iid(b) / Var(b), clamped to [3, N]; the interval is b +- t_(0.975, nu) SE with
/// SE = SE_iid sqrt(N / N_eff) and nu = min(N_eff - 2, K / (2 L + 1)) (L lags summed: the
/// variance estimate's own degrees of freedom), nu = N - 2 when nothing is correlated. On AR(1)
/// residuals with a correlation time of about two block lengths it covers ~93 % (the lag sum's
/// tail is still cut short). At most max_blocks blocks (pairs merge when full): memory flat,
/// add() O(1) amortised.
///
/// Caveat: a mount drift linear in time and a monotone temperature are collinear; the slope
/// then holds drift per degree as well. It is the thermo-elastic coefficient only when the
/// temperature does not follow time (or the drift is small), which is why the classes publish
/// "slow" as a whole and the slope beside it.
class ThermalSlope {
 public:
  static constexpr std::size_t kDefaultMaxBlocks = 256;

  explicit ThermalSlope(std::size_t max_blocks = kDefaultMaxBlocks);

  void add(const Vec3& e_rad, double temperature_degC);

  /// nullopt with fewer than 4 samples or a constant temperature. O(K^2) at worst.
  std::optional<ThermalSlopeResult> result(double confidence = 0.95) const;

  std::uint64_t count() const { return n_; }
  /// The lowest and highest temperature added, deg C; nullopt before the first.
  std::optional<std::array<double, 2>> temperature_range_degC() const {
    if (n_ == 0) return std::nullopt;
    return std::array<double, 2>{t_min_degC_, t_max_degC_};
  }

 private:
  struct Block {
    std::uint64_t n = 0;
    double t = 0.0, tt = 0.0;
    std::array<double, 3> e{}, te{}, ee{};
    /// The sums of both blocks' samples.
    Block& operator+=(const Block& b) {
      n += b.n;
      t += b.t;
      tt += b.tt;
      for (std::size_t a = 0; a < 3; ++a) {
        e[a] += b.e[a];
        te[a] += b.te[a];
        ee[a] += b.ee[a];
      }
      return *this;
    }
  };
  void push_block();

  std::size_t max_blocks_;
  std::uint64_t n_ = 0;
  std::uint64_t block_length_ = 1;
  bool anchored_ = false;
  double t0_ = 0.0;
  Vec3 e0_ = Vec3::Zero();
  std::vector<Block> blocks_;
  Block cur_;
  double t_min_degC_ = 0.0;  ///< valid when n_ > 0
  double t_max_degC_ = 0.0;
};

/// p-quantile of Student's t distribution with dof > 0 degrees of freedom (non-integer
/// allowed), 0 < p < 1, by bisection on the CDF through the regularized incomplete beta
/// function (continued fraction); relative accuracy ~1e-10.
double student_t_quantile(double p, double dof);

}  // namespace nightsky
