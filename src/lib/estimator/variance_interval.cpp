#include "nightsky/estimator/variance_interval.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "nightsky/core/units.hpp"

namespace nightsky {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// log of the prefactor x^a e^-x / Gamma(a) of the incomplete gamma series and fraction.
double log_gamma_prefactor(double a, double x) {
  return a * std::log(x) - x - std::lgamma(a);
}

/// P(a, x) by its series, x < a + 1 (Numerical Recipes 6.2.5): converges in O(sqrt(a)) terms.
double gamma_p_series(double a, double x) {
  double ap = a;
  double del = 1.0 / a;
  double sum = del;
  for (int n = 0; n < 100000; ++n) {
    ap += 1.0;
    del *= x / ap;
    sum += del;
    if (std::abs(del) < std::abs(sum) * kEps) break;
  }
  return sum * std::exp(log_gamma_prefactor(a, x));
}

/// Q(a, x) = 1 - P(a, x) by the modified Lentz continued fraction, x >= a + 1 (NR 6.2.7).
double gamma_q_fraction(double a, double x) {
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / kTiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -static_cast<double>(i) * (static_cast<double>(i) - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < kEps) break;
  }
  return std::exp(log_gamma_prefactor(a, x)) * h;
}

/// Index of (r, c) in Block::q (upper triangle xx xy xz yy yz zz).
constexpr std::size_t sym_index(std::size_t r, std::size_t c) {
  if (r > c) std::swap(r, c);
  return r == 0 ? c : (r == 1 ? 2 + c : 5);
}

/// N_eff = 2 s^4 / Var(s^2) from the per-block sums Y_j of y = (e - mean)^2 (header, method.md
/// section 9). full: the K complete blocks of b samples; total_y: sum of y over all N samples.
/// cap: the largest N_eff allowed (N, or 2 N for the cross-boresight sum).
double effective_n(std::span<const double> block_y, std::uint64_t b, double total_y,
                   std::uint64_t n, double cap) {
  const double dn = static_cast<double>(n);
  const double s2 = total_y / (dn - 1.0);
  if (!(s2 > 0.0)) return cap;
  const auto var_mean_y = batch_means_variance_of_mean(block_y, b, n);
  if (!var_mean_y) return cap;
  const double var_s2 = *var_mean_y * (dn / (dn - 1.0)) * (dn / (dn - 1.0));
  if (!(var_s2 > 0.0)) return cap;
  return std::clamp(2.0 * s2 * s2 / var_s2, std::min(2.0, cap), cap);
}

}  // namespace

std::optional<double> batch_means_variance_of_mean(std::span<const double> block_y, std::uint64_t b,
                                                   std::uint64_t n) {
  const std::size_t k_blocks = block_y.size();
  if (k_blocks < 2 || b == 0 || n == 0) return std::nullopt;
  const double dn = static_cast<double>(n);
  const double db = static_cast<double>(b);
  double zbar = 0.0;
  for (double y : block_y) zbar += y / db;
  zbar /= static_cast<double>(k_blocks);
  // Autocovariance of the block means at lag k (biased 1/K normalisation, as usual for a
  // spectral sum), added while it is positive (method.md section 9's truncation), where
  // "positive" means above its own sampling noise, ~c_0 / sqrt(K) for uncorrelated blocks: a
  // threshold of 2 c_0 / sqrt(K) stops white series at lag 1 in ~98 % of cases, whereas the
  // bare sign test adds a geometric run of noise lags (on white nights it inflated Var(s^2) by
  // up to 2.2x, the interval by 1.5x). For correlated series it leaves out only lags whose
  // correlation is below that level (<= 0.0625 with K >= 1024).
  const auto autocov = [&](std::size_t lag) {
    double acc = 0.0;
    for (std::size_t j = 0; j + lag < k_blocks; ++j)
      acc += (block_y[j] / db - zbar) * (block_y[j + lag] / db - zbar);
    return acc / static_cast<double>(k_blocks);
  };
  const double c0 = autocov(0);
  const double threshold = 2.0 * c0 / std::sqrt(static_cast<double>(k_blocks));
  double g = c0;
  for (std::size_t lag = 1; lag < k_blocks / 2; ++lag) {
    const double ck = autocov(lag);
    if (!(ck > threshold)) break;
    g += 2.0 * ck;
  }
  return db * g / dn;
}

