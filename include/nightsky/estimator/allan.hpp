// Allan deviation of the 3-axis error series, incrementally: tells temporal
// (white) noise, which averages down as tau^-1/2, apart from slow errors (thermal, aberration
// residue, clock drift), which do not.
//
// Definition (non-overlapping Allan variance of a series of averaged values, IEEE Std 1139 /
// IEEE Std 952 for gyros; here the "values" are the per-sample errors e_i, body axes):
//   tau_k = 2^k * tau0,  m = 2^k samples per block (k = 0, 1, 2, ...)
//   ybar_j = mean of block j = samples j*m .. (j+1)*m - 1 of a contiguous segment
//   AVAR(tau_k) = sum_j (ybar_{j+1} - ybar_j)^2 / (2 * D_k),   D_k = number of such differences
//   ADEV = sqrt(AVAR), per axis.
// For white noise of standard deviation sigma, ADEV(tau_k) = sigma / sqrt(m).
//
// Memory is O(log N): level k keeps at most one complete block sum waiting for its partner (the
// pair is one block of level k+1; together these carries are the blocks in progress of every
// level), the previous complete block mean, and the sum of squared differences with their
// count. A level exists once one of its blocks has completed, and add() costs O(1) amortised.
//
// Assumptions (stated where the figure is published): samples are taken as evenly spaced at the
// nominal period tau0; a missing sample (a rejection) simply shortens the series. Across a real
// interruption (reconnect, long gap) call break_continuity() so that no block or difference
// straddles it; squared differences accumulated so far are kept.
#pragma once

#include "nightsky/estimator/layer.hpp"

#include <array>
#include <cstdint>
#include <vector>

#include "nightsky/core/linalg.hpp"

namespace nightsky {

/// The published curve: only levels with at least AllanAccumulator::kMinDifferences differences.
struct AllanResult {
  std::vector<double> tau_s;                       ///< averaging times, 2^k * tau0, ascending
  std::array<std::vector<double>, 3> adev_arcsec;  ///< ADEV per body axis x, y, z at tau_s[i]
  std::vector<std::uint64_t> differences;          ///< D_k at tau_s[i] (confidence ~ 1/sqrt(2 D_k))
};

class AllanAccumulator {
 public:
  /// Fewest block-mean differences for a level to be published. Two would already define a
  /// variance, but with D differences ADEV has a relative uncertainty of ~1/sqrt(2 D): 3 is the
  /// least that keeps the last point from being a single-difference coin toss (~50 %).
  static constexpr std::uint64_t kMinDifferences = 3;

  /// tau0_s: the nominal sample period (seconds, > 0).
  explicit AllanAccumulator(double tau0_s);

  /// One sample's error (body axes, radians), in the current reference.
  void add(const Vec3& e_rad);

  /// The reference the errors are taken about moved: every later sample is given as
  /// e + delta_rad for the same physical error. Shifts the blocks in progress and the previous
  /// block means by the same constant, so that no difference (and no result) changes.
  void shift(const Vec3& delta_rad);

  /// A real interruption of the series (long gap, reconnect): blocks in progress are dropped
  /// and no difference will straddle this point. Differences accumulated so far are kept.
  void break_continuity();

  AllanResult result() const;

  double tau0_s() const { return tau0_s_; }
  std::uint64_t count() const { return n_; }  ///< samples added
  /// Octave levels allocated so far: floor(log2(longest contiguous run)) + 1 (memory bound).
  std::size_t levels() const { return levels_.size(); }

 private:
  struct Level {
    Vec3 carry = Vec3::Zero();  ///< sum of a complete 2^k block awaiting its partner, rad
    bool has_carry = false;
    Vec3 prev_mean = Vec3::Zero();  ///< mean of the previous complete block of the segment, rad
    bool has_prev = false;
    Vec3 sum_sq_diff = Vec3::Zero();  ///< sum (ybar_{j+1} - ybar_j)^2, rad^2
    std::uint64_t differences = 0;
  };

  /// A complete block of 2^k samples whose sum is block_sum, at level k.
  void complete_block(std::size_t k, const Vec3& block_sum);

  double tau0_s_;
  std::uint64_t n_ = 0;
  std::vector<Level> levels_;
};

}  // namespace nightsky
