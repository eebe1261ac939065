#include "nightsky/estimator/error_classes.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/LU>

#include "nightsky/core/units.hpp"
#include "nightsky/estimator/variance_interval.hpp"

namespace nightsky {

ErrorClassTimescales tau_scales(double boresight_dec_rad, double pixel_scale_arcsec,
                                double fov_deg) {
  assert(std::abs(boresight_dec_rad) < kPi / 2.0);
  assert(pixel_scale_arcsec > 0.0 && fov_deg > 0.0);
  const double w_rad_s = kEraRateRadPerS * std::cos(boresight_dec_rad);
  return {arcsec_to_rad(pixel_scale_arcsec) / w_rad_s, fov_deg * kRadPerDeg / w_rad_s};
}

double boresight_dec_rad(const Mat3& C_body_itrs) {
  return std::asin(std::clamp(C_body_itrs(2, 2), -1.0, 1.0));
}

const char* to_key(ErrorClass c) {
  switch (c) {
    case ErrorClass::kTemporalNoise:
      return "temporal_noise";
    case ErrorClass::kPixelSpatial:
      return "pixel_spatial";
    case ErrorClass::kFovSpatial:
      return "fov_spatial";
    case ErrorClass::kSlow:
      return "slow";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// ErrorClassAccumulator

ErrorClassAccumulator::ErrorClassAccumulator(double nominal_period_s)
    : nominal_period_s_(nominal_period_s) {
  assert(nominal_period_s >= 0.0 && std::isfinite(nominal_period_s));
  levels_.reserve(40);  // 2^40 samples: no reallocation in any real night
}

void ErrorClassAccumulator::learn_period(double dt_s) {
  first_intervals_s_[first_interval_count_++] = dt_s;
  if (first_interval_count_ < kIntervalsForPeriod) return;
  auto mid = first_intervals_s_.begin() + kIntervalsForPeriod / 2;
  std::nth_element(first_intervals_s_.begin(), mid, first_intervals_s_.end());
  if (*mid > 0.0) nominal_period_s_ = *mid;
  first_interval_count_ = 0;  // retry on the next intervals if the median was not positive
}

void ErrorClassAccumulator::add(UtcNs t, const Vec3& e_rad) {
  assert(e_rad.allFinite());
  if (prev_t_) {
    const double dt_s = seconds_between(*prev_t_, t);
    if (nominal_period_s_ == 0.0) learn_period(dt_s);
    if (nominal_period_s_ > 0.0 && dt_s > kGapPeriods * nominal_period_s_) {
      break_continuity();
    } else if (dt_s > 0.0) {
      contiguous_dt_sum_s_ += dt_s;
      ++contiguous_dt_count_;
    }
  } else {
    t0_ = t;
  }
  prev_t_ = t;
  if (run_samples_ == 0) ++runs_;
  longest_run_samples_ = std::max(longest_run_samples_, ++run_samples_);

  if (n_++ == 0) anchor_ = e_rad;
  const Vec3 d = e_rad - anchor_;
  sum_ += d;
  sum_sq_ += d.cwiseProduct(d);
  const double t_s = seconds_between(t0_, t);
  sum_t_ += t_s;
  sum_tt_ += t_s * t_s;
  sum_td_ += t_s * d;

  // Haar tree: levels_[k] holds at most one complete block of 2^k samples; pairing it with the
  // next gives one detail coefficient of level k + 1, (S_a - S_b) / sqrt(2^(k+1)), and one block
  // of 2^(k+1). Scaling by 2^-(k+1) is exact.
  Vec3 s = d;
  for (std::size_t k = 0;; ++k) {
    if (k == levels_.size()) {
      levels_.emplace_back();
      levels_.back().scale = std::ldexp(1.0, -static_cast<int>(k + 1));
    }
    Level& level = levels_[k];
    if (!level.has_carry) {
      level.carry = s;
      level.has_carry = true;
      return;
    }
    const Vec3 diff = level.carry - s;
    level.energy += diff.cwiseProduct(diff) * level.scale;
    level.diff_sum += diff;
    ++level.details;
    s += level.carry;
    level.has_carry = false;
  }
}

void ErrorClassAccumulator::shift(const Vec3& delta_rad) {
  assert(delta_rad.allFinite());
  // Stored sums are of e - anchor; a later e + delta about anchor + delta is the same d.
  if (n_ > 0) anchor_ += delta_rad;
}

void ErrorClassAccumulator::break_continuity() {
  // The blocks never paired stay in the total sum of squares: their energy is the residual R.
  for (Level& level : levels_) level.has_carry = false;
  run_samples_ = 0;
}

namespace {

/// Fraction of the octave [lo, 2 lo] (periods) inside [a, b], in log(period).
double octave_share(double lo, double a, double b) {
  const double hi = 2.0 * lo;
  const double from = std::max(lo, a), to = std::min(hi, b);
  if (!(to > from)) return 0.0;
  return std::log2(to / from);
}

/// The Haar leakage tables (error_classes.hpp, "Leakage"): g(k, i), the mean square of level
/// k + 1's details for an error of unit variance in band i, f in [2^-(i+2), 2^-(i+1)] cycles per
/// sample. A sinusoid of frequency f puts the fraction F_k(f) = sin^4(pi f 2^k) / (4^k
/// sin^2(pi f)) of its energy into level k + 1, whose 2^-(k+1) N details then have the mean
/// square 2^(k+1) F_k(f) times its variance. Shape kFlat averages that over the band (an error
/// spread evenly over its frequencies; midpoint rule, and 3/8 for sin^4 where it oscillates more
/// than 64 times across the band); kLine1 and kLine3 take a single line at a quarter and three
/// quarters of the band (in log f); kSidelobeHigh and kSidelobeLow are kFlat with the sidelobes
/// of the slower levels (k >= i + 2, where sin^4 oscillates and a line can sit anywhere from a
/// zero to a crest) at their crest (sin^4 = 1) and at zero. The spread of the shapes is the
/// filter's own uncertainty about where in its octave an error lies.
enum class BandShape : std::size_t { kFlat = 0, kLine1, kLine3, kSidelobeHigh, kSidelobeLow };
inline constexpr std::size_t kBandShapes = 5;

class LeakageTable {
 public:
  static constexpr std::size_t kLevels = 48;

  static const LeakageTable& get() {
    static const LeakageTable table;
    return table;
  }
  double g(BandShape shape, std::size_t k, std::size_t i) const {
    return g_[(static_cast<std::size_t>(shape) * kLevels + k) * kLevels + i];
  }

 private:
  static double line_share(double f, double block) {
    const double sf = std::sin(kPi * f);
    return std::pow(std::sin(kPi * f * block), 4) / (block * block * sf * sf);
  }

  LeakageTable() : g_(kBandShapes * kLevels * kLevels) {
    constexpr std::size_t kTable = kLevels * kLevels;
    for (std::size_t i = 0; i < kLevels; ++i) {
      const double a = std::ldexp(1.0, -static_cast<int>(i + 2)), width = a;
      for (std::size_t k = 0; k < kLevels; ++k) {
        const double block = std::ldexp(1.0, static_cast<int>(k));
        const double cycles = block * width;
        const bool averaged = cycles > 64.0;
        const auto points = static_cast<int>(averaged ? 256.0 : std::max(256.0, 16.0 * cycles));
        double sum = 0.0, envelope = 0.0;
        for (int j = 0; j < points; ++j) {
          const double f = a + width * (j + 0.5) / points;
          const double sf = std::sin(kPi * f);
          const double crest = 1.0 / (block * block * sf * sf);
          sum += averaged ? 0.375 * crest : line_share(f, block);
          envelope += crest;
        }
        const std::size_t at = k * kLevels + i;
        const double flat = 2.0 * block * sum / points;
        const bool sidelobe = k >= i + 2;
        g_[at] = flat;
        g_[kTable + at] = 2.0 * block * line_share(a * std::pow(2.0, 0.25), block);
        g_[2 * kTable + at] = 2.0 * block * line_share(a * std::pow(2.0, 0.75), block);
        g_[3 * kTable + at] = sidelobe ? 2.0 * block * envelope / points : flat;
        g_[4 * kTable + at] = sidelobe ? 0.0 : flat;
      }
    }
  }
  std::vector<double> g_;
};

/// The fraction of a band-i error's energy that the least-squares drift over n samples takes
/// out of the levels (into R): for a sinusoid of angular frequency w (rad per sample), 24
/// cos^2(phase) / (w n)^2 of it, 12 / (w n)^2 on average over the phase; for each shape of
/// LeakageTable at the band's frequencies (the crest shape at the band's slowest, the zero
/// shape none), at most 1.
double trend_share(BandShape shape, std::size_t i, double n) {
  const double a = std::ldexp(1.0, -static_cast<int>(i + 2));  // the band's lowest f
  const auto share = [&](double f, double k) {
    const double wn = 2.0 * kPi * f * n;
    return std::min(1.0, k / (wn * wn));
  };
  switch (shape) {
    case BandShape::kFlat: {
      // 12 / (2 pi n)^2 times the mean of 1 / f^2 over [a, 2a]: 1 / (2 a^2).
      return std::min(1.0, 12.0 / (4.0 * kPi * kPi * n * n) / (2.0 * a * a));
    }
    case BandShape::kLine1:
      return share(a * std::pow(2.0, 0.25), 12.0);
    case BandShape::kLine3:
      return share(a * std::pow(2.0, 0.75), 12.0);
    case BandShape::kSidelobeHigh:
      return share(a, 24.0);
    case BandShape::kSidelobeLow:
      return 0.0;
  }
  return 0.0;
}

/// One band of the partition as a mean square: dof n, S^2 (rad^2).
struct Band {
  double dof = 0.0;
  double mean_square = 0.0;
};

/// G and H of the modified large-sample interval for a mean square with dof degrees of freedom
/// (error_classes.hpp, "Intervals"): for the lower bound at the tail kClassLowerTail, for the
/// upper bound at 2.5 %; zero for a band with no degrees of freedom.
struct MlsFactors {
  double g_lower = 0.0, h_lower = 0.0, g_upper = 0.0, h_upper = 0.0;
};
MlsFactors mls_factors(double dof) {
  if (!(dof > 0.0)) return {};
  const double p = kClassLowerTail;
  return {1.0 - dof / chi2_quantile(1.0 - p, dof), dof / chi2_quantile(p, dof) - 1.0,
          1.0 - dof / chi2_quantile(0.975, dof), dof / chi2_quantile(0.025, dof) - 1.0};
}

/// The class's interval from its variance's coefficients on the bands' mean squares
/// (error_classes.hpp, "Intervals"); factors[q] = mls_factors(bands[q].dof). white_ms: the white
/// level, which every band's mean square takes for the detection limit.
ClassInterval class_interval(const std::vector<Band>& bands, const std::vector<MlsFactors>& factors,
                             const std::vector<double>& lambda, double white_ms) {
  double v = 0.0, v_lower = 0.0, v_upper = 0.0, v_null = 0.0;
  for (std::size_t q = 0; q < bands.size(); ++q) {
    if (lambda[q] == 0.0 || !(bands[q].dof > 0.0)) continue;
    const MlsFactors& f = factors[q];
    const double l = lambda[q] * bands[q].mean_square;
    const double l_null = lambda[q] * white_ms;
    v += l;
    const bool positive = lambda[q] > 0.0;
    const double down = positive ? f.g_lower : f.h_lower, up = positive ? f.h_upper : f.g_upper;
    v_lower += down * down * l * l;
    v_upper += up * up * l * l;
    v_null += down * down * l_null * l_null;
  }
  ClassInterval out;
  const double lower = v - std::sqrt(v_lower), upper = v + std::sqrt(v_upper);
  out.significant = lower > 0.0;
  out.ci95_std_rad = {std::sqrt(std::max(lower, 0.0)), std::sqrt(std::max(upper, 0.0))};
  out.detection_limit_std_rad = std::sqrt(std::sqrt(v_null));
  return out;
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f", s);
  return buf;
}

/// Which classes the data resolve (the details' levels, K, and the longest contiguous run hold
/// their periods); the reason in r.null_reason for each that is not.
std::array<bool, kErrorClassCount> resolved_classes(std::size_t K, const ErrorClassTimescales& tau,
                                                    ErrorClassesResult& r) {
  const std::array<double, kErrorClassCount> needs_s = {0.0, 10.0 * tau.tau_px_s, tau.tau_fov_s,
                                                        2.0 * tau.tau_fov_s};
  const std::array<const char*, kErrorClassCount> needs_what = {"", "10 tau_px", "tau_fov",
                                                                "2 tau_fov"};
  std::array<bool, kErrorClassCount> resolved{};
  resolved[0] = K > 0;
  if (K == 0) r.null_reason[0] = "temporal_noise needs at least 2 consecutive samples";
  for (std::size_t c = 1; c < kErrorClassCount; ++c) {
    resolved[c] = resolved[c - 1] && r.longest_run_s >= needs_s[c];
    if (!resolved[c])
      r.null_reason[c] = std::string(to_key(static_cast<ErrorClass>(c))) + " needs at least " +
                         seconds_text(needs_s[c]) + " s of contiguous samples (" + needs_what[c] +
                         "); the longest run is " + seconds_text(r.longest_run_s) + " s";
  }

  return resolved;
}

/// lambda[shape][c]: the coefficients on the K levels' mean squares, then R's.
using LeakageMap = std::array<std::array<std::vector<double>, kErrorClassCount>, kBandShapes>;

// The linear map from the bands' mean squares to the classes' variances (file comment,
// "Leakage"), for each band shape: x = B^-1 s, s_k = S_k^2 the levels' mean squares,
// x = (white variance, the variances p_1 .. p_(K-1) of the non-white bands);
// V_c = w_c . x (+ R / (N - 1) for slow). The coefficients on s, lambda_c = B^-T w_c, are the
// same on every axis. details[k]: level k's number of details (K of them); n samples.
LeakageMap leakage_map(const std::vector<double>& details, double dt_s, double n, double dof,
                       double residual_dims,
                       const std::array<double, kErrorClassCount + 1>& bound) {
  const std::size_t K = details.size();
  LeakageMap lambda;
  for (auto& by_class : lambda)
    for (auto& l : by_class) l.assign(K + 1, 0.0);
  const LeakageTable& table = LeakageTable::get();
  for (std::size_t shape = 0; shape < kBandShapes && K > 0; ++shape) {
    const auto sh = static_cast<BandShape>(shape);
    Eigen::MatrixXd B(K, K);
    for (std::size_t k = 0; k < K; ++k) {
      B(static_cast<Eigen::Index>(k), 0) = 1.0;
      for (std::size_t i = 1; i < K; ++i)
        B(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(i)) = table.g(sh, k, i);
    }
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(B.transpose());
    for (std::size_t c = 0; c < kErrorClassCount; ++c) {
      Eigen::VectorXd w = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(K));
      if (c == 0) w(0) = 1.0;                   // the white variance is temporal noise
      if (c == 3) w(0) = -residual_dims / dof;  // R's white share, taken from slow
      for (std::size_t i = 1; i < K; ++i) {
        // Band i's energy, N p_i, goes to the classes by period; what of it is not in the
        // levels (N - sum_k n_k g(k, i)) p_i is in R, which slow holds: taken from there.
        const double lo_s = std::ldexp(dt_s, static_cast<int>(i + 1));
        double wi = octave_share(lo_s, bound[c], bound[c + 1]) * n / dof;
        if (c == 3) {
          double in_levels = 0.0;
          for (std::size_t k = 0; k < K; ++k) in_levels += details[k] * table.g(sh, k, i);
          // ... and what the drift's removal took out of the levels into R.
          wi -= (n - in_levels + n * trend_share(sh, i, n)) / dof;
        }
        w(static_cast<Eigen::Index>(i)) = wi;
      }
      const Eigen::VectorXd l = lu.solve(w);
      for (std::size_t k = 0; k < K; ++k) lambda[shape][c][k] = l(static_cast<Eigen::Index>(k));
      if (c == 3)
        lambda[shape][c][K] = residual_dims / dof;  // R / (N - 1) = dim(R) S_R^2 / (N - 1)
    }
  }
  return lambda;
}

/// One axis's classes from its bands' mean squares: the point estimates (adding up to the
/// total), each resolved class's std and 95 % interval, the unresolved rest and the additivity.
void fill_axis_classes(AxisErrorClasses& out, const std::vector<Band>& bands,
                       const std::vector<MlsFactors>& factors, const LeakageMap& lambda,
                       const std::array<bool, kErrorClassCount>& resolved, double total_ss,
                       double dof) {
  const std::size_t K = bands.size() - 1;
  const double white_ms = K > 0 ? bands[0].mean_square : 0.0;
  out.total_std_rad = std::sqrt(total_ss / dof);
  const double total_var = total_ss / dof;
  double unresolved = 0.0, sum_var = 0.0;
  // The classes' point estimates, clamped at zero; temporal noise is what the others leave of
  // the total (its linear estimate differs from that by the clamped parts), so that the
  // partition adds up.
  std::array<double, kErrorClassCount> var{};
  double others = 0.0;
  for (std::size_t c = 0; c < kErrorClassCount; ++c) {
    const auto& flat = lambda[static_cast<std::size_t>(BandShape::kFlat)][c];
    for (std::size_t q = 0; q <= K; ++q) var[c] += flat[q] * bands[q].mean_square;
    var[c] = std::max(var[c], 0.0);
    if (c > 0) others += var[c];
  }
  if (K > 0) var[0] = std::max(0.0, total_var - others);
  for (std::size_t c = 0; c < kErrorClassCount; ++c) {
    const auto& flat = lambda[static_cast<std::size_t>(BandShape::kFlat)][c];
    const double v = var[c];
    sum_var += v;
    if (!resolved[c]) {
      unresolved += v;
      continue;
    }
    out.std_rad[c] = std::sqrt(v);
    // The interval: the envelope of the shapes' intervals; the detection limit the flat one's.
    ClassInterval iv = class_interval(bands, factors, flat, white_ms);
    for (std::size_t shape = 1; shape < kBandShapes; ++shape) {
      const ClassInterval other = class_interval(bands, factors, lambda[shape][c], white_ms);
      iv.ci95_std_rad[0] = std::min(iv.ci95_std_rad[0], other.ci95_std_rad[0]);
      iv.ci95_std_rad[1] = std::max(iv.ci95_std_rad[1], other.ci95_std_rad[1]);
      iv.significant = iv.significant && other.significant;
    }
    // The published std stays inside its interval (a point estimate clamped at zero, or
    // temporal noise as the remainder, can sit past the linear estimate's bounds).
    iv.ci95_std_rad[0] = std::min(iv.ci95_std_rad[0], *out.std_rad[c]);
    iv.ci95_std_rad[1] = std::max(iv.ci95_std_rad[1], *out.std_rad[c]);
    out.interval[c] = iv;
  }
  out.unresolved_std_rad = std::sqrt(unresolved);
  out.additivity = total_var > 0.0 ? sum_var / total_var : 1.0;
}

}  // namespace

std::optional<ErrorClassesResult> ErrorClassAccumulator::result(
    const ErrorClassTimescales& tau) const {
  if (n_ < 3) return std::nullopt;
  const double dt_s = contiguous_dt_count_ > 0
                          ? contiguous_dt_sum_s_ / static_cast<double>(contiguous_dt_count_)
                          : nominal_period_s_;
  if (!(dt_s > 0.0)) return std::nullopt;

  ErrorClassesResult r;
  r.tau = tau;
  r.sample_interval_s = dt_s;
  r.longest_run_s = static_cast<double>(longest_run_samples_) * dt_s;
  r.count = n_;
  r.runs = runs_;

  // Class ranges in period (file comment), and whether the longest run holds them.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::array<double, kErrorClassCount + 1> bound = {0.0, tau.tau_px_s / 4.0,
                                                          10.0 * tau.tau_px_s, tau.tau_fov_s, kInf};
  // The levels holding details (contiguous from the first: a level pairs the one below's blocks).
  std::size_t K = 0;
  while (K < levels_.size() && K < LeakageTable::kLevels && levels_[K].details > 0) ++K;
  const std::array<bool, kErrorClassCount> resolved = resolved_classes(K, tau, r);

  const double n = static_cast<double>(n_), dof = n - 1.0;
  std::vector<double> details;  // per level: its number of details
  for (std::size_t k = 0; k < K; ++k) details.push_back(static_cast<double>(levels_[k].details));
  double detail_dims = 0.0;
  for (std::size_t k = 0; k < K; ++k) detail_dims += details[k];
  const double residual_dims = std::max(0.0, dof - detail_dims);

  const LeakageMap lambda = leakage_map(details, dt_s, n, dof, residual_dims, bound);
  // The bands' degrees of freedom are the same on every axis: their interval factors once.
  std::vector<MlsFactors> factors;
  for (std::size_t k = 0; k < K; ++k) factors.push_back(mls_factors(details[k]));
  factors.push_back(mls_factors(residual_dims));

  // A linear drift in time: its least-squares slope per sample (rad), removed from every detail
  // (a ramp of slope r gives S_a - S_b = -r 2^(2k) at level k + 1, the same for every detail),
  // so that its energy is R's (slow), not leaked into every level by the Haar filter.
  const double stt = sum_tt_ - sum_t_ * sum_t_ / n;
  for (int a = 0; a < 3; ++a) {
    const double total_ss = std::max(0.0, sum_sq_[a] - sum_[a] * sum_[a] / n);
    const double slope =
        stt > 0.0 ? (sum_td_[a] - sum_t_ * sum_[a] / n) / stt * dt_s : 0.0;  // rad per sample
    std::vector<Band> bands(K + 1);
    double detail_ss = 0.0;
    for (std::size_t k = 0; k < K; ++k) {
      const Level& level = levels_[k];
      const double u = -slope * std::ldexp(1.0, 2 * static_cast<int>(k));
      const double dims = static_cast<double>(level.details);
      const double e = std::max(
          0.0, level.energy[a] + level.scale * (dims * u * u - 2.0 * u * level.diff_sum[a]));
      detail_ss += e;
      bands[k] = {dims, e / dims};
    }
    const double residual = std::max(0.0, total_ss - detail_ss);
    const double white_ms = K > 0 ? bands[0].mean_square : 0.0;
    bands[K] = {residual_dims, residual_dims >= 1.0 ? residual / residual_dims : white_ms};

    fill_axis_classes(r.axis[static_cast<std::size_t>(a)], bands, factors, lambda, resolved,
                      total_ss, dof);
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// ThermalSlope

ThermalSlope::ThermalSlope(std::size_t max_blocks) : max_blocks_(max_blocks) {
  assert(max_blocks >= 8 && max_blocks % 2 == 0);
  blocks_.reserve(max_blocks);
}

void ThermalSlope::add(const Vec3& e_rad, double temperature_degC) {
  assert(e_rad.allFinite() && std::isfinite(temperature_degC));
  if (!anchored_) {
    // About the first sample: the raw second moments then stay well conditioned.
    t0_ = temperature_degC;
    e0_ = e_rad;
    anchored_ = true;
    t_min_degC_ = t_max_degC_ = temperature_degC;
  }
  t_min_degC_ = std::min(t_min_degC_, temperature_degC);
  t_max_degC_ = std::max(t_max_degC_, temperature_degC);
  const double dt = temperature_degC - t0_;
  ++cur_.n;
  cur_.t += dt;
  cur_.tt += dt * dt;
  for (std::size_t a = 0; a < 3; ++a) {
    const double de = e_rad[static_cast<Eigen::Index>(a)] - e0_[static_cast<Eigen::Index>(a)];
    cur_.e[a] += de;
    cur_.te[a] += dt * de;
    cur_.ee[a] += de * de;
  }
  ++n_;
  if (cur_.n == block_length_) push_block();
}

void ThermalSlope::push_block() {
  blocks_.push_back(cur_);
  cur_ = Block{};
  if (blocks_.size() < max_blocks_) return;
  for (std::size_t i = 0; i < max_blocks_ / 2; ++i) {
    Block m = blocks_[2 * i];
    m += blocks_[2 * i + 1];
    blocks_[i] = m;
  }
  blocks_.resize(max_blocks_ / 2);
  block_length_ *= 2;
}

std::optional<ThermalSlopeResult> ThermalSlope::result(double confidence) const {
  if (n_ < 4) return std::nullopt;
  std::vector<Block> all = blocks_;
  if (cur_.n > 0) all.push_back(cur_);
  Block s;
  for (const Block& b : all) s += b;
  const double n = static_cast<double>(s.n);
  const double tm = s.t / n;
  const double stt = s.tt - n * tm * tm;
  if (!(stt > 1e-12 * n)) return std::nullopt;  // constant temperature: no slope

  ThermalSlopeResult r;
  r.count = s.n;
  r.temperature_std_degC = std::sqrt(stt / (n - 1.0));
  const std::size_t k_blocks = all.size();
  std::vector<double> z(k_blocks);
  for (std::size_t a = 0; a < 3; ++a) {
    const double em = s.e[a] / n;
    const double ste = s.te[a] - n * tm * em;
    const double see = s.ee[a] - n * em * em;
    const double b = ste / stt;
    const double resid_var = std::max(0.0, see - b * ste) / (n - 2.0);
    const double var_iid = resid_var / stt;
    // z_j = sum_blk (T - Tm)(e - em) - b sum_blk (T - Tm)^2; sum_j z_j = 0 (normal equation).
    for (std::size_t j = 0; j < k_blocks; ++j) {
      const Block& blk = all[j];
      const double nj = static_cast<double>(blk.n);
      const double cross = blk.te[a] - tm * blk.e[a] - em * blk.t + nj * tm * em;
      const double sq = blk.tt - 2.0 * tm * blk.t + nj * tm * tm;
      z[j] = cross - b * sq;
    }
    // Sum over lags by Geyer's initial positive sequence (Statist. Sci. 7 (1992) 473, sec. 3.3):
    // pairs c_2m + c_2m+1 are positive for any reversible correlation, so the sum runs until
    // the first non-positive pair. A fixed noise threshold (variance_interval.hpp's rule) cuts
    // the tail of a slowly decaying correlation and under-covers by a few percent here, where
    // the block length is not much longer than the residual's correlation time.
    const auto lag_sum = [&](std::size_t lag) {
      double ck = 0.0;
      for (std::size_t j = 0; j + lag < k_blocks; ++j) ck += z[j] * z[j + lag];
      return ck;
    };
    const double c0 = lag_sum(0);
    double g = -c0;
    std::size_t lags = 0;  // lags summed beyond 0
    for (std::size_t lag = 0; lag + 1 < k_blocks / 2; lag += 2) {
      const double pair = (lag == 0 ? c0 : lag_sum(lag)) + lag_sum(lag + 1);
      if (pair <= 0.0) break;
      g += 2.0 * pair;
      lags = lag + 1;
    }
    g = std::max(g, c0);
    // The estimate of Var(b) is itself uncertain: a sum over L lags of K block products has
    // ~K / (2 L + 1) degrees of freedom (the lag window's, Priestley, Spectral Analysis and Time
    // Series, 1981, sec. 6.2.3), fewer than N_eff - 2 when the residual is correlated.
    const double var_dof = static_cast<double>(k_blocks) / (2.0 * static_cast<double>(lags) + 1.0);
    const double var_b = g / (stt * stt);
    double n_eff = n;
    if (var_b > 0.0 && var_iid > 0.0) n_eff = std::clamp(n * var_iid / var_b, 3.0, n);
    ThermalSlopeAxis& out = r.axis[a];
    out.slope_rad_per_degC = b;
    out.n_eff = n_eff;
    out.standard_error_rad_per_degC = std::sqrt(var_iid * n / n_eff);
    const double dof = n_eff < n ? std::max(1.0, std::min(n_eff - 2.0, var_dof)) : n - 2.0;
    const double t = student_t_quantile(0.5 * (1.0 + confidence), dof);
    out.ci95_rad_per_degC = {b - t * out.standard_error_rad_per_degC,
                             b + t * out.standard_error_rad_per_degC};
  }
  return r;
}

// ---------------------------------------------------------------------------------------------
// Student t

namespace {

/// Continued fraction of the regularized incomplete beta function (modified Lentz; Press et
/// al., Numerical Recipes, 3rd ed., section 6.4), valid for x < (a + 1) / (a + b + 2).
double beta_continued_fraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-15;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::abs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 10000; ++m) {
    const double dm = static_cast<double>(m);
    double aa = dm * (b - dm) * x / ((a + 2.0 * dm - 1.0) * (a + 2.0 * dm));
    d = 1.0 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + dm) * (a + b + dm) * x / ((a + 2.0 * dm) * (a + 2.0 * dm + 1.0));
    d = 1.0 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < kEps) break;
  }
  return h;
}