double regularized_gamma_p(double a, double x) {
  assert(a > 0.0);
  if (!(x > 0.0)) return 0.0;
  if (x < a + 1.0) return gamma_p_series(a, x);
  return 1.0 - gamma_q_fraction(a, x);
}

double normal_quantile(double p) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549732539343734e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p > 1.0 - 0.02425) {
    const double q = std::sqrt(-2.0 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2.0 * kPi) * std::exp(0.5 * x * x);
  return x - u / (1.0 + 0.5 * x * u);
}

double chi2_quantile(double p, double dof) {
  assert(p > 0.0 && p < 1.0 && dof > 0.0);
  const double a = 0.5 * dof;
  // Start: Wilson-Hilferty, (x / nu)^(1/3) ~ normal with mean 1 - 2/(9 nu), variance 2/(9 nu);
  // for small dof in the lower tail it can go negative, where P(a, x/2) ~ (x/2)^a / Gamma(a+1)
  // gives the start instead.
  const double h = 2.0 / (9.0 * dof);
  const double t = 1.0 - h + normal_quantile(p) * std::sqrt(h);
  double x = dof * t * t * t;
  // Beyond 1e7 degrees of freedom Wilson-Hilferty's own error (O(dof^-3/2) relative, < 1e-12)
  // is below what the iteration would refine, and the series would need ~10 sqrt(dof) terms.
  if (dof > 1e7) return x;
  const double x_small = 2.0 * std::exp((std::log(p) + std::lgamma(a + 1.0)) / a);
  if (!(x > 0.0) || (dof < 2.0 && x_small < x)) x = x_small;
  // Newton on f(x) = P(a, x/2) - p, f'(x) = chi-square density, kept inside a bracket that
  // shrinks with every evaluation (bisection when a step leaves it: f is monotone).
  double lo = 0.0;
  double hi = std::numeric_limits<double>::infinity();
  for (int it = 0; it < 200; ++it) {
    const double f = regularized_gamma_p(a, 0.5 * x) - p;
    if (f == 0.0) break;
    if (f < 0.0) {
      lo = x;
    } else {
      hi = x;
    }
    const double pdf = 0.5 * std::exp((a - 1.0) * std::log(0.5 * x) - 0.5 * x - std::lgamma(a));
    double next = pdf > 0.0 ? x - f / pdf : x;
    if (!(next > lo && next < hi)) next = std::isinf(hi) ? 2.0 * x : 0.5 * (lo + hi);
    const double step = std::abs(next - x);
    x = next;
    if (step <= 1e-15 * x) break;
  }
  return x;
}

StdInterval std_interval(double std, double n_eff, double confidence) {
  assert(n_eff > 1.0 && confidence > 0.0 && confidence < 1.0);
  const double dof = n_eff - 1.0;
  const double tail = 0.5 * (1.0 - confidence);
  return {std * std::sqrt(dof / chi2_quantile(1.0 - tail, dof)),
          std * std::sqrt(dof / chi2_quantile(tail, dof))};
}

StdIntervalAccumulator::StdIntervalAccumulator(std::size_t max_blocks)
    : max_blocks_(std::max<std::size_t>(8, max_blocks + (max_blocks & 1U))) {
  blocks_.reserve(max_blocks_);
}

void StdIntervalAccumulator::push_block() {
  blocks_.push_back(cur_);
  cur_ = Block{};
  if (blocks_.size() < max_blocks_) return;
  // Full: merge adjacent pairs; the block length doubles (bounded memory, header).
  const std::size_t half = blocks_.size() / 2;
  for (std::size_t j = 0; j < half; ++j) {
    Block m = blocks_[2 * j];
    const Block& o = blocks_[2 * j + 1];
    m.n += o.n;
    for (std::size_t i = 0; i < 3; ++i) m.s[i] += o.s[i];
    for (std::size_t i = 0; i < 6; ++i) m.q[i] += o.q[i];
    blocks_[j] = m;
  }
  blocks_.resize(half);
  block_length_ *= 2;
}

