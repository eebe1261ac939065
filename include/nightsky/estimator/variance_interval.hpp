// Effective sample size N_eff and the 95 % confidence interval of a standard deviation
// (method.md section 9), incrementally and over an explicit series.
//
// What is estimated. For an error series e_i (one axis), s^2 = sum (e_i - mean)^2 / (N - 1).
// Writing y_i = (e_i - mean)^2, s^2 = N/(N-1) * mean(y), so Var(s^2) follows from the variance of
// the mean of y, which batch means measure without assuming independence:
//   - the samples are cut into K blocks of b consecutive samples; z_j = mean of y over block j;
//   - G = c_0 + 2 sum_k c_k, c_k the autocovariance of z at lag k, summed over lags until c_k
//     first drops to its noise level 2 c_0 / sqrt(K) (method.md section 9's "until rho first
//     drops below zero", with zero read as "indistinguishable from zero"; applied to the block
//     means it adds back what correlation reaches across block boundaries, so b need not be
//     much longer than the correlation time; for b >> correlation time G = c_0, plain batch
//     means);
//   - Var(mean y) = b G / N,  Var(s^2) = (N/(N-1))^2 Var(mean y),
//   - N_eff = 2 s^4 / Var(s^2), clamped to [2, N].
// The chi-square interval with nu = N_eff - 1 degrees of freedom is the distribution whose
// variance 2 sigma^4 / nu is the measured Var(s^2) (Satterthwaite's moment match). That is the
// kurtosis-free choice: Var(s^2) is measured, not derived from the autocorrelation of e through
// the Gaussian identity rho_y = rho_e^2 (N / (1 + 2 sum rho_e^2), method.md section 9's
// formula, is exact only for Gaussian errors). Heavy tails (residues of misidentified stars below
// the outlier gate) widen the interval as they should; light tails (a sinusoid-like error)
// would give 2 s^4 / Var(s^2) > N and are capped at N, which is conservative. For white Gaussian
// errors N_eff = N up to the estimate's noise (~ sqrt(2 / K) in Var(s^2)).
//
// Bounded memory. At most `max_blocks` blocks are kept; when full, adjacent pairs are merged
// and the block length doubles, so K stays in [max_blocks / 2, max_blocks] once N >= max_blocks
// and the memory does not grow with N. Each block keeps sum d and sum d d^T of its samples, not
// of y: the errors about the final frame are e_i = L d_i - c (frame_accumulator.hpp; L, c are
// known only at query time), and both sums transform exactly under that affine map, while the
// block sums of y follow from them: sum_blk (e - m)^2 = sum_blk e^2 - 2 m sum_blk e + n_blk m^2.
// add() costs a handful of floating-point additions (O(1) amortised: a merge of all blocks
// happens once per doubling of N).
//
// Precision: the second-moment sums are raw (about the anchor, not the mean), so s^2 carries a
// relative rounding error of ~1e-16 (mean / std)^2: negligible for d about the frame
// accumulator's anchor (|mean d| < 0.02" after re-anchoring, std of arcseconds), and the
// explicit-series form subtracts its first element for the same reason.
//
// The published std is the frame accumulator's; its interval is std_interval(std, n_eff) with
// this n_eff (the std here is the same quantity from the same sums, for the tests and for the
// windows).
#pragma once

#include "nightsky/estimator/layer.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "nightsky/core/linalg.hpp"

