#include "nightsky/joint/joint_accumulator.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace nightsky {

namespace {

/// Two-sided 95 % normal quantile: the significance of a hat variance and its upper bound.
constexpr double kZ95 = 1.959963984540054;

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

/// The epochs' u (every tracker's error about its final frame, 3N): their covariance and, per
/// full block, the scatter about the global mean, P_b = sum_b (u - mu)(u - mu)^T.
struct Spread {
  MatX cov;
  std::vector<MatX> Pb;
  std::uint64_t block_length;
  std::uint64_t n;
};

/// f = tr(W cov) and its standard error from the block spread (block_y: scratch, one a block).
HatFigure hat_figure(const MatX& W, const Spread& sp, std::vector<double>& block_y) {
  const double dn = static_cast<double>(sp.n);
  HatFigure h;
  h.variance = W.cwiseProduct(sp.cov).sum();
  for (std::size_t b = 0; b < sp.Pb.size(); ++b) block_y[b] = W.cwiseProduct(sp.Pb[b]).sum();
  const auto var_mean = batch_means_variance_of_mean(block_y, sp.block_length, sp.n);
  const double var_f = var_mean ? *var_mean * (dn / (dn - 1.0)) * (dn / (dn - 1.0))
                                : std::numeric_limits<double>::infinity();
  h.variance_se = std::sqrt(std::max(var_f, 0.0));
  h.significant = h.variance > kZ95 * h.variance_se && std::isfinite(h.variance_se);
  if (h.significant) {
    const double sd = std::sqrt(h.variance);
    h.n_eff = var_f > 0.0 ? std::clamp(2.0 * h.variance * h.variance / var_f, 2.0, dn) : dn;
    h.std_rad = sd;
    h.ci95_rad = std_interval(sd, h.n_eff, 0.95);
  } else {
    h.upper_bound_rad = std::sqrt(std::max(h.variance, 0.0) + kZ95 * h.variance_se);
  }
  return h;
}

/// The weights W (3N x 3N) whose tr(W cov) is a figure along a direction w (ITRS): a tracker's
/// own noise, its single-tracker variance and the common part.
class Weights {
 public:
  Weights(std::size_t nt, const Spread& sp, std::vector<double>& block_y)
      : d_(static_cast<Eigen::Index>(3 * nt)), sp_(sp), block_y_(block_y) {
    for (std::size_t j = 0; j < nt; ++j)
      for (std::size_t k = j + 1; k < nt; ++k) pairs_.emplace_back(j, k);
    // Least squares D_p = S_j + S_k: coefficients (A^T A)^-1 A^T (N x P); two trackers: D / 2.
    coef_ = MatX(static_cast<Eigen::Index>(nt), static_cast<Eigen::Index>(pairs_.size()));
    if (nt == 2) {
      coef_ << 0.5, 0.5;
    } else {
      MatX A = MatX::Zero(static_cast<Eigen::Index>(pairs_.size()), static_cast<Eigen::Index>(nt));
      for (std::size_t p = 0; p < pairs_.size(); ++p) {
        A(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(pairs_[p].first)) = 1.0;
        A(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(pairs_[p].second)) = 1.0;
      }
      coef_ = (A.transpose() * A).inverse() * A.transpose();
    }
  }

  /// The tracker pairs (j < k), in order.
  const std::vector<std::pair<std::size_t, std::size_t>>& pairs() const { return pairs_; }

  /// The 3N vector with w in tracker k's place.
  VecX slot(std::size_t k, const Vec3& w) const {
    VecX g = VecX::Zero(d_);
    g.segment<3>(static_cast<Eigen::Index>(3 * k)) = w;
    return g;
  }

  /// Tracker k's own noise along w.
  MatX own(std::size_t k, const Vec3& w) const {
    MatX W = MatX::Zero(d_, d_);
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      const double a = coef_(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(p));
      if (a == 0.0) continue;
      const VecX g = slot(pairs_[p].first, w) - slot(pairs_[p].second, w);
      W += a * g * g.transpose();
    }
    return W;
  }

  /// Tracker k's single-tracker variance along w.
  MatX single(std::size_t k, const Vec3& w) const {
    const VecX g = slot(k, w);
    return MatX(g * g.transpose());
  }

