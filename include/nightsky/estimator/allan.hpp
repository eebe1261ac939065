// Allan deviation of the 3-axis error series, incrementally, with a 95 % interval per point:
// tells temporal (white) noise, which averages down as tau^-1/2, apart from slow errors
// (thermal, aberration residue, clock drift), which do not.
//
// Definition (the overlapping Allan variance of a series of averaged values, IEEE Std 1139,
// NIST SP 1065 section 5.2.4; here the "values" are the per-sample errors e_i, body axes, the
// "frequency" data of time-and-frequency practice):
//   tau_k = 2^k * tau0,  m = 2^k samples per average (k = 0, 1, 2, ...)
//   X_p = e_0 + ... + e_(p-1), the running sum of a contiguous run (X_0 = 0)
//   D_p = X_p - 2 X_(p-m) + X_(p-2m) = m (mean of e over [p-m, p) - mean over [p-2m, p-m))
//   AVAR(tau_k) = sum_p (D_p / m)^2 / (2 T_k),  ADEV = sqrt(AVAR), per axis,
// over the positions p = 2m, 2m + s, 2m + 2s, ... of every run, s = max(1, m / kStrideDivisor)
// the stride and T_k the number of terms. With s = 1 this is the fully overlapping estimator
// (every pair of adjacent averages); a stride of m / 16 keeps its efficiency (terms closer than
// m / 16 are correlated above 0.9 for every power-law noise) with a memory that does not grow
// with m. For white noise of standard deviation sigma, ADEV(tau_k) = sigma / sqrt(m).
//
// The interval. AVAR * edf / AVAR_true is taken as chi-square with edf equivalent degrees of
// freedom (NIST SP 1065 section 5.3), edf from the simple approximate formulas of NIST SP 1065
// Table 5 (Howe, Allan & Barnes 1981; Stein 1985) for the noise type seen at that tau, summed
// over the runs (each run's N = its samples + 1 phase points):
//   white FM (alpha = 0)   [3(N-1)/(2m) - 2(N-2)/N] 4m^2 / (4m^2 + 5)
//   flicker FM (alpha = -1) 2(N-2)/(2.3N - 4.9) for m = 1, else 5N^2 / (4m(N + 3m))
//   random walk FM (alpha = -2) (N-2)/(m (N-3)^2) ((N-1)^2 - 3m(N-1) + 4m^2)
// (alpha the exponent of the errors' spectrum S(f) ~ f^alpha). The noise type is identified per
// axis and point from the local slope mu of log AVAR against log tau (the neighbouring points;
// AVAR ~ tau^mu with mu = -alpha - 1): mu <= -1/2 white, -1/2 < mu <= 1/2 flicker, mu > 1/2
// random walk. Slopes steeper than white (phase-like noise, or a periodic error averaged out)
// are given white FM's edf: the phase-noise formulas give more degrees of freedom, so this is
// the conservative choice. The 95 % interval is [AVAR edf / chi2_0.975, AVAR edf / chi2_0.025]
// (square-rooted for ADEV); a point with edf < kMinEdf has no interval (null) and is not
// drawn: its value rests on too few independent differences to mean anything.
//
// Memory is O(log N) and does not depend on N otherwise: level k keeps the running sums of the
// current run at its last 2m / s + 1 stride positions (a ring of at most 2 kStrideDivisor + 1
// vectors), its sum of squared terms and their count, and per noise type the edf of the
// completed runs. add() costs O(1) amortised (the levels with s = 1 every sample, a level of
// stride s every s-th).
//
// Assumptions (stated where the figure is published): samples are taken as evenly spaced at the
// nominal period tau0; a missing sample (a rejection) simply shortens the series. Across a real
// interruption (reconnect, long gap) call break_continuity() so that no average or term
// straddles it; the terms accumulated so far are kept.
#pragma once

#include "nightsky/estimator/layer.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "nightsky/core/linalg.hpp"