namespace nightsky {

/// Two-sided confidence interval of a standard deviation, in the unit of the std.
struct StdInterval {
  double lower = 0.0;
  double upper = 0.0;
};

/// A standard deviation with its effective sample size and 95 % interval (method.md section 9).
struct StdWithInterval {
  std::uint64_t count = 0;  ///< N samples
  double std_dev = 0.0;     ///< (N - 1) standard deviation, unit of the input (radians)
  double n_eff = 0.0;       ///< effective independent samples for the variance, 2 <= n_eff <= N
  StdInterval ci95;         ///< std_interval(std_dev, n_eff, 0.95)
};

/// Per body axis x, y, z, and the cross-boresight combination sqrt(std_x^2 + std_y^2).
/// The cross-boresight n_eff counts independent *values* of the summed variance: each sample
/// gives two (e_x, e_y), so it is capped at 2 N, not N (for white, isotropic Gaussian errors
/// (N-1)(s_x^2 + s_y^2) / sigma^2 is chi-square with 2 (N - 1) degrees of freedom).
struct StdIntervals {
  std::array<std::optional<StdWithInterval>, 3> axis;  ///< nullopt when N < 2
  std::optional<StdWithInterval> cross_boresight;      ///< nullopt when N < 2
};

/// Regularized lower incomplete gamma function P(a, x) = gamma(a, x) / Gamma(a), a > 0, x >= 0
/// (series for x < a + 1, Lentz continued fraction for Q = 1 - P beyond). ~1e-14 relative for
/// a up to ~1e3; beyond, the prefactor x^a e^-x / Gamma(a) carries ~a * 1e-16 of cancellation.
double regularized_gamma_p(double a, double x);

/// Inverse of the standard normal CDF, 0 < p < 1 (Acklam's rational approximation, ~1e-9,
/// refined by one Halley step on erfc: full double precision).
double normal_quantile(double p);

/// p-quantile of the chi-square distribution with dof > 0 degrees of freedom (non-integer
/// allowed), 0 < p < 1: x with P(dof / 2, x / 2) = p. Wilson-Hilferty start, then safeguarded
/// Newton iteration on P; relative accuracy ~1e-12.
double chi2_quantile(double p, double dof);

/// [std sqrt((n_eff-1) / chi2_{(1+conf)/2}), std sqrt((n_eff-1) / chi2_{(1-conf)/2})] with
/// n_eff - 1 degrees of freedom (method.md section 9). Requires n_eff > 1, 0 < confidence < 1.
StdInterval std_interval(double std, double n_eff, double confidence = 0.95);

/// Var(mean y) of a series y_1..y_N from its per-block sums (K = block_y.size() complete blocks
/// of b samples each): batch means, the autocovariance of the block means added over lags while
/// it stays above its noise level 2 c_0 / sqrt(K) (the rule above), Var = b G / N. nullopt with
/// fewer than 2 blocks. Shared by StdIntervalAccumulator and the joint (several-tracker) figures,
/// whose estimates are means of quadratic forms of the errors.
std::optional<double> batch_means_variance_of_mean(std::span<const double> block_y, std::uint64_t b,
                                                   std::uint64_t n);

/// The accumulator of section 9's statistics, fed one 3-vector per accepted sample.
///
/// Use from the estimator (frame_accumulator.hpp's anchored phase): feed the same d_i it adds to
/// its sums (d_i = -log(M_i A^T), radians, about the anchor A); when it re-anchors with offset c,
/// call change_anchor(I - [c x]/2, c) so that the stored blocks follow (the same affine map it
/// applies to its own sum d d^T); at query time call result(I - [c x]/2, c) with c its current
/// frame_offset(). The std's are then those of e_i = L d_i - c, i.e. about the final frame; the
/// figures are in radians (scale std and ci95 by kArcsecPerRad; n_eff is unit-free).
/// In its exact phase (before fold_exact_phase()) there are no d_i yet: take std_intervals() of
/// the exact errors of the stored M_i instead; the fold replays them through add_anchored(), which
/// feeds them here in order, so the accumulator is complete from then on.
/// Fed errors directly (about a fixed frame), call result() with the defaults.
/// result() is O(K) (docs/performance.md): a query, not a per-sample call.
class StdIntervalAccumulator {
 public:
  /// K in [1024, 2048] once N >= 2048: the batch-means estimate of Var(s^2) then has a relative
  /// noise of ~ sqrt(2 / K) < 4.5 % for white errors, the lag threshold 2 / sqrt(K) is <= 6 %
  /// (what a white night can add by chance, and the least correlation counted), and correlation
  /// times down to N / 2048 samples are resolved by lags. 2048 blocks are 160 KiB; add() does
  /// not depend on it, result() is O(K) per counted lag.
  static constexpr std::size_t kDefaultMaxBlocks = 2048;

  /// max_blocks: even, >= 8.
  explicit StdIntervalAccumulator(std::size_t max_blocks = kDefaultMaxBlocks);

  /// One sample's vector d (radians). O(1) amortised, no allocation.
  void add(const Vec3& d) {
    const double x = d.x(), y = d.y(), z = d.z();
    cur_.s[0] += x;
    cur_.s[1] += y;
    cur_.s[2] += z;
    cur_.q[0] += x * x;
    cur_.q[1] += x * y;
    cur_.q[2] += x * z;
    cur_.q[3] += y * y;
    cur_.q[4] += y * z;
    cur_.q[5] += z * z;
    ++n_;
    if (++cur_.n == block_length_) push_block();
  }

  /// The stored vectors become L d - c (a change of the reference frame, applied exactly to
  /// every block). O(max_blocks).
  void change_anchor(const Mat3& L, const Vec3& c);

  /// The figures of e_i = L d_i - c for every sample added (L near identity, c small).
  StdIntervals result(const Mat3& L = Mat3::Identity(), const Vec3& c = Vec3::Zero()) const;

  std::uint64_t count() const { return n_; }
  std::uint64_t block_length() const { return block_length_; }  ///< b, a power of two
  std::size_t full_blocks() const { return blocks_.size(); }    ///< K

 private:
  /// Sums over one block's samples: n, sum d (x, y, z), sum d d^T (xx xy xz yy yz zz).
  struct Block {
    std::uint64_t n = 0;
    std::array<double, 3> s{};
    std::array<double, 6> q{};
  };

  void push_block();
  static Block transformed(const Block& blk, const Mat3& L, const Vec3& c);

  std::size_t max_blocks_;
  std::uint64_t n_ = 0;
  std::uint64_t block_length_ = 1;
  std::vector<Block> blocks_;  ///< complete blocks of block_length_ samples each, in time order
  Block cur_;                  ///< the block in progress (cur_.n < block_length_)
};

/// The same computation over an explicit series of error vectors (rolling windows, computed
/// exactly from stored samples): the series is fed, in order, to a StdIntervalAccumulator with
/// the same max_blocks, after subtracting its first element (which leaves every figure
/// unchanged and keeps the second-moment sums well conditioned whatever the series' offset), so
/// it gives the accumulator's answer on the same data, up to rounding.
StdIntervals std_intervals(std::span<const Vec3> e,
                           std::size_t max_blocks = StdIntervalAccumulator::kDefaultMaxBlocks);

}  // namespace nightsky