  /// The common part along w: for three trackers mean_k (Cov(u_k) - S_k) is the mean of the
  /// pairwise cross-covariances Cov(w.u_j, w.u_k) (their own errors are independent, so only c
  /// remains); with two it is that one cross-covariance, which needs no equal-trackers
  /// assumption. The pairs are weighted by the inverse of their batch-means variance, so that a
  /// direction in which some trackers are noisy (their roll axis) is measured by the quieter
  /// ones.
  MatX common(const Vec3& w) const {
    std::vector<MatX> Wp;
    std::vector<double> inv_var;
    bool all_positive = true;
    for (const auto& [j, k] : pairs_) {
      Wp.push_back(cross(j, k, w));
      const double se = hat_figure(Wp.back(), sp_, block_y_).variance_se;
      all_positive = all_positive && se > 0.0 && std::isfinite(se);
      inv_var.push_back(se > 0.0 ? 1.0 / (se * se) : 0.0);
    }
    double total = 0.0;
    for (double v : inv_var) total += v;
    MatX W = MatX::Zero(d_, d_);
    for (std::size_t p = 0; p < Wp.size(); ++p)
      W += (all_positive ? inv_var[p] / total : 1.0 / static_cast<double>(Wp.size())) * Wp[p];
    return W;
  }

 private:
  MatX cross(std::size_t j, std::size_t k, const Vec3& w) const {
    const VecX gj = slot(j, w), gk = slot(k, w);
    return MatX(0.5 * (gj * gk.transpose() + gk * gj.transpose()));
  }

  Eigen::Index d_;
  std::vector<std::pair<std::size_t, std::size_t>> pairs_;
  MatX coef_;
  const Spread& sp_;
  std::vector<double>& block_y_;
};

}  // namespace

JointAccumulator::JointAccumulator(std::size_t trackers, std::size_t max_blocks)
    : trackers_(trackers), dim_(3 * trackers), max_blocks_(max_blocks) {
  assert(trackers >= 2);
  assert(max_blocks >= 8 && max_blocks % 2 == 0);
  blocks_.reserve(max_blocks_);
  cur_ = fresh_block();
  x_ = VecX::Zero(static_cast<Eigen::Index>(dim_));
  stx_ = VecX::Zero(static_cast<Eigen::Index>(dim_));
  angles_.resize(trackers_ * (trackers_ - 1) / 2);
}

JointAccumulator::Block JointAccumulator::fresh_block() const {
  Block b;
  const auto d = static_cast<Eigen::Index>(dim_);
  b.s = VecX::Zero(d);
  b.q = MatX::Zero(d, d);
  return b;
}

void JointAccumulator::push_block() {
  blocks_.push_back(std::move(cur_));
  cur_ = fresh_block();
  if (blocks_.size() < max_blocks_) return;
  // Full: merge adjacent pairs, the block length doubles (K back to max_blocks / 2).
  for (std::size_t j = 0; j < max_blocks_ / 2; ++j) {
    Block& a = blocks_[2 * j];
    const Block& b = blocks_[2 * j + 1];
    a.n += b.n;
    a.s += b.s;
    a.q += b.q;
    if (j != 2 * j) blocks_[j] = std::move(a);
  }
  blocks_.resize(max_blocks_ / 2);
  block_length_ *= 2;
}

void JointAccumulator::add(std::span<const Mat3> M, std::span<const UtcNs> t) {
  assert(M.size() == trackers_ && t.size() == trackers_);
  if (anchor_.empty()) {
    // The anchors are the optimal frames of the first kWarmEpochs epochs (their errors' mean
    // is then within sigma / 8 of the final frame's, which keeps the BCH residual negligible).
    warm_M_.insert(warm_M_.end(), M.begin(), M.end());
    warm_t_.insert(warm_t_.end(), t.begin(), t.end());
    if (warm_t_.size() / trackers_ >= kWarmEpochs) start();
    return;
  }
  add_anchored(M, t);
}

void JointAccumulator::start() {
  const std::size_t n = warm_t_.size() / trackers_;
  anchor_.assign(trackers_, Mat3::Zero());
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < trackers_; ++k) anchor_[k] += warm_M_[i * trackers_ + k];
  for (Mat3& A : anchor_) A = nearest_rotation(A);
  std::vector<Mat3> M;
  std::vector<UtcNs> t;
  M.swap(warm_M_);
  t.swap(warm_t_);
  for (std::size_t i = 0; i < n; ++i)
    add_anchored(std::span<const Mat3>(M).subspan(i * trackers_, trackers_),
                 std::span<const UtcNs>(t).subspan(i * trackers_, trackers_));
}