namespace nightsky {

/// The published curve: only levels with at least AllanAccumulator::kMinDifferences
/// independent differences.
struct AllanResult {
  std::vector<double> tau_s;                       ///< averaging times, 2^k * tau0, ascending
  std::array<std::vector<double>, 3> adev_arcsec;  ///< ADEV per body axis x, y, z at tau_s[i]
  /// Non-overlapping differences of adjacent averages the runs hold at tau_s[i] (the number
  /// of independent differences; it decides which points are published).
  std::vector<std::uint64_t> differences;
  std::vector<std::uint64_t> terms;  ///< overlapping terms T_k summed at tau_s[i]
  /// Equivalent degrees of freedom per axis at tau_s[i] (file comment).
  std::array<std::vector<double>, 3> edf;
  /// The noise type used for edf per axis at tau_s[i]: 0 white, -1 flicker, -2 random walk.
  std::array<std::vector<int>, 3> noise_alpha;
  /// 95 % interval of ADEV per axis at tau_s[i], arcsec; nullopt when edf < kMinEdf.
  std::array<std::vector<std::optional<std::array<double, 2>>>, 3> ci95_arcsec;
};

/// NIST SP 1065 Table 5: edf of the overlapping Allan variance for n_phase phase points (samples
/// + 1), averaging factor m, and alpha in {0, -1, -2}; 0 when the run holds no term (N < 2m + 1).
double overlapping_avar_edf(double n_phase, double m, int alpha);

class AllanAccumulator {
 public:
  /// Fewest independent (non-overlapping) differences for a level to be published: with D of
  /// them ADEV has a relative uncertainty of ~1/sqrt(2 D) at best, and 3 is the least that
  /// keeps the last point from being a single-difference coin toss.
  static constexpr std::uint64_t kMinDifferences = 3;
  /// The stride of level k is max(1, 2^k / kStrideDivisor).
  static constexpr std::uint64_t kStrideDivisor = 16;
  /// Fewest equivalent degrees of freedom for a point to have an interval (and be drawn).
  static constexpr double kMinEdf = 3.0;

  /// tau0_s: the nominal sample period (seconds, > 0).
  explicit AllanAccumulator(double tau0_s);

  /// One sample's error (body axes, radians), in the current reference.
  void add(const Vec3& e_rad);

  /// The reference the errors are taken about moved: every later sample is given as
  /// e + delta_rad for the same physical error; no term (and no result) changes.
  void shift(const Vec3& delta_rad);

  /// A real interruption of the series (long gap, reconnect): no average or term will straddle
  /// this point. Terms accumulated so far are kept.
  void break_continuity();

  AllanResult result() const;

  double tau0_s() const { return tau0_s_; }
  std::uint64_t count() const { return n_; }  ///< samples added
  /// Octave levels allocated so far: floor(log2(longest contiguous run)) + 1 (memory bound).
  std::size_t levels() const { return levels_.size(); }

 private:
  static constexpr std::size_t kRingSize = 2 * kStrideDivisor + 1;
  static constexpr int kNoiseTypes = 3;  ///< alpha = 0, -1, -2

  struct Level {
    std::uint64_t m = 1;       ///< samples per average, 2^k
    std::uint64_t stride = 1;  ///< positions between terms
    std::size_t span = 2;      ///< 2m / stride: ring entries between X_(p-2m) and X_p
    /// X at the run's last stride positions, oldest first from head (capacity span + 1).
    std::array<Vec3, kRingSize> ring{};
    std::size_t head = 0, filled = 0;
    Vec3 sum_sq = Vec3::Zero();  ///< sum of (D_p / m)^2, rad^2
    std::uint64_t terms = 0;
    std::uint64_t differences = 0;              ///< completed runs' floor(N / m) - 1
    std::array<double, kNoiseTypes> edf_sum{};  ///< completed runs' edf by noise type
  };

  void push(Level& level);
  /// Adds a completed (or, at query time, the current) run of n samples to the per-run sums.
  static void add_run(std::uint64_t n, const Level& level, std::uint64_t& differences,
                      std::array<double, kNoiseTypes>& edf);

  double tau0_s_;
  std::uint64_t n_ = 0;
  std::uint64_t run_ = 0;       ///< samples in the current run
  Vec3 offset_ = Vec3::Zero();  ///< accumulated shift(): samples are stored as e - offset_
  Vec3 anchor_ = Vec3::Zero();  ///< the run's first sample (keeps X small)
  Vec3 x_ = Vec3::Zero();       ///< X_run, about anchor_
  std::vector<Level> levels_;
};

}  // namespace nightsky
