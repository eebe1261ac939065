// The optimal Earth-fixed frame and the error statistics about it, incrementally
// (method.md section 4).
//
//   R = C_body_itrs_opt = polar factor of B = sum_i M_i          (exact Wahba solution, eq. 19)
//   e_i = -log(M_i R^T)                                          (body axes, radians)
//
// The figures are defined about the *final* R, which keeps moving as samples arrive, yet memory
// must not grow with the number of samples. The accumulator therefore works in two phases:
//
// 1. Exact phase (the first `exact_capacity` samples): every M_i is kept and the figures are the
//    exact two-pass computation over them.
// 2. Anchored phase: sums are kept relative to an anchor frame A (initially the exact R of the
//    first phase). With d_i = -log(M_i A^T) and R = exp(-[c x]) A, BCH gives to third order
//        e_i = L d_i - c,   L = I - [c x]/2          (residual ~ |d|^2 |c| / 12 < 1e-12 rad)
//    so the first and second moments of e follow exactly from sum d and sum d d^T. The paper's
//    axis angles theta_k(e) (eq. 4-6; ~ |e x u_k|) are not polynomial: their sums are carried as a
//    second-order Taylor expansion in c (sum f, sum grad f, sum Hessian f), whose error is
//    O(|c|^3 / sigma^2) per sample; the anchor is moved to the current R whenever |c| exceeds
//    `reanchor_rad` (default 1e-7 rad = 0.02"), which keeps that error below 1e-6 relative.
//    Max |value| is kept exactly for a few candidates per series (largest at insertion) whose
//    d vectors are stored and re-evaluated exactly about the final R.
// tests/unit/estimator compare every figure against an independent two-pass implementation.
#pragma once

#include "nightsky/estimator/layer.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "nightsky/core/linalg.hpp"
#include "nightsky/estimator/series_stats.hpp"

namespace nightsky {

struct CrossBoresight {
  double rms_arcsec = 0.0;
  double three_sigma_arcsec = 0.0;  ///< 3 * sqrt(std_x^2 + std_y^2)
};

/// Every figure of one set of samples about its optimal frame.
struct ErrorFigures {
  std::uint64_t count = 0;
  Mat3 C_body_itrs_opt = Mat3::Identity();          ///< R
  std::array<std::optional<SeriesStats>, 3> error;  ///< e_x, e_y, e_z (roll)
  std::optional<CrossBoresight> cross_boresight;
  std::array<std::optional<SeriesStats>, 3> axis_angle;  ///< alpha, beta, epsilon (eq. 4-6)
};

/// The exact two-pass computation over a set of M_i (used for the exact phase and for windows).
ErrorFigures exact_figures(std::span<const Mat3> M_body_itrs);
/// The same over M_i = at(i), i < n: for samples kept in another container (no copy).
ErrorFigures exact_figures(std::size_t n, const std::function<const Mat3&(std::size_t)>& at);

class FrameAccumulator {
 public:
  explicit FrameAccumulator(std::size_t exact_capacity = 4096, double reanchor_rad = 1e-7);

  void add(const Mat3& M_body_itrs);
  std::uint64_t count() const { return n_; }

  /// Error of M about the current optimal frame (first-order in the frame's motion: used for the
  /// outlier gate, where 0.02" does not matter). Requires count() > 0.
  Vec3 current_error(const Mat3& M_body_itrs) const;
  /// The current optimal frame (exact polar factor). Requires count() > 0.
  Mat3 current_frame() const;
  ErrorFigures figures() const;

  std::uint64_t reanchor_count() const { return reanchors_; }

 private:
  static constexpr std::size_t kCandidates = 8;
  static constexpr std::size_t kExtremes = 9;  ///< +x -x +y -y +z -z, angle x y z

  struct Candidates {
    std::array<Vec3, kCandidates> d;
    std::array<double, kCandidates> key;
    std::size_t size = 0;
    double floor = -1e300;  ///< smallest key once full: values below it are not kept
    void offer(const Vec3& d_i, double value) {
      if (value > floor) insert(d_i, value);
    }
    void insert(const Vec3& d_i, double value);
    void refresh_floor();
  };

  void fold_exact_phase();
  void add_anchored(const Mat3& M);
  void reanchor();
  /// c with R = exp(-[c x]) A (exact polar factor of the anchored sum).
  Vec3 frame_offset() const;
  static double extreme_value(std::size_t j, const Vec3& e);
  /// extreme_value(j, e) for every j.
  static std::array<double, kExtremes> extreme_values(const Vec3& e);

  std::size_t exact_capacity_;
  double reanchor_rad_;
  std::uint64_t n_ = 0;
  std::vector<Mat3> exact_;  ///< phase 1 samples; empty in phase 2
  Mat3 sum_exact_ = Mat3::Zero();
  bool anchored_ = false;
  // Phase 2 state, all relative to the anchor A_.
  Mat3 A_ = Mat3::Identity();
  Mat3 Bd_ = Mat3::Zero();      ///< sum (M_i A^T - I)
  Vec3 sd_ = Vec3::Zero();      ///< sum d_i
  Mat3 Sdd_ = Mat3::Zero();     ///< sum d_i d_i^T
  std::array<double, 3> S0_{};  ///< sum theta_k(d_i)
  std::array<Vec3, 3> S1_{};    ///< sum grad theta_k
  std::array<Mat3, 3> S2_{};    ///< sum Hessian theta_k
  std::array<Vec3, 3> S1x_{};   ///< sum grad theta_k x d_i (BCH cross term)
  std::array<Candidates, kExtremes> extremes_;
  std::uint64_t reanchors_ = 0;
};

}  // namespace nightsky
