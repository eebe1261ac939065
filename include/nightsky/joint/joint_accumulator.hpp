// Several trackers on one mount: each tracker's own noise, the common part, and the pair figures
// (the N-cornered hat, docs/method.md section 11), incrementally over paired epochs.
//
// Input: epochs, each one accepted sample M_k = C_body_itrs of every tracker k (paired within
// max_skew_s by epoch_pairing.hpp). At the end, each tracker's final optimal frame R_k (its own
// estimator's, over all its accepted samples).
//   e_k = -log(M_k R_k^T) (body axes),  u_k = R_k^T e_k (ITRS axes),  u = [u_1; ...; u_N]
// Every figure is a variance of a linear combination of u, so it is tr(W Cov(u)) for a 3N x 3N
// symmetric weight W, i.e. N/(N-1) times the mean over the epochs of the quadratic form
// y_i = (u_i - mean)^T W (u_i - mean):
//   - pair (j, k): D_jk = Cov(u_j - u_k) (the common part cancels); its std per ITRS axis;
//   - own, three or more: S = least squares of D_jk = S_j + S_k over the pairs, element by
//     element (S_1 = (D_12 + D_13 - D_23) / 2 for three); two: S_1 = S_2 = D_12 / 2 (the stated
//     assumption of equal trackers); per body axis a, w^T S_k w with w = R_k^T e_a;
//   - common: C = mean_k (Cov(u_k) - S_k), per ITRS axis and per east/north/up axis;
//   - check: Cov(u_k) - S_k - C per body axis (zero when single = own + common).
// Uncertainty (method.md section 11): the estimate's spread over time blocks, batch means with the
// lag rule of section 9 (estimator/variance_interval.hpp's batch_means_variance_of_mean), so that
// slow or correlated errors widen the interval as they must. A significant variance (estimate
// above 1.96 of its standard error) gets the chi-square interval with the effective number of
// samples 2 f^2 / Var(f) (Satterthwaite, as section 9's N_eff); otherwise the std is null and the
// figure is an upper bound, sqrt(max(f, 0) + 1.96 se): never a negative or imaginary std.
//
// Bounded memory and exact figures. The final R_k is known only at the end, so each u_k is kept
// relative to an anchor A_k (the optimal frame of tracker k's first 64 paired samples): d_k =
// -log(M_k A_k^T). With R_k = exp(-[c_k x]) A_k, BCH gives e_k = L_k d_k - c_k, L_k = I - [c_k x] /
// 2 (residual |d|^2 |c| / 12, below 1e-11 rad for errors of a hundred arcsec and |c| ~ sigma / 8),
// so u is an affine map of x = [d_1; ...; d_N], and sums of x and x x^T per block transform
// exactly. At most max_blocks blocks are kept (adjacent pairs merged as the block length doubles,
// as estimator/variance_interval.hpp): memory depends on N and max_blocks, not on the night. The
// inter-boresight angles are computed exactly per epoch (atan2 of the boresights' cross and dot
// products), with running sums for mean and std and their extremes for the largest deviation;
// the relative frame's drift is the least-squares slope of u_j - u_k against time.
#pragma once

#include "nightsky/joint/layer.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/estimator/variance_interval.hpp"

