#include "nightsky/estimator/frame_accumulator.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "nightsky/core/units.hpp"

namespace nightsky {

namespace {

const Vec3& unit(std::size_t k) {
  static const std::array<Vec3, 3> u = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  return u[k];
}

/// Exact paper axis angle between row k of D = M R^T and u_k (eq. 4-6, by atan2).
double axis_angle(const Mat3& D, std::size_t k) {
  return angle_between(D.row(static_cast<Eigen::Index>(k)).transpose(), unit(k));
}

/// exp([phi x]) - I without forming I + small (keeps the small part's relative precision).
Mat3 so3_exp_minus_identity(const Vec3& phi) {
  const double t2 = phi.squaredNorm();
  double a, b;
  if (t2 < 1e-8) {
    a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
    b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
  } else {
    const double t = std::sqrt(t2);
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  const Mat3 K = skew(phi);
  return a * K + b * (K * K);
}

struct Accum {
  double sum = 0.0, sum_sq = 0.0, max_abs = 0.0;
};

}  // namespace

ErrorFigures exact_figures(std::span<const Mat3> Ms) {
  return exact_figures(Ms.size(), [&Ms](std::size_t i) -> const Mat3& { return Ms[i]; });
}

ErrorFigures exact_figures(std::size_t n, const std::function<const Mat3&(std::size_t)>& at) {
  ErrorFigures f;
  f.count = n;
  if (n == 0) return f;
  Mat3 B = Mat3::Zero();
  for (std::size_t i = 0; i < n; ++i) B += at(i);
  const Mat3 R = nearest_rotation(B);
  f.C_body_itrs_opt = R;
  std::array<Accum, 3> err, ang;
  for (std::size_t i = 0; i < n; ++i) {
    const Mat3 D = at(i) * R.transpose();
    const Vec3 e = -so3_log(D) * kArcsecPerRad;
    for (std::size_t k = 0; k < 3; ++k) {
      const double ek = e[static_cast<Eigen::Index>(k)];
      err[k].sum += ek;
      err[k].sum_sq += ek * ek;
      err[k].max_abs = std::max(err[k].max_abs, std::abs(ek));
      const double a = axis_angle(D, k) * kArcsecPerRad;
      ang[k].sum += a;
      ang[k].sum_sq += a * a;
      ang[k].max_abs = std::max(ang[k].max_abs, a);
    }
  }
  for (std::size_t k = 0; k < 3; ++k) {
    f.error[k] = stats_from_sums(f.count, err[k].sum, err[k].sum_sq, err[k].max_abs);
    f.axis_angle[k] = stats_from_sums(f.count, ang[k].sum, ang[k].sum_sq, ang[k].max_abs);
  }
  if (f.error[0] && f.error[1]) {
    const double dn = static_cast<double>(f.count);
    f.cross_boresight =
        CrossBoresight{std::sqrt((err[0].sum_sq + err[1].sum_sq) / dn),
                       3.0 * std::hypot(f.error[0]->std_arcsec, f.error[1]->std_arcsec)};
  }
  return f;
}

namespace {

/// Unit directions of the hull support, every 2 pi / kDirections (incl. 0, 90, 180, 270 deg).
template <std::size_t K>
struct Directions {
  std::array<double, K> c{}, s{};
  Directions() {
    for (std::size_t j = 0; j < K; ++j) {
      const double t = 2.0 * kPi * static_cast<double>(j) / static_cast<double>(K);
      c[j] = std::cos(t);
      s[j] = std::sin(t);
    }
    // Exact axes, so the error components' own extremes (+-a, +-b) are among the directions.
    for (std::size_t q = 0; q < 4; ++q) {
      const std::size_t j = q * K / 4;
      c[j] = q == 0 ? 1.0 : (q == 2 ? -1.0 : 0.0);
      s[j] = q == 1 ? 1.0 : (q == 3 ? -1.0 : 0.0);
    }
  }
};

std::int64_t cell_index(double x, double inv_h) {
  return static_cast<std::int64_t>(std::floor(x * inv_h));
}

/// sum over n samples spread with (in-plane) covariance (saa, sab, sbb) about the point p of
/// |x|: second-order expansion of |.| about p, valid while |p| is at least a few widths.
double spread_norm_far(double pa, double pb, double saa, double sab, double sbb) {
  const double r = std::sqrt(pa * pa + pb * pb);
  const double ga = pa / r, gb = pb / r;
  // |x| ~ r + g.(x - p) + (x - p)^T (I - g g^T) (x - p) / (2 r); the linear term averages out.
  return r + (saa * gb * gb - 2.0 * sab * ga * gb + sbb * ga * ga) / (2.0 * r);
}

/// Mean of |x| over the rectangle of widths (wa, wb) centred on p, midpoint rule on 16 x 16
/// sub-cells (for a cell near the cone apex, where no expansion holds; the kink costs at most
/// a sub-cell's width on the one sub-cell that holds it).
double spread_norm_near(double pa, double pb, double wa, double wb) {
  constexpr int kQ = 16;
  double sum = 0.0;
  for (int i = 0; i < kQ; ++i) {
    const double xa = pa + wa * ((static_cast<double>(i) + 0.5) / kQ - 0.5);
    for (int j = 0; j < kQ; ++j) {
      const double xb = pb + wb * ((static_cast<double>(j) + 0.5) / kQ - 0.5);
      sum += std::sqrt(xa * xa + xb * xb);
    }
  }
  return sum / (kQ * kQ);
}

}  // namespace

FrameAccumulator::FrameAccumulator(std::size_t exact_capacity, double reanchor_rad)
    : exact_capacity_(std::max<std::size_t>(exact_capacity, 2)), reanchor_rad_(reanchor_rad) {
  exact_.reserve(exact_capacity_);
}

void FrameAccumulator::add(const Mat3& M) {
  ++n_;
  if (!anchored_) {
    exact_.push_back(M);
    sum_exact_ += M;
    if (exact_.size() >= exact_capacity_) fold_exact_phase();
    return;
  }
  add_anchored(M);
  if ((sd_ / static_cast<double>(n_)).norm() > reanchor_rad_) reanchor();
}

void FrameAccumulator::fold_exact_phase() {
  A_ = nearest_rotation(sum_exact_);
  memo_.valid = false;
  G_ = A_;
  aG_.setZero();
  anchored_ = true;
  // Cell sizes: sigma / 8 of each component's white part (successive differences / sqrt 2,
  // insensitive to slow terms), or 1/32 of its whole spread when that is larger (a noise-free
  // drift), never below 1e-9 rad.
  Vec3 sum = Vec3::Zero(), sum_sq = Vec3::Zero(), diff_sq = Vec3::Zero(), prev = Vec3::Zero();
  for (std::size_t i = 0; i < exact_.size(); ++i) {
    const Vec3 d = -so3_log(exact_[i] * G_.transpose());
    sum += d;
    sum_sq += d.cwiseProduct(d);
    if (i > 0) diff_sq += (d - prev).cwiseProduct(d - prev);
    prev = d;
  }
  const double m = static_cast<double>(exact_.size());
  Vec3 h;
  for (Eigen::Index c = 0; c < 3; ++c) {
    const double white = std::sqrt(diff_sq[c] / (2.0 * (m - 1.0)));
    const double spread = std::sqrt(std::max(0.0, sum_sq[c] / m - (sum[c] / m) * (sum[c] / m)));
    h[c] = std::max({white / 8.0, spread / 32.0, 1e-9});
  }
  for (std::size_t k = 0; k < 3; ++k) {
    Plane& pl = planes_[k];
    pl.a = (k + 1) % 3;
    pl.b = (k + 2) % 3;
    pl.ha = h[static_cast<Eigen::Index>(pl.a)];
    pl.hb = h[static_cast<Eigen::Index>(pl.b)];
    pl.inv_ha = 1.0 / pl.ha;
    pl.inv_hb = 1.0 / pl.hb;
    pl.oa = -static_cast<std::int64_t>(kGrid / 2);
    pl.ob = -static_cast<std::int64_t>(kGrid / 2);
    pl.fine.assign(kGrid * kGrid, Cell{});
    pl.extremes = 0;
  }
  [[maybe_unused]] const std::uint64_t n = n_;
  n_ = 0;
  for (const Mat3& M : exact_) {
    ++n_;
    add_anchored(M);
  }
  assert(n_ == n);
  exact_.clear();
  exact_.shrink_to_fit();
  reanchor();
}

void FrameAccumulator::add_anchored(const Mat3& M) {
  const bool memo = memo_.valid && memo_.M == M;
  memo_.valid = false;
  const Mat3 D = memo ? memo_.D : Mat3(M * A_.transpose());
  const Vec3 d = memo ? memo_.d : Vec3(-so3_log(D));
  Bd_ += D - Mat3::Identity();
  sd_ += d;
  Sdd_ += d * d.transpose();
  // The error about G: M G^T = exp(-[d x]) exp(-[aG x]) = exp(-[dG x]) with, by BCH,
  // dG = d + aG - d x aG / 2 (third-order residual < 1e-12 rad for |d|, |aG| < 1e-3).
  const Vec3 dG = d + aG_ - 0.5 * d.cross(aG_);
  for (Plane& pl : planes_) {
    bin(pl, dG);
    offer_extreme(pl, dG[static_cast<Eigen::Index>(pl.a)], dG[static_cast<Eigen::Index>(pl.b)], dG);
  }
}

void FrameAccumulator::bin(Plane& pl, const Vec3& dG) {
  const double pa = dG[static_cast<Eigen::Index>(pl.a)], pb = dG[static_cast<Eigen::Index>(pl.b)];
  const std::int64_t ia = cell_index(pa, pl.inv_ha) - pl.oa;
  const std::int64_t ib = cell_index(pb, pl.inv_hb) - pl.ob;
  constexpr auto g = static_cast<std::int64_t>(kGrid);
  Cell* c = nullptr;
  Cell one;
  if (ia >= 0 && ia < g && ib >= 0 && ib < g) {
    c = &pl.fine[static_cast<std::size_t>(ia * g + ib)];
  } else {
    c = &one;
  }
  c->n += 1.0;
  c->s[0] += dG.x();
  c->s[1] += dG.y();
  c->s[2] += dG.z();
  c->saa += pa * pa;
  c->sab += pa * pb;
  c->sbb += pb * pb;
  if (c == &one) add_coarse(pl, pa, pb, one);
}

void FrameAccumulator::add_coarse(Plane& pl, double pa, double pb, const Cell& from) {
  constexpr auto g = static_cast<std::int64_t>(kGrid);
  double f = 1.0;
  for (std::size_t lvl = 1; lvl < kLevels; ++lvl) {
    f *= kLevelFactor;
    std::int64_t ia = cell_index(pa, pl.inv_ha / f) + g / 2;
    std::int64_t ib = cell_index(pb, pl.inv_hb / f) + g / 2;
    const bool inside = ia >= 0 && ia < g && ib >= 0 && ib < g;
    if (!inside && lvl + 1 < kLevels) continue;
    // Beyond the last level (2^9 * 64 cells = 4096 sigma from G) the edge cells take the
    // sample; their moments stay exact, only the near-field integration would be coarse.
    ia = std::clamp<std::int64_t>(ia, 0, g - 1);
    ib = std::clamp<std::int64_t>(ib, 0, g - 1);
    std::vector<Cell>& level = pl.coarse[lvl];
    if (level.empty()) level.assign(kGrid * kGrid, Cell{});
    Cell& c = level[static_cast<std::size_t>(ia * g + ib)];
    c.n += from.n;
    for (std::size_t i = 0; i < 3; ++i) c.s[i] += from.s[i];
    c.saa += from.saa;
    c.sab += from.sab;
    c.sbb += from.sbb;
    return;
  }
}

void FrameAccumulator::offer_extreme(Plane& pl, double pa, double pb, const Vec3& dG) {
  static const Directions<kDirections> u;
  if (pl.extremes == 0) {
    for (std::size_t j = 0; j < kDirections; ++j) {
      pl.support[j] = u.c[j] * pa + u.s[j] * pb;
      pl.extreme[j] = dG;
    }
    pl.extremes = kDirections;
    refresh_inner_ellipse(pl, pa, pb);
    return;
  }
  // Inside the ellipse (semi-axes in the ratio of the cell sizes, i.e. of the two components'
  // sigmas) that lies within every support line: no direction's extreme changes. The common
  // case, also for a plane as elongated as (e_y, e_z) with a 10x larger roll noise.
  const double qa = (pa - pl.oa_in) * pl.inv_ha, qb = (pb - pl.ob_in) * pl.inv_hb;
  if (qa * qa + qb * qb <= pl.r_in2) return;
  int beyond = 0;
  for (std::size_t j = 0; j < kDirections; ++j)
    beyond |= static_cast<int>(u.c[j] * pa + u.s[j] * pb > pl.support[j]);
  if (beyond == 0) return;
  for (std::size_t j = 0; j < kDirections; ++j) {
    const double v = u.c[j] * pa + u.s[j] * pb;
    if (v > pl.support[j]) {
      pl.support[j] = v;
      pl.extreme[j] = dG;
    }
  }
  refresh_inner_ellipse(pl, pl.oa_in, pl.ob_in);
}

void FrameAccumulator::refresh_inner_ellipse(Plane& pl, double ca, double cb) {
  static const Directions<kDirections> u;
  pl.oa_in = ca;
  pl.ob_in = cb;
  // The ellipse ((x_a - ca) / ha)^2 + ((x_b - cb) / hb)^2 <= r^2 reaches r w_j along u_j,
  // w_j = |(ha u_ja, hb u_jb)|: the largest r inside every support line.
  double r = 1e300;
  for (std::size_t j = 0; j < kDirections; ++j) {
    const double w = std::hypot(pl.ha * u.c[j], pl.hb * u.s[j]);
    r = std::min(r, (pl.support[j] - (u.c[j] * ca + u.s[j] * cb)) / w);
  }
  pl.r_in2 = r > 0.0 ? r * r : -1.0;
}

void FrameAccumulator::recenter(Plane& pl, double ca, double cb) {
  constexpr auto g = static_cast<std::int64_t>(kGrid);
  const std::int64_t oa = cell_index(ca, pl.inv_ha) - g / 2;
  const std::int64_t ob = cell_index(cb, pl.inv_hb) - g / 2;
  std::vector<Cell> moved(kGrid * kGrid, Cell{});
  for (std::int64_t i = 0; i < g; ++i) {
    for (std::int64_t j = 0; j < g; ++j) {
      const Cell& c = pl.fine[static_cast<std::size_t>(i * g + j)];
      if (c.n == 0.0) continue;
      const std::int64_t ia = i + pl.oa - oa, ib = j + pl.ob - ob;
      if (ia >= 0 && ia < g && ib >= 0 && ib < g) {
        moved[static_cast<std::size_t>(ia * g + ib)] = c;
        continue;
      }
      // Folded, moments and all, into the coarse grids.
      add_coarse(pl, c.s[pl.a] / c.n, c.s[pl.b] / c.n, c);
    }
  }
  pl.fine.swap(moved);
  pl.oa = oa;
  pl.ob = ob;
}

Vec3 FrameAccumulator::frame_offset() const {
  // R = polar(sum M) = polar(n I + Bd) A, and polar(n I + Bd) = exp(-[c x]).
  const Mat3 P = nearest_rotation(static_cast<double>(n_) * Mat3::Identity() + Bd_);
  return -so3_log(P);
}

void FrameAccumulator::reanchor() {
  const Vec3 c = frame_offset();
  const double n = static_cast<double>(n_);
  const Mat3 L = Mat3::Identity() - 0.5 * skew(c);
  const Mat3 Qm1 = so3_exp_minus_identity(c);  // Q = A R^T = exp([c x])
  const Mat3 Q = Mat3::Identity() + Qm1;
  Sdd_ = L * Sdd_ * L.transpose() - L * sd_ * c.transpose() - c * sd_.transpose() * L.transpose() +
         n * c * c.transpose();
  sd_ = L * sd_ - n * c;
  Bd_ = Bd_ * Q + n * Qm1;
  A_ = so3_exp(-c) * A_;
  memo_.valid = false;
  aG_ = -so3_log(A_ * G_.transpose());
  // The fine grids and the inner ellipses follow the current frame (about G: aG).
  constexpr auto g = static_cast<std::int64_t>(kGrid);
  for (Plane& pl : planes_) {
    const double ca = aG_[static_cast<Eigen::Index>(pl.a)],
                 cb = aG_[static_cast<Eigen::Index>(pl.b)];
    const std::int64_t da = cell_index(ca, pl.inv_ha) - (pl.oa + g / 2);
    const std::int64_t db = cell_index(cb, pl.inv_hb) - (pl.ob + g / 2);
    if (std::abs(da) > g / 8 || std::abs(db) > g / 8) recenter(pl, ca, cb);
    refresh_inner_ellipse(pl, ca, cb);
  }
  ++reanchors_;
}

Mat3 FrameAccumulator::current_frame() const {
  assert(n_ > 0);
  if (!anchored_) return nearest_rotation(sum_exact_);
  return so3_exp(-frame_offset()) * A_;
}

Vec3 FrameAccumulator::current_error(const Mat3& M) const {
  assert(n_ > 0);
  if (!anchored_) return -so3_log(M * nearest_rotation(sum_exact_).transpose());
  memo_.M = M;
  memo_.D = M * A_.transpose();
  memo_.d = -so3_log(memo_.D);
  memo_.valid = true;
  return memo_.d - sd_ / static_cast<double>(n_);
}

double FrameAccumulator::axis_angle_sum(const Plane& pl, const Vec3& cG) const {
  // A cell's centroid m (about G) maps to the final frame by e = m - cG + m x cG / 2 (BCH, as
  // for the moments); the in-plane spread is unchanged to |cG| (< 1e-3) relative.
  const auto ia = static_cast<Eigen::Index>(pl.a), ib = static_cast<Eigen::Index>(pl.b);
  const auto term = [&](double n, const std::array<double, 3>& s, double saa, double sab,
                        double sbb, double wa, double wb, double cell) {
    const Vec3 m = Vec3(s[0], s[1], s[2]) / n;
    const Vec3 e = m - cG + 0.5 * m.cross(cG);
    const double pa = e[ia], pb = e[ib];
    if (pa * pa + pb * pb >= 16.0 * cell * cell) return n * spread_norm_far(pa, pb, saa, sab, sbb);
    return n * spread_norm_near(pa, pb, wa, wb);
  };
  const auto cell_sum = [&](const Cell& c, double cell) {
    const double ma = c.s[pl.a] / c.n, mb = c.s[pl.b] / c.n;
    const double saa = std::max(0.0, c.saa / c.n - ma * ma);
    const double sbb = std::max(0.0, c.sbb / c.n - mb * mb);
    const double sab = c.sab / c.n - ma * mb;
    // Near the apex: the points as a uniform rectangle of the same scatter.
    return term(c.n, c.s, saa, sab, sbb, std::sqrt(12.0 * saa), std::sqrt(12.0 * sbb), cell);
  };
  double sum = 0.0;
  for (const Cell& c : pl.fine)
    if (c.n > 0.0) sum += cell_sum(c, std::max(pl.ha, pl.hb));
  double f = 1.0;
  for (std::size_t lvl = 1; lvl < kLevels; ++lvl) {
    f *= kLevelFactor;
    for (const Cell& c : pl.coarse[lvl])
      if (c.n > 0.0) sum += cell_sum(c, f * std::max(pl.ha, pl.hb));
  }
  return sum;
}

ErrorFigures FrameAccumulator::figures() const {
  if (!anchored_) return exact_figures(exact_);
  ErrorFigures f;
  f.count = n_;
  const double n = static_cast<double>(n_);
  const Vec3 c = frame_offset();
  const Mat3 L = Mat3::Identity() - 0.5 * skew(c);
  const Mat3 R = so3_exp(-c) * A_;
  f.C_body_itrs_opt = R;
  const Vec3 cG = -so3_log(R * G_.transpose());
  const Vec3 se = L * sd_ - n * c;
  const Mat3 See = L * Sdd_ * L.transpose() - L * sd_ * c.transpose() -
                   c * sd_.transpose() * L.transpose() + n * c * c.transpose();
  constexpr double a2 = kArcsecPerRad * kArcsecPerRad;
  // Every kept extreme, exactly about the final R: M R^T = exp(-[dG x]) G R^T.
  const Mat3 GRt = G_ * R.transpose();
  std::array<double, 3> max_e{}, max_angle{};
  for (const Plane& pl : planes_) {
    for (std::size_t j = 0; j < pl.extremes; ++j) {
      const Mat3 D = so3_exp(-pl.extreme[j]) * GRt;
      const Vec3 e = -so3_log(D);
      for (std::size_t k = 0; k < 3; ++k) {
        max_e[k] = std::max(max_e[k], std::abs(e[static_cast<Eigen::Index>(k)]));
        max_angle[k] = std::max(max_angle[k], axis_angle(D, k));
      }
    }
  }
  for (std::size_t k = 0; k < 3; ++k) {
    const auto ki = static_cast<Eigen::Index>(k);
    f.error[k] =
        stats_from_sums(n_, se[ki] * kArcsecPerRad, See(ki, ki) * a2, max_e[k] * kArcsecPerRad);
    // theta_k = |P_k e| (1 + O(|e|^2)) (a rotation by |e| moves u_k by 2 asin(sin(|e|/2)
    // |P_k e|/|e|)): relative 1e-8 at 60".
    const double s0 = axis_angle_sum(planes_[k], cG);
    // theta_k^2 = |e|^2 - e_k^2 to O(|e|^4) (relative 1e-7 at 60").
    const double s2 = (See.trace() - See(ki, ki)) * a2;
    f.axis_angle[k] = stats_from_sums(n_, s0 * kArcsecPerRad, s2, max_angle[k] * kArcsecPerRad);
  }
  if (f.error[0] && f.error[1]) {
    f.cross_boresight =
        CrossBoresight{std::sqrt((See(0, 0) + See(1, 1)) * a2 / n),
                       3.0 * std::hypot(f.error[0]->std_arcsec, f.error[1]->std_arcsec)};
  }
  return f;
}

}  // namespace nightsky