void JointAccumulator::add_anchored(std::span<const Mat3> M, std::span<const UtcNs> t) {
  // The epoch's time: the mean of its tags (about the first tracker's, to stay in integers).
  double offset_s = 0.0;
  for (std::size_t k = 1; k < trackers_; ++k) offset_s += seconds_between(t[0], t[k]);
  offset_s /= static_cast<double>(trackers_);
  if (n_ == 0) first_t_ = UtcNs{t[0].ns + static_cast<std::int64_t>(std::llround(offset_s * 1e9))};
  last_t_ = UtcNs{t[0].ns + static_cast<std::int64_t>(std::llround(offset_s * 1e9))};
  const double ts = seconds_between(*first_t_, t[0]) + offset_s;
  for (std::size_t k = 0; k < trackers_; ++k)
    x_.segment<3>(static_cast<Eigen::Index>(3 * k)) = -so3_log(M[k] * anchor_[k].transpose());
  cur_.s += x_;
  cur_.q.selfadjointView<Eigen::Lower>().rankUpdate(x_);
  stx_ += ts * x_;
  st_ += ts;
  stt_ += ts * ts;
  // Inter-boresight angles, exactly: the boresight (body +Z) in ITRS is row 2 of M.
  std::size_t p = 0;
  for (std::size_t j = 0; j < trackers_; ++j) {
    const Vec3 bj = M[j].row(2).transpose();
    for (std::size_t k = j + 1; k < trackers_; ++k, ++p) {
      const Vec3 bk = M[k].row(2).transpose();
      const double angle = std::atan2(bj.cross(bk).norm(), bj.dot(bk));
      AngleSums& a = angles_[p];
      if (n_ == 0) {
        a.first = angle;
        a.min = a.max = angle;
      }
      const double dv = angle - a.first;
      a.s += dv;
      a.ss += dv * dv;
      a.min = std::min(a.min, angle);
      a.max = std::max(a.max, angle);
    }
  }
  ++n_;
  if (++cur_.n == block_length_) push_block();
}

void JointAccumulator::u_moments(const MatX& T, const VecX& t0, MatX& cov,
                                 std::vector<MatX>& Pb) const {
  struct UBlock {
    double n;
    VecX s;
    MatX q;
  };
  const auto to_u = [&](const Block& b) {
    UBlock u;
    u.n = static_cast<double>(b.n);
    const MatX q = b.q.selfadjointView<Eigen::Lower>();
    const VecX Ts = T * b.s;
    u.s = Ts + u.n * t0;
    u.q = T * q * T.transpose() + Ts * t0.transpose() + t0 * Ts.transpose() +
          u.n * t0 * t0.transpose();
    return u;
  };
  std::vector<UBlock> ub;
  ub.reserve(blocks_.size() + 1);
  for (const Block& b : blocks_) ub.push_back(to_u(b));
  const UBlock tail = to_u(cur_);
  const double dn = static_cast<double>(n_);
  VecX su = tail.s;
  MatX qu = tail.q;
  for (const UBlock& b : ub) {
    su += b.s;
    qu += b.q;
  }
  const VecX mu = su / dn;
  const MatX P = qu - dn * mu * mu.transpose();
  cov = P / (dn - 1.0);
  // Per full block, the scatter about the global mean: P_b = sum_b (u - mu)(u - mu)^T.
  Pb.reserve(ub.size());
  for (const UBlock& b : ub)
    Pb.push_back(b.q - b.s * mu.transpose() - mu * b.s.transpose() + b.n * mu * mu.transpose());
}