double regularized_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) +
                                a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_continued_fraction(a, b, x) / a;
  return 1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b;
}

/// P(T <= t), t >= 0.
double student_t_cdf_upper_half(double t, double dof) {
  return 1.0 - 0.5 * regularized_beta(0.5 * dof, 0.5, dof / (dof + t * t));
}

}  // namespace

double student_t_quantile(double p, double dof) {
  assert(p > 0.0 && p < 1.0 && dof > 0.0);
  if (p < 0.5) return -student_t_quantile(1.0 - p, dof);
  if (p == 0.5) return 0.0;
  if (dof > 1e4) {
    // Cornish-Fisher expansion in 1/dof (Abramowitz & Stegun 26.7.5): error O(dof^-4).
    const double z = normal_quantile(p), z2 = z * z;
    const double g1 = (z2 + 1.0) * z / 4.0;
    const double g2 = ((5.0 * z2 + 16.0) * z2 + 3.0) * z / 96.0;
    const double g3 = (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) * z / 384.0;
    return z + g1 / dof + g2 / (dof * dof) + g3 / (dof * dof * dof);
  }
  double lo = 0.0, hi = 2.0;
  while (student_t_cdf_upper_half(hi, dof) < p && hi < 1e12) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (student_t_cdf_upper_half(mid, dof) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace nightsky