namespace nightsky {

/// One variance figure of the hat (radians squared inside; std in radians).
struct HatFigure {
  double variance = 0.0;     ///< the estimate f, rad^2 (may be negative)
  double variance_se = 0.0;  ///< its standard error from the batch means, rad^2
  double n_eff = 0.0;        ///< 2 f^2 / Var(f), clamped to [2, N]; 0 when not significant
  bool significant = false;  ///< f > 1.96 se: std and ci95 are set, else upper_bound
  std::optional<double> std_rad;
  std::optional<StdInterval> ci95_rad;
  std::optional<double> upper_bound_rad;
};

struct PairFigures {
  std::size_t a = 0, b = 0;
  Vec3 relative_std_rad = Vec3::Zero();  ///< std of u_a - u_b per ITRS axis
  double angle_mean_rad = 0.0;           ///< inter-boresight angle
  double angle_std_rad = 0.0;
  double angle_max_abs_dev_rad = 0.0;  ///< about the mean
  double drift_rad_per_s = 0.0;        ///< |slope of u_a - u_b|, least squares
  Vec3 drift_vector_rad_per_s = Vec3::Zero();
};

struct JointFigures {
  std::uint64_t epochs = 0;
  std::size_t trackers = 0;
  bool equal_trackers_assumed = false;  ///< two trackers: own = D / 2
  /// Per tracker, per body axis (x, y, z): own noise.
  std::vector<std::array<HatFigure, 3>> own;
  /// Per tracker, per body axis: the std of its errors over the paired epochs (single tracker).
  std::vector<Vec3> single_paired_std_rad;
  /// Per tracker, per body axis: Cov(u_k) - S_k - C in the body axis (rad^2) and its standard
  /// error; the check single = own + common.
  std::vector<std::array<std::pair<double, double>, 3>> check_residual;
  std::array<HatFigure, 3> common_itrs;                ///< x, y, z
  std::optional<std::array<HatFigure, 3>> common_enu;  ///< east, north, up (site known)
  std::vector<PairFigures> pairs;                      ///< (0,1), (0,2), ..., (1,2), ...
  std::vector<Vec3> boresight_itrs;                    ///< R_k^T e_z
  double max_boresight_separation_rad = 0.0;
};

class JointAccumulator {
 public:
  static constexpr std::size_t kDefaultMaxBlocks = 1024;

  /// trackers >= 2; max_blocks even, >= 8.
  explicit JointAccumulator(std::size_t trackers, std::size_t max_blocks = kDefaultMaxBlocks);

  /// One paired epoch: M[k] = C_body_itrs of tracker k at its time tag t[k].
  void add(std::span<const Mat3> M_body_itrs, std::span<const UtcNs> t);

  std::uint64_t epochs() const { return n_ + warm_t_.size() / trackers_; }
  std::size_t trackers() const { return trackers_; }
  /// Anchors on the epochs so far if the first kWarmEpochs have not all come (the end of a short
  /// night); first_t() and last_t() are set from then on.
  void flush() {
    if (anchor_.empty() && !warm_t_.empty()) start();
  }
  std::optional<UtcNs> first_t() const { return first_t_; }
  std::optional<UtcNs> last_t() const { return last_t_; }

  /// The figures about the final frames R_body_itrs[k]; C_enu_itrs when the site is known.
  /// Requires epochs() >= 2.
  JointFigures result(std::span<const Mat3> R_body_itrs,
                      const std::optional<Mat3>& C_enu_itrs = std::nullopt) const;

 private:
  using VecX = Eigen::VectorXd;
  using MatX = Eigen::MatrixXd;
  struct Block {
    std::uint64_t n = 0;
    VecX s;  ///< sum x
    MatX q;  ///< sum x x^T (lower triangle maintained by rank updates; symmetrised on use)
  };
  struct AngleSums {
    double first = 0.0;  ///< the first epoch's angle (sums are about it)
    double s = 0.0, ss = 0.0;
    double min = 0.0, max = 0.0;
  };

  static constexpr std::size_t kWarmEpochs = 64;

  void start();
  void add_anchored(std::span<const Mat3> M, std::span<const UtcNs> t);
  void push_block();
  Block fresh_block() const;
  /// The covariance of u = T x + t0 over the epochs, and each full block's scatter about the
  /// mean (result()).
  void u_moments(const MatX& T, const VecX& t0, MatX& cov, std::vector<MatX>& Pb) const;

  std::size_t trackers_;
  std::size_t dim_;
  std::size_t max_blocks_;
  std::uint64_t n_ = 0;
  std::uint64_t block_length_ = 1;
  std::vector<Block> blocks_;
  Block cur_;
  std::vector<Mat3> anchor_;  ///< A_k, set after the first kWarmEpochs epochs
  std::vector<Mat3> warm_M_;  ///< those epochs until then (epoch-major)
  std::vector<UtcNs> warm_t_;
  VecX x_;  ///< scratch
  // Time: seconds since the first epoch (mean of the epoch's tags), for the drift slopes.
  std::optional<UtcNs> first_t_, last_t_;
  double st_ = 0.0, stt_ = 0.0;
  VecX stx_;  ///< sum t x
  std::vector<AngleSums> angles_;
};

}  // namespace nightsky