JointFigures JointAccumulator::result(std::span<const Mat3> R,
                                      const std::optional<Mat3>& C_enu_itrs) const {
  assert(R.size() == trackers_);
  if (anchor_.empty()) {
    // Still in the first epochs: anchor on what there is (a copy; this one keeps waiting).
    JointAccumulator copy = *this;
    if (!copy.warm_t_.empty()) copy.start();
    return copy.result(R, C_enu_itrs);
  }
  assert(n_ >= 2);
  const auto d = static_cast<Eigen::Index>(dim_);
  const std::size_t nt = trackers_;
  // u = T x + t0 (header): per tracker T_k = R_k^T L_k, t0_k = -R_k^T c_k.
  MatX T = MatX::Zero(d, d);
  VecX t0 = VecX::Zero(d);
  std::vector<Mat3> Tk(nt);
  for (std::size_t k = 0; k < nt; ++k) {
    const Vec3 c = -so3_log(R[k] * anchor_[k].transpose());
    const Mat3 L = Mat3::Identity() - 0.5 * skew(c);
    Tk[k] = R[k].transpose() * L;
    const auto o = static_cast<Eigen::Index>(3 * k);
    T.block<3, 3>(o, o) = Tk[k];
    t0.segment<3>(o) = -(R[k].transpose() * c);
  }
  Spread sp{MatX(), {}, block_length_, n_};
  u_moments(T, t0, sp.cov, sp.Pb);
  const MatX& cov = sp.cov;
  std::vector<double> block_y(sp.Pb.size());
  const auto figure = [&](const MatX& W) { return hat_figure(W, sp, block_y); };
  const Weights weights(nt, sp, block_y);
  const auto& pairs = weights.pairs();

  JointFigures out;
  out.epochs = n_;
  out.trackers = nt;
  out.equal_trackers_assumed = nt == 2;
  out.own.resize(nt);
  out.single_paired_std_rad.resize(nt);
  out.check_residual.resize(nt);
  for (std::size_t k = 0; k < nt; ++k) {
    out.boresight_itrs.push_back(R[k].row(2).transpose());
    for (int a = 0; a < 3; ++a) {
      const Vec3 w = R[k].row(a).transpose();  // body axis a in ITRS
      out.own[k][static_cast<std::size_t>(a)] = figure(weights.own(k, w));
      const MatX Ws = weights.single(k, w);
      out.single_paired_std_rad[k][a] = std::sqrt(std::max(Ws.cwiseProduct(cov).sum(), 0.0));
      const HatFigure r = figure(Ws - weights.own(k, w) - weights.common(w));
      out.check_residual[k][static_cast<std::size_t>(a)] = {r.variance, r.variance_se};
    }
  }
  for (int a = 0; a < 3; ++a)
    out.common_itrs[static_cast<std::size_t>(a)] = figure(weights.common(Vec3::Unit(a)));
  if (C_enu_itrs) {
    std::array<HatFigure, 3> enu;
    for (int a = 0; a < 3; ++a)
      enu[static_cast<std::size_t>(a)] = figure(weights.common(C_enu_itrs->row(a).transpose()));
    out.common_enu = enu;
  }
  // Pairs: relative std per ITRS axis, the angle's statistics, the drift slope.
  const double dn = static_cast<double>(n_);
  const double denom_t = stt_ - st_ * st_ / dn;
  VecX sx = cur_.s;
  for (const Block& b : blocks_) sx += b.s;
  const VecX slope_x = denom_t > 0.0 ? VecX((stx_ - st_ * sx / dn) / denom_t) : VecX::Zero(d);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const auto [j, k] = pairs[p];
    PairFigures pf;
    pf.a = j;
    pf.b = k;
    for (int a = 0; a < 3; ++a) {
      const VecX g = weights.slot(j, Vec3::Unit(a)) - weights.slot(k, Vec3::Unit(a));
      pf.relative_std_rad[a] = std::sqrt(std::max(g.dot(cov * g), 0.0));
    }
    const AngleSums& as = angles_[p];
    pf.angle_mean_rad = as.first + as.s / dn;
    pf.angle_std_rad = std::sqrt(std::max((as.ss - as.s * as.s / dn) / (dn - 1.0), 0.0));
    pf.angle_max_abs_dev_rad = std::max(as.max - pf.angle_mean_rad, pf.angle_mean_rad - as.min);
    const Vec3 sj = Tk[j] * slope_x.segment<3>(static_cast<Eigen::Index>(3 * j));
    const Vec3 sk = Tk[k] * slope_x.segment<3>(static_cast<Eigen::Index>(3 * k));
    pf.drift_vector_rad_per_s = sj - sk;
    pf.drift_rad_per_s = pf.drift_vector_rad_per_s.norm();
    const double sep = std::atan2(out.boresight_itrs[j].cross(out.boresight_itrs[k]).norm(),
                                  out.boresight_itrs[j].dot(out.boresight_itrs[k]));
    out.max_boresight_separation_rad = std::max(out.max_boresight_separation_rad, sep);
    out.pairs.push_back(pf);
  }
  return out;
}

}  // namespace nightsky
