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

void FrameAccumulator::Candidates::insert(const Vec3& d_i, double value) {
  if (size < kCandidates) {
    d[size] = d_i;
    key[size] = value;
    ++size;
  } else {
    std::size_t worst = 0;
    for (std::size_t i = 1; i < size; ++i)
      if (key[i] < key[worst]) worst = i;
    d[worst] = d_i;
    key[worst] = value;
  }
  refresh_floor();
}

void FrameAccumulator::Candidates::refresh_floor() {
  if (size < kCandidates) {
    floor = -1e300;
    return;
  }
  floor = key[0];
  for (std::size_t i = 1; i < size; ++i) floor = std::min(floor, key[i]);
}

FrameAccumulator::FrameAccumulator(std::size_t exact_capacity, double reanchor_rad)
    : exact_capacity_(std::max<std::size_t>(exact_capacity, 2)), reanchor_rad_(reanchor_rad) {
  exact_.reserve(exact_capacity_);
  // Eigen's fixed-size types are not zeroed by value-initialisation of the arrays.
  for (std::size_t k = 0; k < 3; ++k) {
    S1_[k].setZero();
    S2_[k].setZero();
    S1x_[k].setZero();
  }
}

std::array<double, FrameAccumulator::kExtremes> FrameAccumulator::extreme_values(const Vec3& e) {
  const double x = e.x(), y = e.y(), z = e.z();
  // +x -x +y -y +z -z, then |e x u_k| for k = x, y, z.
  return {x,
          -x,
          y,
          -y,
          z,
          -z,
          std::sqrt(y * y + z * z),
          std::sqrt(z * z + x * x),
          std::sqrt(x * x + y * y)};
}

double FrameAccumulator::extreme_value(std::size_t j, const Vec3& e) {
  return extreme_values(e)[j];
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
  anchored_ = true;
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
  const Mat3 D = M * A_.transpose();
  const Vec3 d = -so3_log(D);
  Bd_ += D - Mat3::Identity();
  sd_ += d;
  Sdd_ += d * d.transpose();
  for (std::size_t k = 0; k < 3; ++k) {
    const auto ki = static_cast<Eigen::Index>(k);
    const auto a = static_cast<Eigen::Index>((k + 1) % 3),
               b = static_cast<Eigen::Index>((k + 2) % 3);
    // Exact axis angle: row k of D is a unit vector, |row x u_k| = hypot(D_ka, D_kb).
    const double sa = D(ki, a), sb = D(ki, b), sin_t = std::sqrt(sa * sa + sb * sb);
    const double ck = D(ki, ki);
    if (ck > 0.0 && sin_t < 1e-3) {
      S0_[k] += asin_small(sin_t);
    } else {
      S0_[k] += std::atan2(sin_t, ck);
    }
    // theta_k ~ |P d| with P = I - u u^T: only components a, b. Gradient g = P d / |P d|,
    // Hessian (P - g g^T) / |P d|, i.e. in the (a, b) plane [[g_b^2, -g_a g_b], [., g_a^2]] / r.
    const double da = d[a], db = d[b];
    const double r = std::sqrt(da * da + db * db);
    if (r > 1e-13) {
      const double ga = da / r, gb = db / r;
      S1_[k][a] += ga;
      S1_[k][b] += gb;
      S2_[k](a, a) += gb * gb / r;
      S2_[k](b, b) += ga * ga / r;
      S2_[k](a, b) -= ga * gb / r;
      S2_[k](b, a) -= ga * gb / r;
      Vec3 g = Vec3::Zero();
      g[a] = ga;
      g[b] = gb;
      S1x_[k] += g.cross(d);
    }
  }
  const Vec3 e_now = d - sd_ / static_cast<double>(n_);
  const std::array<double, kExtremes> v = extreme_values(e_now);
  for (std::size_t j = 0; j < kExtremes; ++j) extremes_[j].offer(d, v[j]);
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
  for (std::size_t k = 0; k < 3; ++k) {
    S0_[k] += -c.dot(S1_[k]) + 0.5 * c.dot(S2_[k] * c) + 0.5 * c.dot(S1x_[k]);
    S1_[k] -= S2_[k] * c;
  }
  Sdd_ = L * Sdd_ * L.transpose() - L * sd_ * c.transpose() - c * sd_.transpose() * L.transpose() +
         n * c * c.transpose();
  sd_ = L * sd_ - n * c;
  Bd_ = Bd_ * Q + n * Qm1;
  for (std::size_t j = 0; j < kExtremes; ++j) {
    Candidates& cand = extremes_[j];
    for (std::size_t i = 0; i < cand.size; ++i) {
      cand.d[i] = -so3_log(so3_exp(-cand.d[i]) * Q);
      cand.key[i] = extreme_value(j, cand.d[i]);
    }
    cand.refresh_floor();
  }
  A_ = so3_exp(-c) * A_;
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
  return -so3_log(M * A_.transpose()) - sd_ / static_cast<double>(n_);
}

ErrorFigures FrameAccumulator::figures() const {
  if (!anchored_) return exact_figures(exact_);
  ErrorFigures f;
  f.count = n_;
  const double n = static_cast<double>(n_);
  const Vec3 c = frame_offset();
  const Mat3 L = Mat3::Identity() - 0.5 * skew(c);
  const Mat3 Q = so3_exp(c);
  f.C_body_itrs_opt = so3_exp(-c) * A_;
  const Vec3 se = L * sd_ - n * c;
  const Mat3 See = L * Sdd_ * L.transpose() - L * sd_ * c.transpose() -
                   c * sd_.transpose() * L.transpose() + n * c * c.transpose();
  constexpr double a2 = kArcsecPerRad * kArcsecPerRad;
  std::array<double, 3> max_e{}, max_angle{};
  for (std::size_t j = 0; j < kExtremes; ++j) {
    const Candidates& cand = extremes_[j];
    for (std::size_t i = 0; i < cand.size; ++i) {
      const Mat3 D = so3_exp(-cand.d[i]) * Q;  // M R^T
      if (j < 6) {
        const double ek = std::abs((-so3_log(D))[static_cast<Eigen::Index>(j / 2)]);
        max_e[j / 2] = std::max(max_e[j / 2], ek);
      } else {
        max_angle[j - 6] = std::max(max_angle[j - 6], axis_angle(D, j - 6));
      }
    }
  }
  for (std::size_t k = 0; k < 3; ++k) {
    const auto ki = static_cast<Eigen::Index>(k);
    f.error[k] =
        stats_from_sums(n_, se[ki] * kArcsecPerRad, See(ki, ki) * a2, max_e[k] * kArcsecPerRad);
    const double s0 = S0_[k] - c.dot(S1_[k]) + 0.5 * c.dot(S2_[k] * c) + 0.5 * c.dot(S1x_[k]);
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
