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
//    so the first and second moments of e follow exactly from sum d and sum d d^T; the anchor is
//    moved to the current R whenever |c| exceeds `reanchor_rad` (0.02") to keep |c| small there.
//
//    The paper's axis angles theta_k(e) ~ |P_k e| (eq. 4-6, P_k = I - u_k u_k^T) are not
//    polynomial, and the final R may sit far (tens of arcsec under a mount drift or a slow
//    periodic error) from the frame a sample was first compared with, so no per-sample Taylor
//    expansion about an arrival-time frame survives the frame's later motion (samples cross the
//    cone apex of |P e|). Instead every sample's error about one fixed frame G (the exact phase's
//    R, never moved) is binned, per axis k, in the plane of (e_a, e_b), a = k+1, b = k+2:
//      - a 128 x 128 grid of cells of h = sigma/8 (sigma: the white part of that component, from
//        successive differences in the exact phase; +-8 sigma) that follows the current frame;
//        cells it leaves fold (exactly, by their moments) into coarser grids (x2 per level)
//        centred on G, so a sample binned far from the frame of its time is still resolved to
//        ~1/64 of its distance from G (a drift leaves its leading samples there, and the final
//        R later); 128 x 128 x 56 B = 0.9 MB per grid (a 64 x 64 grid is cheaper in cache but
//        leaves an 8"/h drift night's 3-sigma at 94 % of the tolerance, against 10 % here);
//      - per cell: count, sum of the 3-D errors about G (the centroid, taken through the BCH
//        map to the final frame) and the in-plane second moments (the scatter about it).
//    At the end sum_i |P_k e_i| = sum over cells of n (|p| + tr(H Sigma) / 2), p the centroid's
//    projection about the final R, H the Hessian of |.| at p, for cells at least 4 cell widths
//    from the apex (error (h / r)^4 per sample); cells nearer are integrated numerically over
//    their area as uniform rectangles of the cell's own scatter (error ~ h (h / sigma)^2 per
//    sample, on the ~10 % of samples there). Both stay below ~2e-5 relative for the mean
//    (tests/unit/estimator: drift, slow periodic errors, gaps). Memory is fixed by the grid
//    sizes (3 fine grids, and the coarse levels a night reaches, allocated on first use), not by
//    the number of samples.
//
//    Max |value| (errors and axis angles) about the final R: the sample farthest from any point
//    along a direction is a vertex of the convex hull of the samples, so per axis plane the
//    extreme sample in each of 64 directions (every 5.6 deg, incl. +-a, +-b) is kept with its
//    full error about G, and the maximum is taken over them, re-evaluated exactly about the
//    final R. The frame may move anywhere inside the hull; the kept set misses the true
//    farthest sample only when that hull vertex's normal cone falls between two directions,
//    and even then by less than 1 - cos(2.8 deg) = 1.2e-3 relative (and typically not at all:
//    a cloud's hull has ~15-30 vertices with wide normal cones).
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
  static constexpr std::size_t kDirections = 64;  ///< per axis plane, multiple of 4
  static constexpr std::size_t kGrid = 128;       ///< cells per side, every level
  static constexpr std::size_t kLevels = 10;  ///< 0: fine, following R; 1+: x2 coarser each, on G
  static constexpr double kLevelFactor = 2.0;

  /// A cell: count, sum of the 3-D errors about G, and sums of the in-plane products
  /// (p_a^2, p_a p_b, p_b^2), so that the centroid and the scatter about it are exact.
  struct Cell {
    double n = 0.0;
    std::array<double, 3> s{};
    double saa = 0.0, sab = 0.0, sbb = 0.0;
  };
  struct Plane {
    std::size_t a = 0, b = 0;   ///< the components of e spanning the plane of axis k
    double ha = 0.0, hb = 0.0;  ///< level-0 cell sizes, rad
    double inv_ha = 0.0, inv_hb = 0.0;
    std::int64_t oa = 0, ob = 0;                    ///< level-0 global index of its cell (0, 0)
    std::vector<Cell> fine;                         ///< kGrid^2
    std::array<std::vector<Cell>, kLevels> coarse;  ///< [1..kLevels): allocated on use
    // Hull support: for direction j, the sample with the largest u_j . p seen (about G).
    std::array<double, kDirections> support;
    std::array<Vec3, kDirections> extreme;
    std::size_t extremes = 0;                       ///< 0 until the first sample
    double oa_in = 0.0, ob_in = 0.0, r_in2 = -1.0;  ///< an ellipse inside every support line
  };

  void fold_exact_phase();
  void add_anchored(const Mat3& M);
  void reanchor();
  /// c with R = exp(-[c x]) A (exact polar factor of the anchored sum).
  Vec3 frame_offset() const;
  /// Bins d_G (error about G) into plane k.
  void bin(Plane& pl, const Vec3& dG);
  void add_coarse(Plane& pl, double pa, double pb, const Cell& c);
  void offer_extreme(Plane& pl, double pa, double pb, const Vec3& dG);
  void refresh_inner_ellipse(Plane& pl, double ca, double cb);
  /// Moves plane k's fine grid to centre (ca, cb), folding the cells it leaves into coarse ones.
  void recenter(Plane& pl, double ca, double cb);
  /// sum over the samples of |P_k e| about R = exp(-[cG x]) G, rad (P_k: the plane's axis).
  double axis_angle_sum(const Plane& pl, const Vec3& cG) const;

  std::size_t exact_capacity_;
  double reanchor_rad_;
  std::uint64_t n_ = 0;
  std::vector<Mat3> exact_;  ///< phase 1 samples; empty in phase 2
  Mat3 sum_exact_ = Mat3::Zero();
  bool anchored_ = false;
  // Phase 2 state, relative to the anchor A_.
  Mat3 A_ = Mat3::Identity();
  Mat3 Bd_ = Mat3::Zero();   ///< sum (M_i A^T - I)
  Vec3 sd_ = Vec3::Zero();   ///< sum d_i
  Mat3 Sdd_ = Mat3::Zero();  ///< sum d_i d_i^T
  // The fixed frame G of the bins and extremes, and A = exp(-[aG x]) G.
  Mat3 G_ = Mat3::Identity();
  Vec3 aG_ = Vec3::Zero();
  std::array<Plane, 3> planes_;
  std::uint64_t reanchors_ = 0;
  // current_error() of the sample about to be added computes D = M A^T and its log, which
  // add_anchored() needs too: kept for one sample (the same values, so the same bits), valid
  // while A_ is unchanged.
  struct Memo {
    bool valid = false;
    Mat3 M, D;
    Vec3 d;
  };
  mutable Memo memo_;
};

}  // namespace nightsky
