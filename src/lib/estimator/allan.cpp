#include "nightsky/estimator/allan.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "nightsky/core/units.hpp"
#include "nightsky/estimator/variance_interval.hpp"

namespace nightsky {

double overlapping_avar_edf(double n, double m, int alpha) {
  assert(m >= 1.0);
  if (n < 2.0 * m + 1.0) return 0.0;
  const double white =
      (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * 4.0 * m * m / (4.0 * m * m + 5.0);
  double edf = white;
  if (alpha == -1) {
    edf = m == 1.0 ? 2.0 * (n - 2.0) / (2.3 * n - 4.9) : 5.0 * n * n / (4.0 * m * (n + 3.0 * m));
  } else if (alpha == -2 && n > 3.0) {
    edf = (n - 2.0) / (m * (n - 3.0) * (n - 3.0)) *
          ((n - 1.0) * (n - 1.0) - 3.0 * m * (n - 1.0) + 4.0 * m * m);
  }
  return std::max(edf, 0.0);
}

AllanAccumulator::AllanAccumulator(double tau0_s) : tau0_s_(tau0_s) {
  assert(tau0_s > 0.0 && std::isfinite(tau0_s));
  levels_.reserve(64);
}

void AllanAccumulator::push(Level& level) {
  const std::size_t cap = level.span + 1;
  if (level.filled < cap) {
    level.ring[(level.head + level.filled++) % cap] = x_;
  } else {
    level.ring[level.head] = x_;
    level.head = (level.head + 1) % cap;
  }
  if (level.filled < cap) return;
  // Oldest X_(p-2m), middle X_(p-m), newest X_p: one overlapping term.
  const Vec3& oldest = level.ring[level.head];
  const Vec3& middle = level.ring[(level.head + level.span / 2) % cap];
  const Vec3 d = (x_ - 2.0 * middle + oldest) / static_cast<double>(level.m);
  level.sum_sq += d.cwiseProduct(d);
  ++level.terms;
}

void AllanAccumulator::add(const Vec3& e_rad) {
  assert(e_rad.allFinite());
  ++n_;
  const Vec3 e = e_rad - offset_;
  if (run_ == 0) {
    // A run begins: X_0 = 0 at every level (about the run's first sample, so X stays small;
    // a constant cancels in every second difference).
    anchor_ = e;
    x_.setZero();
    if (levels_.empty()) levels_.push_back(Level{});
    for (Level& level : levels_) push(level);
  }
  x_ += e - anchor_;
  ++run_;
  for (Level& level : levels_) {
    if (run_ % level.stride != 0) break;  // strides grow with k: no higher level is due either
    push(level);
  }
  // The run reached 2^k samples for the first time at any level k: level k begins, its ring
  // seeded from level k - 1's (which holds every stride position of [0, 2^k], a superset).
  const std::uint64_t next_m = levels_.back().m * 2;
  if (run_ == next_m) {
    const Level& below = levels_.back();
    Level level;
    level.m = next_m;
    level.stride = std::max<std::uint64_t>(1, next_m / kStrideDivisor);
    level.span = static_cast<std::size_t>(2 * next_m / level.stride);
    const std::size_t below_cap = below.span + 1;
    for (std::size_t i = 0; i < below.filled; ++i) {
      const std::uint64_t pos = run_ - (below.filled - 1 - i) * below.stride;
      if (pos % level.stride != 0) continue;
      level.ring[level.filled++] = below.ring[(below.head + i) % below_cap];
    }
    levels_.push_back(level);
  }
}

void AllanAccumulator::shift(const Vec3& delta_rad) {
  assert(delta_rad.allFinite());
  offset_ += delta_rad;
}

void AllanAccumulator::add_run(std::uint64_t n, const Level& level, std::uint64_t& differences,
                               std::array<double, kNoiseTypes>& edf) {
  if (n / level.m >= 2) differences += n / level.m - 1;
  const double n_phase = static_cast<double>(n) + 1.0, m = static_cast<double>(level.m);
  for (int t = 0; t < kNoiseTypes; ++t)
    edf[static_cast<std::size_t>(t)] += overlapping_avar_edf(n_phase, m, -t);
}

void AllanAccumulator::break_continuity() {
  for (Level& level : levels_) {
    add_run(run_, level, level.differences, level.edf_sum);
    level.filled = 0;
    level.head = 0;
  }
  run_ = 0;
}

AllanResult AllanAccumulator::result() const {
  AllanResult r;
  std::vector<const Level*> published;
  std::vector<std::array<double, kNoiseTypes>> edf_by_type;
  for (const Level& level : levels_) {
    std::uint64_t differences = level.differences;
    std::array<double, kNoiseTypes> edf = level.edf_sum;
    add_run(run_, level, differences, edf);
    if (differences < kMinDifferences || level.terms == 0) continue;
    published.push_back(&level);
    edf_by_type.push_back(edf);
    r.tau_s.push_back(tau0_s_ * static_cast<double>(level.m));
    r.differences.push_back(differences);
    r.terms.push_back(level.terms);
  }
  const std::size_t n = published.size();
  for (std::size_t a = 0; a < 3; ++a) {
    std::vector<double> avar(n);
    for (std::size_t i = 0; i < n; ++i)
      avar[i] = published[i]->sum_sq[static_cast<Eigen::Index>(a)] /
                (2.0 * static_cast<double>(published[i]->terms));
    for (std::size_t i = 0; i < n; ++i) {
      // The local slope of log AVAR against log tau, from the neighbouring points.
      const std::size_t lo = i > 0 ? i - 1 : i, hi = i + 1 < n ? i + 1 : i;
      double mu = -1.0;
      if (hi > lo && avar[lo] > 0.0 && avar[hi] > 0.0)
        mu = std::log(avar[hi] / avar[lo]) / std::log(r.tau_s[hi] / r.tau_s[lo]);
      const int alpha = mu <= -0.5 ? 0 : (mu <= 0.5 ? -1 : -2);
      const double edf = edf_by_type[i][static_cast<std::size_t>(-alpha)];
      r.adev_arcsec[a].push_back(rad_to_arcsec(std::sqrt(avar[i])));
      r.noise_alpha[a].push_back(alpha);
      r.edf[a].push_back(edf);
      if (edf >= kMinEdf) {
        r.ci95_arcsec[a].push_back(std::array<double, 2>{
            rad_to_arcsec(std::sqrt(avar[i] * edf / chi2_quantile(0.975, edf))),
            rad_to_arcsec(std::sqrt(avar[i] * edf / chi2_quantile(0.025, edf)))});
      } else {
        r.ci95_arcsec[a].push_back(std::nullopt);
      }
    }
  }
  return r;
}

}  // namespace nightsky