StdIntervalAccumulator::Block StdIntervalAccumulator::transformed(const Block& blk, const Mat3& L,
                                                                  const Vec3& c) {
  // sum (L d - c) = L S1 - n c;  sum (L d - c)(L d - c)^T = L S2 L^T - L S1 c^T - c S1^T L^T
  // + n c c^T (the affine map of frame_accumulator.hpp, applied to the block's sums).
  const double n = static_cast<double>(blk.n);
  const Vec3 s1(blk.s[0], blk.s[1], blk.s[2]);
  Mat3 s2;
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t col = 0; col < 3; ++col)
      s2(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(col)) = blk.q[sym_index(r, col)];
  const Vec3 ls1 = L * s1;
  const Mat3 t2 =
      L * s2 * L.transpose() - ls1 * c.transpose() - c * ls1.transpose() + n * c * c.transpose();
  const Vec3 t1 = ls1 - n * c;
  Block out;
  out.n = blk.n;
  for (std::size_t i = 0; i < 3; ++i) out.s[i] = t1[static_cast<Eigen::Index>(i)];
  out.q = {t2(0, 0), t2(0, 1), t2(0, 2), t2(1, 1), t2(1, 2), t2(2, 2)};
  return out;
}

void StdIntervalAccumulator::change_anchor(const Mat3& L, const Vec3& c) {
  for (Block& blk : blocks_) blk = transformed(blk, L, c);
  cur_ = transformed(cur_, L, c);
}

StdIntervals StdIntervalAccumulator::result(const Mat3& L, const Vec3& c) const {
  StdIntervals out;
  if (n_ < 2) return out;
  const std::size_t k_blocks = blocks_.size();
  std::vector<Block> t;
  t.reserve(k_blocks + 1);
  for (const Block& blk : blocks_) t.push_back(transformed(blk, L, c));
  t.push_back(transformed(cur_, L, c));  // in the totals, not in the block-mean series
  const double dn = static_cast<double>(n_);
  std::array<double, 3> mean{};
  for (const Block& blk : t)
    for (std::size_t a = 0; a < 3; ++a) mean[a] += blk.s[a];
  for (double& m : mean) m /= dn;
  // Y_j per axis: sum over block j of (e - mean)^2 = sum e^2 - 2 mean sum e + n mean^2.
  std::array<std::vector<double>, 4> y;  // x, y, z, x + y
  std::array<double, 4> total{};
  for (auto& v : y) v.reserve(k_blocks);
  for (std::size_t j = 0; j < t.size(); ++j) {
    const Block& blk = t[j];
    const double nb = static_cast<double>(blk.n);
    std::array<double, 4> yj{};
    for (std::size_t a = 0; a < 3; ++a)
      yj[a] = blk.q[sym_index(a, a)] - 2.0 * mean[a] * blk.s[a] + nb * mean[a] * mean[a];
    yj[3] = yj[0] + yj[1];
    for (std::size_t a = 0; a < 4; ++a) {
      total[a] += yj[a];
      if (j < k_blocks) y[a].push_back(yj[a]);
    }
  }
  const auto figure = [&](std::size_t a, double cap) {
    StdWithInterval f;
    f.count = n_;
    f.std_dev = std::sqrt(std::max(total[a], 0.0) / (dn - 1.0));
    f.n_eff = effective_n(y[a], block_length_, total[a], n_, cap);
    f.ci95 = std_interval(f.std_dev, f.n_eff, 0.95);
    return f;
  };
  for (std::size_t a = 0; a < 3; ++a) out.axis[a] = figure(a, dn);
  out.cross_boresight = figure(3, 2.0 * dn);
  return out;
}

StdIntervals std_intervals(std::span<const Vec3> e, std::size_t max_blocks) {
  StdIntervalAccumulator acc(max_blocks);
  if (e.empty()) return acc.result();
  const Vec3 origin = e.front();
  for (const Vec3& v : e) acc.add(v - origin);
  return acc.result();
}

}  // namespace nightsky
